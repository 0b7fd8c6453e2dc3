"""``dnfsim`` command line: thin wrappers over :mod:`dnfsim.runner` and friends.

Bad input ends with one line on stderr (``dnfsim: error: ...``) and exit status 2; a run
interrupted with Ctrl-C exits 130 after its files are closed properly.
"""

from __future__ import annotations

import argparse
import os
import sys
import tomllib
from pathlib import Path

import nav
from dnfsim import __version__, runner
from dnfsim.log import live
from dnfsim.table import flight_rows, kinematic_rows, result_table


def _scenario(args: argparse.Namespace) -> nav.Scenario:
    """The scenario file with the ``--set TABLE.KEY=VALUE`` overrides applied (re-validated)."""
    scenario = nav.load_scenario(args.scenario)
    tables: dict[str, dict] = {}
    for item in args.set:
        key, sep, text = item.partition("=")
        table, dot, name = key.strip().partition(".")
        if not (sep and dot and table and name):
            raise nav.InputError(f"--set {item}: expected TABLE.KEY=VALUE, e.g. flight.bank=paper")
        try:
            value = tomllib.loads(f"v = {text}")["v"]
        except tomllib.TOMLDecodeError:
            value = text.strip()  # a bare word: a string
        tables.setdefault(table, {})[name] = value
    return scenario.with_overrides(**tables) if tables else scenario


def _cmd_kinematic(args: argparse.Namespace) -> int:
    scenario = _scenario(args)
    summary = runner.run_case(scenario, "kinematic", args.out, log=not args.no_log,
                              log_every=args.log_every, figures=True,
                              live=_live(args))  # fmt: skip
    print(result_table(kinematic_rows(summary), f"{scenario.name}: kinematic"))
    print(f"outputs in {args.out}/")
    live.serve_until_interrupted()
    return 0


def _cmd_run(args: argparse.Namespace) -> int:
    scenario = _scenario(args)
    model = f"jsbsim:{args.aircraft}"
    log = not args.no_log
    summary = runner.run_case(scenario, model, args.out, log=log, log_every=args.log_every,
                              figures=True, live=_live(args))  # fmt: skip
    print(result_table(kinematic_rows(summary["kinematic"]), f"{scenario.name}: kinematic twin"))
    print()
    print(result_table(flight_rows(summary["jsbsim"], summary["comparison"]),
                       f"{scenario.name}: JSBSim {args.aircraft}"))  # fmt: skip
    print(f"outputs in {args.out}/")
    live.serve_until_interrupted()
    return 0


def _cmd_plot(args: argparse.Namespace) -> int:
    from dnfsim import plots
    from dnfsim.log.reader import load_run

    run = load_run(args.log)
    args.out.mkdir(parents=True, exist_ok=True)
    kin, flight = run.results.get("kinematic"), run.results.get("jsbsim")
    if kin is None:
        raise nav.InputError(f"{args.log}: no kinematic samples to plot")
    if flight is None:
        written = plots.kinematic_figures(kin, args.out)
    else:
        written = plots.flight_figures(kin, flight, args.out)
    for path in written:
        print(path)
    if not run.complete:
        print(f"{args.log}: incomplete log (the run was killed): figures up to the last flush")
    return 0


def _cmd_info(args: argparse.Namespace) -> int:
    from dnfsim.log.reader import load_run

    run = load_run(args.log)
    if not run.results:
        raise nav.InputError(f"{args.log}: a dnfsim log with no samples (the run died early)")
    summary = run.summary or {}
    status = summary.get("status") or {
        k: summary[k]["status"] for k in ("kinematic", "jsbsim") if k in summary
    }
    rows = [
        ("file", str(args.log)),
        ("scenario", f"{run.scenario.name} ({run.scenario.source})"),
        ("aircraft", run.parameters.get("aircraft", "none (kinematic run)")),
        ("metres per unit", run.parameters.get("metres_per_unit", "-")),
        ("complete", run.complete),
        ("status", status),
        (
            "versions",
            ", ".join(f"{k} {v}" for k, v in run.metadata.get("dnfsim.versions", {}).items()),
        ),
    ]
    for model, result in run.results.items():
        r = result.summary()
        rows.append((f"{model}: status", f"{r['status']} ({r['detail']})"))
        rows.append((f"{model}: t_end [s]", r["t_end"]))
        if "final_position_error" in r:
            rows.append((f"{model}: final position error [units]", r["final_position_error"]))
        else:
            ca = r["closest_approach"]
            rows.append((f"{model}: closest approach [units]",
                         f"{ca['distance']:.3g} at t = {ca['t']:.1f} s, heading error "
                         f"{ca['heading_error_deg']:.1f} deg"))  # fmt: skip
    rows += [(f"channel {t}", f"{run.schemas[t]}, {len(c['t'])} messages")
             for t, c in sorted(run.channels.items())]  # fmt: skip
    print(result_table(rows, f"{args.log}"))
    return 0


def _cmd_export(args: argparse.Namespace) -> int:
    from dnfsim.log.export import export_acmi, export_csv

    if args.csv is None and args.acmi is None:
        raise nav.InputError("export: give --csv DIR and/or --acmi FILE")
    if args.csv is not None:
        for path in export_csv(args.log, args.csv):
            print(path)
    if args.acmi is not None:
        print(export_acmi(args.log, args.acmi))
    return 0


