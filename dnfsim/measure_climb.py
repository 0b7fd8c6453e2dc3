"""``dnfsim climb-table``: measure an aircraft's sustained climb and descent on JSBSim, write
the table into its profile file, draw it, and fly the inner loops' checks with it."""

from __future__ import annotations

import math
import sys
from collections.abc import Callable
from pathlib import Path

from dnfsim.plots.climb_table import climb_table_figure, climbing_turn_figure, step_responses_figure
from fdm_bridge.autopilot import AUTOPILOTS, checks
from fdm_bridge.climb_measure import measure
from fdm_bridge.climb_table import replace_section
from fdm_bridge.profile import AircraftProfile, load_profile, profile_from_text

CLIMBING_TURN_S = 300.0
CLIMBING_TURN_EXCESS_RAD = math.radians(3.0)


def _say(message: str) -> None:
    print(message, file=sys.stderr, flush=True)


def run_climb_table(
    aircraft: str,
    out_dir: Path,
    write: bool = True,
    progress: Callable[[str], None] | None = _say,
    fly_checks: bool = True,
) -> list[Path]:
    """Measure the climb table of ``aircraft`` (a bundled profile name or a profile path)
    and draw it; with ``write``, put it into the profile file as its ``[climb_table]``
    (replacing the old one; every other line, comments included, is kept); with
    ``fly_checks``, fly both autopilots with the new table (:func:`autopilot_figures`).

    Returns
    -------
    list[Path]
        The files written: ``out_dir/climb_table_NAME.png`` (the figure),
        ``out_dir/climb_table_NAME.toml`` (the section alone), the checks' figures, and the
        profile file when ``write``.

    Raises
    ------
    ProfileError
        The profile cannot be loaded, or the file it would write does not validate.
    FlightModelError
        JSBSim fails, or cannot fly a whole altitude of the grid.
    """
    profile = load_profile(aircraft)
    table = measure(profile, progress=progress)
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    section = table.to_toml()
    title = f"{profile.name} ({profile.model})"
    written = [climb_table_figure(table, title, out_dir / f"climb_table_{profile.name}.png")]
    alone = out_dir / f"climb_table_{profile.name}.toml"
    alone.write_text(section, encoding="utf-8")
    written.append(alone)
    text = replace_section(profile.source.read_text(encoding="utf-8"), section)
    measured = profile_from_text(text, profile.source)  # validates before it is written
    if write:
        profile.source.write_text(text, encoding="utf-8")
        written.append(profile.source)
    if fly_checks:
        if progress is not None:
            progress(f"{profile.name}: flying the inner loops' checks")
        written += autopilot_figures(measured, out_dir)
    return written


def autopilot_figures(profile: AircraftProfile, out_dir: Path) -> list[Path]:
    """Fly every autopilot's step responses at the guidance's floor speed and at cruise,
    and the climbing turn (3 deg more climb than the table has, at cruise, in the steepest
    bank), and draw them: ``steps_NAME.png``, ``climbing_turn_NAME.png``."""
    Path(out_dir).mkdir(parents=True, exist_ok=True)
    env = profile.envelope
    speeds = (checks.floor_airspeed_mps(profile), env.cruise_airspeed_mps)
    steps = [
        checks.step_response(profile, autopilot, kind, cas)
        for kind in checks.STEPS
        for cas in speeds
        for autopilot in AUTOPILOTS
    ]
    gamma = env.max_climb_gamma_rad
    if profile.climb_table is not None:
        climb = profile.climb_table.max_climb_rad_at(
            env.cruise_airspeed_mps, env.max_bank_rad, profile.trim.altitude_m
        )
        gamma = max(climb, 0.0) + CLIMBING_TURN_EXCESS_RAD
    turns = [
        checks.climbing_turn(
            profile, autopilot, gamma, env.max_bank_rad, env.cruise_airspeed_mps, CLIMBING_TURN_S
        )  # fmt: skip
        for autopilot in AUTOPILOTS
    ]
    title = f"{profile.name} ({profile.model})"
    turn_title = (
        f"{title}: gamma {math.degrees(gamma):.1f} deg asked in a "
        f"{math.degrees(env.max_bank_rad):.0f} deg bank at {env.cruise_airspeed_mps:g} m/s CAS"
    )
    return [
        step_responses_figure(steps, title, Path(out_dir) / f"steps_{profile.name}.png"),
        climbing_turn_figure(
            turns, turn_title, Path(out_dir) / f"climbing_turn_{profile.name}.png"
        ),
    ]
