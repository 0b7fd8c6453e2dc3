"""The dnfsim command line: thin wrappers over dnfsim.runner and friends.

Bad input ends with one line on stderr (dnfsim: error: FILE: FIELD: problem) and exit
status 2; a batch in which a case ended as an error exits 1 after writing everything; a
run interrupted with Ctrl-C exits 130 after its files are closed properly.
"""

from __future__ import annotations

import _thread
import platform
import signal
import sys
import threading

# The libraries load (a second or more) with SIGINT held back: a Ctrl-C cut into an
# extension module's import can crash the interpreter (SIGSEGV seen); held, it arrives once
# they are loaded and exits 130 like any other moment's, without a traceback.
_HOLD = hasattr(signal, "pthread_sigmask")
try:
    if _HOLD:
        signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
    try:
        import argparse
        import os
        from pathlib import Path

        import nav
        from dnfsim import __version__, commands, interrupt
        from dnfsim.log import live
        from fdm_bridge import JSBSIM_VERSION, list_profiles
        from fdm_bridge.profile_types import AUTOPILOT_KINDS
        from nav.law import BUILTIN
    finally:
        if _HOLD:
            signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT})
except KeyboardInterrupt:
    print("dnfsim: interrupted", file=sys.stderr)
    raise SystemExit(130) from None


class _Formatter(argparse.ArgumentDefaultsHelpFormatter, argparse.RawDescriptionHelpFormatter):
    """Defaults shown (where there is one worth saying: not for flags, not where the help
    says it), examples kept as written."""

    def _get_help_string(self, action: argparse.Action) -> str | None:
        text = action.help or ""
        if action.default in (None, False, [], argparse.SUPPRESS) or "default" in text:
            return text
        return super()._get_help_string(action)


def _whole_number(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be 1 or more, got {value}")
    return value


def _seconds(text: str) -> float:
    try:
        return float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a time in seconds, got {text!r}") from None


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


def _pool_options(p: argparse.ArgumentParser) -> None:
    """Where the runs of a batch or a suite execute: local workers or a Dask cluster."""
    p.add_argument(
        "--workers",
        type=_whole_number,
        default=None,
        help="local worker processes (default: all cores)",
    )
    p.add_argument("--scheduler", default=None, help="Dask scheduler address tcp://HOST:PORT")


def _run_options(p: argparse.ArgumentParser, out: str) -> None:
    p.add_argument(
        "--out",
        type=Path,
        default=Path(out),
        help="output folder (dnfsim replaces its own earlier outputs there)",
    )
    p.add_argument(
        "--force",
        action="store_true",
        help="write into a folder that holds files dnfsim did not write (they are kept)",
    )
    p.add_argument(
        "--no-log", "--no-logs", dest="no_log", action="store_true", help="do not write run.mcap"
    )
    p.add_argument(
        "--log-every",
        type=_whole_number,
        default=1,
        metavar="N",
        help="log every N-th sample (and always the last)",
    )
    p.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="TABLE.KEY=VALUE",
        help="override a scenario key (repeatable), e.g. --set flight.bank=paper, "
        "--set obstacles.0.radius=20; aircraft.KEY sets a key of the aircraft profile, "
        "e.g. --set aircraft.dispersion.mass_factor=1.1",
    )
    p.add_argument(
        "--law",
        default=None,
        metavar="NAME|FILE.py:OBJECT",
        help=f"the guidance law: {', '.join(BUILTIN)}, or your own "
        "(default: the scenario's control.law, else dnf)",
    )
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    _live_options(p)


SCENARIO_HELP = "scenario TOML file, or a bundled scenario's name (dnfsim scenarios)"


