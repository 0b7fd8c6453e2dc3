"""The bodies of the dnfsim sub-commands (their parser is :mod:`dnfsim.cli`): each takes the
parsed arguments, calls dnfsim.runner and friends, prints what it wrote and returns the
exit status. Bad input raises :class:`nav.InputError` (one line, exit 2, in the CLI)."""

from __future__ import annotations

import argparse
import dataclasses
import sys

import nav
from dnfsim import bundled, runner
from dnfsim.batch.file import PROFILE_PREFIX
from dnfsim.log import live
from dnfsim.table import flight_rows, kinematic_rows, ladder_rows, result_table
from fdm_bridge import AircraftProfile, check_guidance_rate, load_profile
from nav.law import check_law_name
from nav.scenario_edit import parse_setting


def _warn(message: str) -> None:
    print(f"dnfsim: warning: {message}", file=sys.stderr)


def _progress(quiet: bool):
    """A tqdm bar on stderr for long flights (off without a terminal or with --quiet)."""
    if quiet or not sys.stderr.isatty():
        return None, lambda: None
    from tqdm import tqdm

    bars: dict[str, tqdm] = {}

    def update(model: str, t: float, duration: float) -> None:
        bar = bars.get(model)
        if bar is None:
            bar = bars[model] = tqdm(
                total=duration,
                desc=model,
                unit="s",
                leave=False,
                bar_format="{desc}: {n:.0f}/{total:.0f} s simulated {bar} {elapsed} < {remaining}",
            )
        bar.update(t - bar.n)

    def close() -> None:
        for bar in bars.values():
            bar.close()

    return update, close


def _profile_settings(args: argparse.Namespace) -> list[str]:
    """The ``--set aircraft.KEY=VALUE`` arguments (profile keys, spelled as a batch's
    sweep spells them)."""
    return [item for item in args.set if item.strip().startswith(PROFILE_PREFIX)]


def _scenario(args: argparse.Namespace) -> nav.Scenario:
    """The scenario file with the ``--set`` overrides applied (re-validated)."""
    check = check_guidance_rate if getattr(args, "aircraft", None) else None  # a flight
    profile_keys = _profile_settings(args)
    if profile_keys and check is None:
        raise nav.InputError(f"--set {profile_keys[0]}: an aircraft key, and this command "
                             "flies no aircraft")  # fmt: skip
    items = [item for item in args.set if item not in profile_keys]
    return nav.with_settings(nav.load_scenario(bundled.scenario_path(args.scenario)), items,
                             check)  # fmt: skip


def _profile(args: argparse.Namespace) -> AircraftProfile | None:
    """The ``--aircraft`` profile with the ``--set aircraft.KEY=VALUE`` overrides (``None``
    without any: the runner loads it)."""
    items = _profile_settings(args)
    if not items:
        return None
    profile = load_profile(args.aircraft)
    for item in items:
        table, key, value = parse_setting(item.strip()[len(PROFILE_PREFIX) :])
        profile = profile.with_overrides({f"{table}.{key}" if table else key: value},
                                         where=f"--set {item}")  # fmt: skip
    return profile


def _law(args: argparse.Namespace) -> str | None:
    return None if args.law is None else check_law_name(args.law, "--law", allow_files=True)


def _run_case(args: argparse.Namespace, model: str) -> dict:
    scenario = _scenario(args)
    progress, close = _progress(args.quiet)
    try:
        return runner.run_case(
            scenario,
            model,
            args.out,
            log=not args.no_log,
            log_every=args.log_every,
            figures=True,
            profile=_profile(args) if model.startswith("jsbsim:") else None,
            law=_law(args),
            force=args.force,
            progress=progress,
            warn=_warn,
            ladder=getattr(args, "ladder", False),
            live=_live(args),
        )
    finally:
        close()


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


def kinematic(args: argparse.Namespace) -> int:
    summary = _run_case(args, "kinematic")
    print(result_table(kinematic_rows(summary["kinematic"]), f"{summary['scenario']}: kinematic"))
    print(f"outputs in {args.out}/")
    live.serve_until_interrupted()
    return 0


