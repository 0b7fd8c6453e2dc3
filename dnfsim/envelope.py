"""``dnfsim envelope``: measure an aircraft's sustained climb and descent on JSBSim, write
the table into its profile file, draw it."""

from __future__ import annotations

import sys
from collections.abc import Callable
from pathlib import Path

from dnfsim.plots.envelope import climb_table_figure
from fdm_bridge.climb_table import ClimbTable, replace_section
from fdm_bridge.envelope import measure
from fdm_bridge.profile import load_profile, profile_from_text


def _say(message: str) -> None:
    print(message, file=sys.stderr, flush=True)


def run_envelope(
    aircraft: str,
    out_dir: Path,
    write: bool = True,
    progress: Callable[[str], None] | None = _say,
) -> list[Path]:
    """Measure the climb table of ``aircraft`` (a bundled profile name or a profile path)
    and draw it; with ``write``, put it into the profile file as its ``[climb_table]``
    (replacing the old one; every other line, comments included, is kept).

    Returns
    -------
    list[Path]
        The files written: the figure ``out_dir/climb_table_NAME.png``, the table alone
        ``out_dir/climb_table_NAME.toml``, and the profile file when ``write``.

    Raises
    ------
    ProfileError
        The profile cannot be loaded, or the file it would write does not validate.
    FlightModelError
        JSBSim fails, or cannot fly a whole altitude of the grid.
    """
    profile = load_profile(aircraft)
    table: ClimbTable = measure(profile, progress=progress)
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    section = table.to_toml()
    written = [
        climb_table_figure(
            table, f"{profile.name} ({profile.model})", out_dir / f"climb_table_{profile.name}.png"
        )
    ]
    alone = out_dir / f"climb_table_{profile.name}.toml"
    alone.write_text(section, encoding="utf-8")
    written.append(alone)
    if write:
        text = replace_section(profile.source.read_text(encoding="utf-8"), section)
        profile_from_text(text, profile.source)  # validates before it is written
        profile.source.write_text(text, encoding="utf-8")
        written.append(profile.source)
    return written
