"""Engine management shared by both autopilots: the mixture of a piston engine leaned for
best power with altitude (what a pilot, or an automatic mixture control, does).

JSBSim's piston model burns at the equivalence ratio ``1.3 * mixture * p0 / p``: a full
rich mixture (1) at 3000 m is too rich to run (the c172p's engine stops; at 2500 m it
makes 97 of its 180 hp). Measured on the c172p and J3Cub at 500, 2000 and 4000 m, full
throttle, the power peaks at ``mixture = 1.1 * p / p0`` (capped at 1) at every altitude.
"""

from fdm_bridge.autopilot.components import function, prop, v
from fdm_bridge.properties import CONTROL, STATE

MIXTURE_PER_PRESSURE_RATIO = 1.1
RATE_HZ = 10.0  # the channel's rate
SEA_LEVEL_PRESSURE_PSF = 2116.22


def best_power_mixture(pressure_psf: float) -> float:
    """The mixture command of best power at an ambient pressure (psf)."""
    return min(1.0, MIXTURE_PER_PRESSURE_RATIO * pressure_psf / SEA_LEVEL_PRESSURE_PSF)


def channel(execute: str) -> str:
    """The ``<channel>`` that leans the mixture in flight (``execute``: its attributes)."""
    mixture = function(
        CONTROL.mixture_cmd_norm,
        f"<product>{v(MIXTURE_PER_PRESSURE_RATIO / SEA_LEVEL_PRESSURE_PSF)}"
        f"{prop(STATE.pressure_psf)}</product>",
        clip=(0.0, 1.0),
    )
    return f'<channel name="dnf-engine" {execute}>{mixture}</channel>'