def run(args: argparse.Namespace) -> int:
    summary = _run_case(args, f"jsbsim:{args.aircraft}")
    name = summary["jsbsim"]["aircraft"]
    print(
        result_table(kinematic_rows(summary["kinematic"]), f"{summary['scenario']}: kinematic twin")
    )
    if "kinematic_drift" in summary:
        print()
        print(
            result_table(
                kinematic_rows(summary["kinematic_drift"]),
                f"{summary['scenario']}: kinematic twin drifting in the wind",
            )
        )
    print()
    print(
        result_table(
            flight_rows(summary["jsbsim"], summary["comparison"]),
            f"{summary['scenario']}: JSBSim {name}",
        )
    )
    if "ladder" in summary:
        print()
        print(result_table(ladder_rows(summary["ladder"]), f"{summary['scenario']}: the ladder"))
    print(f"outputs in {args.out}/")
    live.serve_until_interrupted()
    return 0


def climb_table(args: argparse.Namespace) -> int:
    from dnfsim.measure_climb import run_climb_table

    for path in run_climb_table(args.aircraft, args.out, write=not args.no_write,
                             fly_checks=not args.no_checks):  # fmt: skip
        print(path)
    return 0


def identify(args: argparse.Namespace) -> int:
    from dnfsim.jsonio import write_json
    from dnfsim.ladder.identify import identify, simulate_all
    from dnfsim.models.reduced import reduced_limits
    from dnfsim.plots.common import save
    from dnfsim.plots.ladder import identification
    from fdm_bridge import load_profile

    profile = load_profile(args.aircraft)
    result, flown = identify(profile, args.autopilot, use_cache=False)
    assert flown is not None  # identified, not read back
    args.out.mkdir(parents=True, exist_ok=True)
    written = [write_json(args.out / "identified.json", result.as_dict())]
    params = result.params
    model = simulate_all(params, flown.responses, reduced_limits(profile, result.autopilot, params))
    figure = identification(flown, model, profile.name, result.residuals, params.energy)
    written.append(save(figure, args.out / "identification.png"))
    values = dataclasses.asdict(params)
    values |= {f"energy.{k}": v for k, v in values.pop("energy").items()}
    rows = [
        (k, ", ".join(f"{x:.4g}" for x in v) if isinstance(v, list | tuple) else f"{v:.4g}")
        for k, v in values.items()
    ]
    rows += [
        (f"residual RMS {name}", ", ".join(f"{k} {v:.3g}" for k, v in r.items()))
        for name, r in result.residuals.items()
    ]
    print(result_table(rows, f"reduced model of the {profile.name} ({result.autopilot})"))
    for path in written:
        print(path)
    return 0


def plot(args: argparse.Namespace) -> int:
    from dnfsim.log.reader import load_run
    from dnfsim.models import FLIGHT_KINDS
    from dnfsim.plots.data import Style, frozen_heap
    from dnfsim.plots.flight import flight_figures
    from dnfsim.plots.kinematic import kinematic_figures
    from dnfsim.plots.ladder import ladder_figures

    run = load_run(args.log)
    out = args.out or args.log.parent
    kin = run.results.get("kinematic")
    flights = [run.results[kind] for kind in FLIGHT_KINDS if kind in run.results]
    if kin is None:
        raise nav.InputError(f"{args.log}: no kinematic samples to plot")
    style = Style(fmt=args.format, dpi=args.dpi, t0=args.t0, t1=args.t1)
    with frozen_heap():  # as a run draws its own (dnfsim.runner)
        if not flights:
            written = kinematic_figures(kin, out, style)
        else:
            written = flight_figures(kin, flights[-1], out, style)  # the run's own: the top rung
            ladder = (run.summary or {}).get("ladder")
            if len(flights) > 1 and ladder:
                written += ladder_figures([kin, *flights], ladder, out, style)
    for path in written:
        print(path)
    if not run.complete:
        print(f"{args.log}: incomplete log (the run was killed): figures up to the last flush")
    return 0


def _status_text(summary: dict) -> str:
    """``status (detail)`` of a kinematic run's summary, or ``MODEL: status`` of each model
    of a closed-loop one. A model is named as in the log (its channels ``/MODEL/...``, the
    rows below: ``kinematic``, ``kinematic-drift``, ``jsbsim``), not by its summary section
    (``kinematic_drift``), so that one model has one name in the whole listing."""
    if "status" in summary:
        return f"{summary['status']} ({summary.get('detail', '')})"
    parts = [
        f"{str(section['model']).partition(':')[0]}: {section['status']}"
        for section in summary.values()
        if isinstance(section, dict) and "status" in section and "model" in section
    ]
    return "; ".join(parts)


