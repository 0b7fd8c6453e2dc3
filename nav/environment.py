"""The air a scenario flies in: steady wind, turbulence and discrete gusts (``[environment]``).

Pure data and conventions; :mod:`fdm_bridge` puts them into JSBSim, :func:`nav.simulate`
drifts the kinematic twin with the steady wind.

Conventions
-----------
* The steady wind is given meteorologically, ``wind_speed_mps`` and ``wind_from_deg`` (the
  direction it comes **from**, degrees true) with an optional ``wind_down_mps`` (positive:
  a downdraft), or as ``wind_ned_mps = [north, east, down]``, the velocity of the air
  mass (the direction it blows **to**). Internally it is always the air-mass velocity,
  :attr:`EnvironmentParams.wind_ned_mps`.
* Turbulence is Milspec Dryden: a level (``light``, ``moderate``, ``severe``, as MIL-F-8785C
  probabilities of exceedance) or an explicit JSBSim ``turbulence_severity`` (1..7) and/or
  ``turbulence_wind_20ft_mps`` (the amplitude below 1000 ft; above 2000 ft only the
  severity counts). ``turbulence_seed`` (1 .. 2**31 - 2) fixes it; by default it is derived
  from the scenario seed (:func:`derive_seed`), so the same scenario repeats the same air.
* A gust is JSBSim's 1-cosine gust: it ramps up over ``ramp_s``, holds ``hold_s`` and
  decays over ``decay_s``, with ``magnitude_mps`` along ``direction`` in ``frame``
  (``ned``, ``body`` or ``wind``). JSBSim runs one gust at a time, so gusts may not overlap.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

TURBULENCE_LEVELS = {"none": 0, "light": 3, "moderate": 4, "severe": 6}
"""Level name -> JSBSim Milspec severity (MIL-F-8785C: 1e-2, 1e-3, 1e-5 exceedance)."""
GUST_FRAMES = ("body", "wind", "ned")
"""The frames a gust's direction may be given in."""
TURBULENCE_SEED_RANGE = (1, 2**31 - 2)
"""Seeds the flight model's turbulence generator distinguishes (0, 1 and 2**31 - 1 give the
same sequence; larger values saturate)."""
MAX_WIND_MPS = 60.0


@dataclass(frozen=True)
class Gust:
    """One 1-cosine gust (times in s from the start of the flight, magnitude in m/s)."""

    start_s: float
    ramp_s: float
    hold_s: float
    decay_s: float
    magnitude_mps: float
    direction: tuple[float, float, float]
    frame: str = "ned"

    @property
    def end_s(self) -> float:
        """When the gust has decayed."""
        return self.start_s + self.ramp_s + self.hold_s + self.decay_s


@dataclass(frozen=True)
class EnvironmentParams:
    """The ``[environment]`` table (still air when empty).

    Attributes
    ----------
    wind_ned_mps : steady wind, the air-mass velocity NED (blows to), m/s.
    turbulence : the level name, or ``"custom"`` for an explicit severity / 20-ft wind.
    turbulence_severity : JSBSim Milspec severity 0..7 (0: no turbulence).
    turbulence_wind_20ft_mps : the 20-ft wind that sets the amplitude below 1000 ft, m/s.
    turbulence_seed : JSBSim's turbulence seed; ``None``: derived from the scenario seed.
    gusts : the discrete gusts, in time order.
    """

    wind_ned_mps: tuple[float, float, float] = (0.0, 0.0, 0.0)
    turbulence: str = "none"
    turbulence_severity: int = 0
    turbulence_wind_20ft_mps: float = 0.0
    turbulence_seed: int | None = None
    gusts: tuple[Gust, ...] = ()

    @property
    def has_wind(self) -> bool:
        return any(self.wind_ned_mps)

    @property
    def has_turbulence(self) -> bool:
        return self.turbulence_severity > 0 or self.turbulence_wind_20ft_mps > 0

    @property
    def still_air(self) -> bool:
        return not (self.has_wind or self.has_turbulence or self.gusts)

    @property
    def wind_speed_mps(self) -> float:
        """Horizontal steady wind speed."""
        return math.hypot(self.wind_ned_mps[0], self.wind_ned_mps[1])

    @property
    def wind_from_deg(self) -> float:
        """Where the steady wind comes from, degrees true in [0, 360)."""
        n, e = self.wind_ned_mps[0], self.wind_ned_mps[1]
        return math.degrees(math.atan2(-e, -n)) % 360.0


def wind_from_meteorological(
    speed_mps: float, from_deg: float, down_mps: float = 0.0
) -> tuple[float, float, float]:
    """Air-mass velocity NED of a wind of ``speed_mps`` coming from ``from_deg`` (true)."""
    to = math.radians(from_deg) + math.pi
    return (speed_mps * math.cos(to) + 0.0, speed_mps * math.sin(to) + 0.0, down_mps + 0.0)


def derive_seed(scenario_seed: int | None, stream: str) -> int:
    """A seed for one random stream (``"turbulence"``, ``"sensors"``) of a scenario: a pure
    function of the scenario seed (``None`` counts as 0) and the stream's name, in
    :data:`TURBULENCE_SEED_RANGE`."""
    tag = int.from_bytes(stream.encode(), "little")
    state = np.random.SeedSequence([scenario_seed or 0, tag]).generate_state(1)[0]
    lo, hi = TURBULENCE_SEED_RANGE
    return int(state) % (hi - lo + 1) + lo
