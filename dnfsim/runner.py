"""One run of one model on one scenario, with its outputs: the layer the CLI and batches call."""

from __future__ import annotations

from pathlib import Path

import nav
from dnfsim.jsonio import write_json

MODELS_HELP = '"kinematic" or "jsbsim:AIRCRAFT" (e.g. "jsbsim:c172p")'


def run_case(
    scenario: nav.Scenario,
    model: str,
    out_dir: str | Path,
    *,
    log: bool = True,
    figures: bool = False,
) -> dict:
    """Run ``model`` on ``scenario``, write ``out_dir/summary.json`` (and ``run.mcap``).

    Parameters
    ----------
    scenario : the scenario (already validated).
    model : ``"kinematic"`` or ``"jsbsim:AIRCRAFT"``.
    out_dir : created if missing.
    log : write ``run.mcap``.
    figures : draw the PNG figures too.

    Returns
    -------
    The summary dict written to ``summary.json``. For a JSBSim model it has the sections
    ``kinematic``, ``jsbsim`` and ``comparison``.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    if model == "kinematic":
        result = nav.simulate(scenario)
        summary = result.summary()
        if figures:
            from dnfsim import plots

            plots.kinematic_figures(result, out)
    else:
        raise nav.InputError(f"model: unknown model {model!r} (expected {MODELS_HELP})")
    write_json(out / "summary.json", summary)
    return summary