def info(args: argparse.Namespace) -> int:
    from dnfsim.log.reader import load_run

    run = load_run(args.log)
    if not run.results:
        raise nav.InputError(f"{args.log}: a dnfsim log with no samples (the run died early)")
    versions = run.metadata.get("dnfsim.versions", {})
    rows = [
        ("file", str(args.log)),
        ("scenario", f"{run.scenario.name} ({run.scenario.source})"),
        ("aircraft", run.parameters.get("aircraft", "none (kinematic run)")),
        ("metres per unit", run.parameters.get("metres_per_unit", "-")),
        ("law", run.parameters.get("law", run.scenario.law)),
        ("complete", "yes" if run.complete else "no (cut short: read up to the last flush)"),
        ("status", _status_text(run.summary or {})),
        ("versions", ", ".join(f"{k} {v}" for k, v in versions.items())),
    ]
    for model, result in run.results.items():
        r = result.summary()
        rows.append((f"{model}: status", f"{r['status']} ({r['detail']})"))
        rows.append((f"{model}: t_end [s]", r["t_end"]))
        ca = r["closest_approach"]
        rows.append(
            (
                f"{model}: closest approach [units]",
                f"{ca['distance']:.3g} at t = {ca['t']:.1f} s, heading error "
                f"{ca['heading_error_deg']:.1f} deg",
            )
        )
    rows += [
        (f"channel {t}", f"{run.schemas[t]}, {len(c['t'])} messages")
        for t, c in sorted(run.channels.items())
    ]
    print(result_table(rows, f"{args.log}"))
    return 0


def export(args: argparse.Namespace) -> int:
    from dnfsim.log.export import export_acmi, export_csv

    if args.csv is None and args.acmi is None:
        raise nav.InputError("export: give --csv DIR and/or --acmi FILE")
    if args.csv is not None:
        for path in export_csv(args.log, args.csv):
            print(path)
    if args.acmi is not None:
        print(export_acmi(args.log, args.acmi))
    return 0


def batch(args: argparse.Namespace) -> int:
    from dnfsim.batch import run_batch

    summary = run_batch(
        bundled.batch_path(args.batch),
        args.out,
        workers=args.workers,
        scheduler=args.scheduler,
        logs=not args.no_log,
        retry_errors=args.retry_errors,
        progress=not args.quiet and sys.stderr.isatty(),
    )
    print(summary)
    print(
        f"results in {args.out}/results.csv, report in {args.out}/report.md "
        f"(and {args.out}/report.html)"
    )
    errors = sum(counts.get("error", 0) for counts in summary.counts.values())
    if errors:
        print(f"dnfsim: {errors} run(s) ended in an error (see report.md)", file=sys.stderr)
        return 1
    return 0


def suite(args: argparse.Namespace) -> int:
    from dnfsim.suite.run import run_suite

    result = run_suite(
        args.laws,
        args.out,
        aircraft=args.aircraft,
        rungs=[r.strip() for r in args.rungs.split(",") if r.strip()],
        split=args.split,
        quick=args.quick,
        workers=args.workers,
        scheduler=args.scheduler,
        logs=args.logs,
        progress=not args.quiet and sys.stderr.isatty(),
    )
    print(result)
    for skipped in result.skipped:
        _warn(f"not sized: {skipped['reason']}")
    print(f"scoreboard in {args.out}/scoreboard.md (and .json, .html), law cards in "
          f"{args.out}/cards/")  # fmt: skip
    if result.errors:
        print(f"dnfsim: {result.errors} run(s) ended in an error", file=sys.stderr)
        return 1
    return 0


def cards(args: argparse.Namespace) -> int:
    from dnfsim.suite.cards import check_suite_folder, write_cards
    from dnfsim.suite.scoreboard import write_scoreboard

    check_suite_folder(args.dir)
    print(write_scoreboard(args.dir))
    for path in write_cards(args.dir):
        print(path)
    return 0


def report(args: argparse.Namespace) -> int:
    from dnfsim.batch.report import build_report

    markdown = build_report(args.dir)
    print(markdown)
    print(markdown.with_suffix(".html"))
    return 0


def scenarios(args: argparse.Namespace) -> int:
    print(bundled.listing())
    return 0