def _cmd_batch(args: argparse.Namespace) -> int:
    from dnfsim.batch import run_batch

    summary = run_batch(
        args.batch,
        args.out,
        workers=args.workers,
        scheduler=args.scheduler,
        logs=not args.no_logs,
        retry_errors=args.retry_errors,
    )
    print(summary)
    print(f"results in {args.out}/results.csv, report in {args.out}/report.md")
    return 0


def _cmd_report(args: argparse.Namespace) -> int:
    from dnfsim.batch.report import build_report

    print(build_report(args.dir))
    return 0


def _positive_int(text: str) -> int:
    value = int(text)
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be >= 1, got {value}")
    return value


def _live(args: argparse.Namespace) -> live.LiveOptions | None:
    """The live view's options (``--live``), ``None`` without it."""
    given = [f"--{k}" for k in ("host", "port", "speed") if getattr(args, k) is not None]
    if not args.live:
        if given:
            raise nav.InputError(f"{', '.join(given)}: only with --live")
        return None
    defaults = live.LiveOptions()
    return live.LiveOptions(
        host=defaults.host if args.host is None else args.host,
        port=defaults.port if args.port is None else args.port,
        speed=defaults.speed if args.speed is None else args.speed,
    )


def _live_options(p: argparse.ArgumentParser) -> None:
    g = p.add_argument_group("live view in Foxglove (docs/foxglove.md)")
    g.add_argument("--live", action="store_true",
                   help="serve the run to Foxglove over WebSocket as it goes, paced; keep "
                        "serving after the end until Ctrl-C")  # fmt: skip
    g.add_argument("--host", help="address to listen on (default 127.0.0.1: this machine only)")
    g.add_argument("--port", type=int, help=f"TCP port (default {live.DEFAULT_PORT}; 0: any)")
    g.add_argument(
        "--speed",
        type=float,
        metavar="X",
        help="simulated seconds per second (default 1; 0: as fast as possible)",
    )


def _run_options(p: argparse.ArgumentParser, out: str) -> None:
    p.add_argument("--out", type=Path, default=Path(out), help="output folder")
    p.add_argument("--no-log", action="store_true", help="do not write run.mcap")
    p.add_argument("--log-every", type=_positive_int, default=1, metavar="N",
                   help="log every N-th sample (default 1: every sample)")  # fmt: skip
    p.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="TABLE.KEY=VALUE",
        help="override a scenario key, e.g. --set flight.bank=paper (repeatable)",
    )
    _live_options(p)


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of every sub-command."""
    parser = argparse.ArgumentParser(prog="dnfsim", description=__doc__.splitlines()[0])
    parser.add_argument("--version", action="version", version=f"dnfsim {__version__}")
    sub = parser.add_subparsers(dest="command", required=True)

    p = sub.add_parser("kinematic", help="run the paper's kinematic model on a scenario")
    p.add_argument("scenario", type=Path, help="scenario TOML file")
    _run_options(p, "out/kinematic")
    p.set_defaults(func=_cmd_kinematic)

    p = sub.add_parser("run", help="fly a scenario on JSBSim beside its kinematic twin")
    p.add_argument("scenario", type=Path, help="scenario TOML file")
    p.add_argument("--aircraft", default="c172p", help="profile name or .toml path")
    _run_options(p, "out/run")
    p.set_defaults(func=_cmd_run)

    p = sub.add_parser("plot", help="draw the figures of a run from its run.mcap")
    p.add_argument("log", type=Path, help="run.mcap")
    p.add_argument("--out", type=Path, default=Path("out/plot"), help="output folder")
    p.set_defaults(func=_cmd_plot)

    p = sub.add_parser("info", help="scenario, status, metrics and channels of a run.mcap")
    p.add_argument("log", type=Path, help="run.mcap")
    p.set_defaults(func=_cmd_info)

    p = sub.add_parser("export", help="export a run.mcap as CSV files or a Tacview ACMI track")
    p.add_argument("log", type=Path, help="run.mcap")
    p.add_argument("--csv", type=Path, help="folder for one CSV per channel")
    p.add_argument("--acmi", type=Path, help="Tacview ACMI text file to write")
    p.set_defaults(func=_cmd_export)

    p = sub.add_parser("batch", help="run a batch of scenarios (local cores or a Dask cluster)")
    p.add_argument("batch", type=Path, help="batch TOML file")
    p.add_argument("--out", type=Path, default=Path("out/batch"), help="output folder")
    p.add_argument("--workers", type=_positive_int, default=None,
                   help="local worker processes (default: all cores)")  # fmt: skip
    p.add_argument("--scheduler", default=None, help="Dask scheduler address tcp://HOST:PORT")
    p.add_argument("--no-logs", action="store_true", help="no run.mcap per case")
    p.add_argument("--retry-errors", action="store_true", help="rerun cases that ended in error")
    p.set_defaults(func=_cmd_batch)

    p = sub.add_parser("report", help="rebuild results.csv, report.md and figures of a batch")
    p.add_argument("dir", type=Path, help="batch output folder")
    p.set_defaults(func=_cmd_report)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``dnfsim`` console script."""
    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except nav.InputError as err:
        print(f"dnfsim: error: {err}", file=sys.stderr)
        return 2
    except BrokenPipeError:  # e.g. `dnfsim info ... | head`
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 1
    except OSError as err:  # an output path that cannot be written, a full disk ...
        where = err.filename or "output"
        print(f"dnfsim: error: {where}: {err.strerror}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("dnfsim: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
