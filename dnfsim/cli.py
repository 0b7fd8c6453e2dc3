"""``dnfsim`` command line: thin wrappers over :mod:`dnfsim.runner` and friends.

Bad input ends with one line on stderr (``dnfsim: error: ...``) and exit status 2; a run
interrupted with Ctrl-C exits 130 after its files are closed properly.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import nav
from dnfsim import __version__, runner
from dnfsim.table import flight_rows, kinematic_rows, result_table


def _cmd_kinematic(args: argparse.Namespace) -> int:
    scenario = nav.load_scenario(args.scenario)
    summary = runner.run_case(scenario, "kinematic", args.out, log=not args.no_log, figures=True)
    print(result_table(kinematic_rows(summary), f"{scenario.name}: kinematic"))
    print(f"outputs in {args.out}/")
    return 0


def _cmd_run(args: argparse.Namespace) -> int:
    scenario = nav.load_scenario(args.scenario)
    summary = runner.run_case(
        scenario, f"jsbsim:{args.aircraft}", args.out, log=not args.no_log, figures=True
    )
    print(result_table(kinematic_rows(summary["kinematic"]), f"{scenario.name}: kinematic twin"))
    print()
    print(result_table(flight_rows(summary["jsbsim"], summary["comparison"]),
                       f"{scenario.name}: JSBSim {args.aircraft}"))  # fmt: skip
    print(f"outputs in {args.out}/")
    return 0


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of every sub-command."""
    parser = argparse.ArgumentParser(prog="dnfsim", description=__doc__.splitlines()[0])
    parser.add_argument("--version", action="version", version=f"dnfsim {__version__}")
    sub = parser.add_subparsers(dest="command", required=True)

    p = sub.add_parser("kinematic", help="run the paper's kinematic model on a scenario")
    p.add_argument("scenario", type=Path, help="scenario TOML file")
    p.add_argument("--out", type=Path, default=Path("out/kinematic"), help="output folder")
    p.add_argument("--no-log", action="store_true", help="do not write run.mcap")
    p.set_defaults(func=_cmd_kinematic)

    p = sub.add_parser("run", help="fly a scenario on JSBSim beside its kinematic twin")
    p.add_argument("scenario", type=Path, help="scenario TOML file")
    p.add_argument("--aircraft", default="c172p", help="profile name or .toml path")
    p.add_argument("--out", type=Path, default=Path("out/run"), help="output folder")
    p.add_argument("--no-log", action="store_true", help="do not write run.mcap")
    p.set_defaults(func=_cmd_run)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``dnfsim`` console script."""
    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except nav.InputError as err:
        print(f"dnfsim: error: {err}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("dnfsim: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