def version_text() -> str:
    """``dnfsim X.Y.Z (JSBSim A.B.C, Python D.E.F)``: what ``--version`` prints."""
    return f"dnfsim {__version__} (JSBSim {JSBSIM_VERSION}, Python {platform.python_version()})"


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of every sub-command."""
    parser = argparse.ArgumentParser(
        prog="dnfsim", description=__doc__.splitlines()[0], formatter_class=_Formatter
    )
    parser.add_argument("--version", action="version", version=version_text())
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    profiles = ", ".join(list_profiles())

    def aircraft_option(p: argparse.ArgumentParser) -> None:
        p.add_argument(
            "--aircraft",
            default="c172p",
            help=f"a bundled profile ({profiles}) or the path of your own .toml",
        )

    def command(name: str, help: str, examples: str) -> argparse.ArgumentParser:
        return sub.add_parser(
            name,
            help=help,
            description=help,
            formatter_class=_Formatter,
            epilog="examples:\n" + examples,
        )

    p = command(
        "kinematic",
        "run the paper's kinematic model on a scenario",
        "  dnfsim kinematic scenarios/paper.toml --out out/kinematic\n"
        "  dnfsim kinematic scenarios/paper.toml --set navigation.k=5 --no-log\n"
        "  dnfsim kinematic scenarios/paper.toml --law pure-pursuit",
    )
    p.add_argument("scenario", help=SCENARIO_HELP)
    _run_options(p, "out/kinematic")
    p.set_defaults(func=commands.kinematic)

    p = command(
        "run",
        "fly a scenario on JSBSim beside its kinematic twin",
        "  dnfsim run scenarios/paper.toml --aircraft c172p --out out/demo\n"
        "  dnfsim run scenarios/c172p-approach.toml --aircraft J3Cub\n"
        "  dnfsim run scenarios/paper.toml --set flight.bank=paper --set "
        "flight.metres_per_unit=50\n"
        "  dnfsim run scenarios/c172p-approach.toml --law examples/gate_law.py:make",
    )
    p.add_argument("scenario", help=SCENARIO_HELP)
    aircraft_option(p)
    p.add_argument(
        "--ladder",
        action="store_true",
        help="fly every rung: kinematic, envelope, reduced (identified) and JSBSim",
    )
    _run_options(p, "out/run")
    p.set_defaults(func=commands.run)

    p = command(
        "climb-table",
        "measure an aircraft's sustained climb and descent on JSBSim and write them into its "
        "profile",
        "  dnfsim climb-table --aircraft c172p --out out/climb-table-c172p\n"
        "  dnfsim climb-table --aircraft my-c172p.toml --no-write",
    )
    aircraft_option(p)
    p.add_argument("--out", type=Path, default=Path("out/climb-table"), help="figures folder")
    p.add_argument(
        "--no-write",
        action="store_true",
        help="measure and draw only: leave the profile file as it is",
    )
    p.add_argument(
        "--no-checks",
        action="store_true",
        help="skip the step responses and the climbing turn flown with the table",
    )
    p.set_defaults(func=commands.climb_table)

    p = command(
        "identify",
        "identify the reduced-order model of an aircraft's closed loop from JSBSim",
        "  dnfsim identify --aircraft c172p --out out/identify-c172p\n"
        "  dnfsim identify --aircraft f16 --autopilot classic",
    )
    aircraft_option(p)
    p.add_argument(
        "--autopilot",
        default=None,
        choices=AUTOPILOT_KINDS,
        help="the inner loop (default: the profile's)",
    )
    p.add_argument("--out", type=Path, default=Path("out/identify"), help="output folder")
    p.set_defaults(func=commands.identify)

    p = command(
        "plot",
        "draw the figures of a run again from its run.mcap",
        "  dnfsim plot out/demo/run.mcap\n"
        "  dnfsim plot out/demo/run.mcap --out figs --format svg --t0 100 --t1 250",
    )
    p.add_argument("log", type=Path, help="run.mcap")
    p.add_argument(
        "--out", type=Path, default=None, help="output folder (default: the log's folder)"
    )
    p.add_argument(
        "--format", choices=("png", "svg", "pdf"), default="png", help="figure file format"
    )
    p.add_argument("--dpi", type=_whole_number, default=110, help="resolution of png figures")
    p.add_argument("--t0", type=_seconds, default=None, help="first simulated second shown")
    p.add_argument("--t1", type=_seconds, default=None, help="last simulated second shown")
    p.set_defaults(func=commands.plot)

    p = command(
        "info",
        "scenario, statuses, metrics and channels of a run.mcap",
        "  dnfsim info out/demo/run.mcap",
    )
    p.add_argument("log", type=Path, help="run.mcap")
    p.set_defaults(func=commands.info)

    p = command(
        "export",
        "export a run.mcap as CSV files or a Tacview ACMI track",
        "  dnfsim export out/demo/run.mcap --csv out/demo/csv\n"
        "  dnfsim export out/demo/run.mcap --acmi out/demo/track.acmi",
    )
    p.add_argument("log", type=Path, help="run.mcap")
    p.add_argument("--csv", type=Path, help="folder for one CSV per channel")
    p.add_argument("--acmi", type=Path, help="Tacview ACMI text file to write")
    p.set_defaults(func=commands.export)

    p = command(
        "batch",
        "run a batch of scenarios (local cores or a Dask cluster)",
        "  dnfsim batch scenarios/batch/smoke.toml --out out/smoke\n"
        "  dnfsim batch scenarios/batch/compare-c172p.toml --out out/cmp --workers 2\n"
        "  dnfsim batch scenarios/batch/robustness.toml --out /shared/rob "
        "--scheduler tcp://HOST:8786",
    )
    p.add_argument("batch", help="batch TOML file, or a bundled one's name (dnfsim scenarios)")
    p.add_argument("--out", type=Path, default=Path("out/batch"), help="output folder")
    _pool_options(p)
    p.add_argument(
        "--no-log", "--no-logs", dest="no_log", action="store_true", help="no run.mcap per case"
    )
    p.add_argument("--retry-errors", action="store_true", help="rerun cases that ended in error")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=commands.batch)

    p = command(
        "suite",
        "score laws on the suite's frozen families (docs/suite.md): the scoreboard",
        "  dnfsim suite dnf-fixedwing --quick --workers 2 --out out/suite\n"
        "  dnfsim suite dnf dnf-fixedwing l1 --aircraft c172p f16 --rungs envelope\n"
        "  dnfsim suite examples/gate_law.py:make dnf-fixedwing --split train\n"
        "  dnfsim suite planned --out /shared/suite --scheduler tcp://HOST:8786",
    )
    p.add_argument(
        "laws",
        nargs="+",
        metavar="LAW",
        help=f"laws to score: {', '.join(BUILTIN)}, or your own FILE.py:OBJECT; "
        "LAW+backup: LAW under the runtime safety layer",
    )
    p.add_argument(
        "--aircraft",
        nargs="+",
        default=["c172p"],
        metavar="A",
        help=f"bundled profiles ({profiles}) or profile files (default: c172p)",
    )
    p.add_argument(
        "--rungs",
        default="envelope,jsbsim",
        help="comma-separated rungs: envelope, reduced, jsbsim",
    )
    p.add_argument(
        "--split",
        choices=("test", "train"),
        default="test",
        help="the seeds: test for scores (never tune on them), train for tuning",
    )
    p.add_argument(
        "--quick",
        action="store_true",
        help="a few cases per family (the first of the split), for a first look",
    )
    p.add_argument(
        "--out",
        type=Path,
        default=Path("out/suite"),
        help="output folder (rerunning into it continues)",
    )
    _pool_options(p)
    p.add_argument("--logs", action="store_true", help="write a run.mcap per run")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=commands.suite)

    p = command(
        "cards",
        "rebuild the scoreboard and the law cards of a suite's folder (nothing is flown)",
        "  dnfsim cards out/suite",
    )
    p.add_argument("dir", type=Path, help="suite output folder")
    p.set_defaults(func=commands.cards)

    p = command(
        "scenarios",
        "list the bundled scenarios, batch files and aircraft (a name instead of a path)",
        "  dnfsim scenarios\n  dnfsim run paper --aircraft c172p --out out/demo",
    )
    p.set_defaults(func=commands.scenarios)

    p = command(
        "report",
        "rebuild results.csv, report.md and the figures of a batch",
        "  dnfsim report out/smoke",
    )
    p.add_argument("dir", type=Path, help="batch output folder")
    p.set_defaults(func=commands.report)
    return parser


def _unraisable(hook_args) -> None:
    """A Ctrl-C that lands in a garbage-collection callback is swallowed by Python (printed
    as "Exception ignored", the run going on as if none came): send it again, so that it
    reaches the run and ends it like any other Ctrl-C.

    Sent from a thread a moment later, not raised here: an exception raised inside this
    hook is swallowed too (CPython prints "Exception ignored in sys.unraisablehook"), which
    once left a live run serving forever after its Ctrl-C (seen in CI)."""
    if hook_args.exc_type is KeyboardInterrupt:
        threading.Timer(_RESEND_S, _interrupt_main).start()
    else:
        sys.__unraisablehook__(hook_args)


_RESEND_S = 0.05  # long after the hook has returned (it takes microseconds)


def _interrupt_main() -> None:
    """SIGINT to the main thread (it cuts a blocking wait short, as a Ctrl-C does)."""
    if hasattr(signal, "pthread_kill"):
        signal.pthread_kill(threading.main_thread().ident, signal.SIGINT)
    else:  # Windows
        _thread.interrupt_main()


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``dnfsim`` console script."""
    sys.unraisablehook = _unraisable
    try:
        args = build_parser().parse_args(argv)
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
    except Exception as err:
        if not interrupt.interrupted(err):
            raise
        print("dnfsim: interrupted", file=sys.stderr)
        return 130


def console() -> None:
    """The ``dnfsim`` console script: :func:`main`, then exit with its status. A Ctrl-C that
    lands once the run has finished (while the interpreter shuts down: its garbage
    collection once printed a stray ``KeyboardInterrupt`` traceback) is ignored: the run is
    done, its files are written, and the exit status stays the run's."""
    code = main()
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    sys.exit(code)


if __name__ == "__main__":
    console()
