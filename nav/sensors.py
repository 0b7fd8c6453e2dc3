"""What the law sees: the true state corrupted by sensor errors (``[sensors]``).

The sensed state has the layout of the law's state plus the airspeed the guidance adapter
reads: ``(x, y, z, bank, elevation, azimuth, airspeed)`` with the position in workspace
units, angles in rad (for an aircraft the elevation is its flight-path angle and the
azimuth its course), airspeed in m/s (NaN for the kinematic vehicle, which has none).

Each sample: constant biases plus white Gaussian noise (position sigma in metres, bank and
elevation sigma ``attitude_sigma_deg``, azimuth/course sigma ``course_sigma_deg``, airspeed
sigma), then a GPS-like position fix: the position is updated at ``update_rate_hz`` and
held in between (the other channels every sample), then a latency: the law sees the sample
taken ``latency_s`` earlier (a whole number of sample periods; before the first such
sample, the first one). Seeded: the same seed gives the same errors.
Statuses, clearances and comparisons always use the true state.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

BLOCK = 1024  # noise samples drawn at once
BOUND_SIGMAS = 5.0
"""How many sigmas of noise :func:`error_bound` allows: the position error's norm (three
axes) exceeds ``5 sigma`` in a sample with probability ``P(chi2_3 > 25) = 1.5e-5``, a
course error with ``5.7e-7`` (about one position sample in a 600 s flight at 20 Hz in five
flights; docs/safety.md)."""


@dataclass(frozen=True)
class SensorParams:
    """The ``[sensors]`` table (perfect sensors when empty); biases are constant."""

    position_sigma_m: float = 0.0
    attitude_sigma_deg: float = 0.0
    course_sigma_deg: float = 0.0
    airspeed_sigma_mps: float = 0.0
    position_bias_m: tuple[float, float, float] = (0.0, 0.0, 0.0)
    attitude_bias_deg: tuple[float, float] = (0.0, 0.0)  # bank, elevation
    course_bias_deg: float = 0.0
    airspeed_bias_mps: float = 0.0
    latency_s: float = 0.0
    update_rate_hz: float | None = None  # position fixes; None: every sample
    seed: int | None = None  # None: derived from the scenario seed

    @property
    def enabled(self) -> bool:
        return self != SensorParams(seed=self.seed)


class ErrorBound(NamedTuple):
    """A bound on what the law sees minus the truth of the moment it was taken
    (:func:`error_bound`): ``position_noise`` (units, the norm) and ``course_noise`` (rad)
    of one sample's noise, ``position_bias`` (units, the norm of the constant error),
    ``latency_s``, how late the sensed state is, and ``hold_s``, how long a position fix is
    held (0: a fix every sample)."""

    position_noise: float = 0.0
    course_noise: float = 0.0
    position_bias: float = 0.0
    latency_s: float = 0.0
    hold_s: float = 0.0


PERFECT = ErrorBound()
"""No sensing error: the law sees the true state."""


def error_bound(params: SensorParams, metres_per_unit: float,
                sigmas: float = BOUND_SIGMAS) -> ErrorBound:  # fmt: skip
    """The sensing error the safety layer allows for (docs/safety.md): ``sigmas`` noise
    sigmas of the position's norm and of the course, the position's bias, the latency and
    the fix's hold (``1 / update_rate_hz``). The course's bias is left out: a constant
    course error only disturbs how the backup is tracked, which each flight measures."""
    hold = 0.0 if params.update_rate_hz is None else 1.0 / params.update_rate_hz
    return ErrorBound(
        sigmas * params.position_sigma_m / metres_per_unit,
        math.radians(sigmas * params.course_sigma_deg),
        math.hypot(*params.position_bias_m) / metres_per_unit,
        params.latency_s,
        hold,
    )


class Sensors:
    """The sensor model for one run (stateful: noise stream, held fix, delay line).

    Parameters
    ----------
    params : the scenario's ``[sensors]``.
    period_s : the sample period of the law it feeds.
    metres_per_unit : the workspace scale (position errors are given in metres).
    seed : the noise seed.
    """

    def __init__(self, params: SensorParams, period_s: float, metres_per_unit: float, seed: int):
        d2r = math.radians
        self._sigma = np.array(
            [params.position_sigma_m / metres_per_unit] * 3
            + [d2r(params.attitude_sigma_deg)] * 2
            + [d2r(params.course_sigma_deg), params.airspeed_sigma_mps]
        )
        self._bias = (
            *(b / metres_per_unit for b in params.position_bias_m),
            d2r(params.attitude_bias_deg[0]),
            d2r(params.attitude_bias_deg[1]),
            d2r(params.course_bias_deg),
            params.airspeed_bias_mps,
        )
        self._rng = np.random.default_rng(seed)
        self._noise: list[list[float]] = []
        self._fix_period = 0.0 if params.update_rate_hz is None else 1.0 / params.update_rate_hz
        self._next_fix = -math.inf
        self._fix: tuple[float, float, float] = (0.0, 0.0, 0.0)
        self._delay = deque(maxlen=round(params.latency_s / period_s) + 1)

    def _draw(self) -> list[float]:
        if not self._noise:
            self._noise = (self._rng.standard_normal((BLOCK, 7)) * self._sigma).tolist()[::-1]
        return self._noise.pop()

    def __call__(self, t: float, truth: tuple[float, ...]) -> tuple[float, ...]:
        """The state the law sees at time ``t`` (s) given the true one."""
        noise = self._draw()
        sensed = [v + b + w for v, b, w in zip(truth, self._bias, noise, strict=True)]
        if t >= self._next_fix - 1e-9:
            self._fix = (sensed[0], sensed[1], sensed[2])
            self._next_fix = t + self._fix_period
        sensed[0:3] = self._fix
        self._delay.append(tuple(sensed))
        return self._delay[0]
