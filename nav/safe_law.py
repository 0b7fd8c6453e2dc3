"""A law flown under the runtime safety layer (:class:`nav.safety.BackupFilter`), and the
premise of the layer's proposition as each flight measures it (docs/safety.md): the one-step
loss after a passed command, the distance from the loiter being flown, the sample gap.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from nav.backup import MAX_LEVEL_GAMMA, Loiter, segment_distance
from nav.control import Command, clamp, wrap_angle
from nav.law import Law, law_name
from nav.safety import BackupFilter

if TYPE_CHECKING:
    from nav.law import VehicleLimits
    from nav.scenario import Scenario

LAYER = "+backup"
"""What a law's name gains under the layer (``dnf-fixedwing+backup``): a run's ``law``, and
a law the suite flies under the layer."""


def one_step_loss(backup: BackupFilter, n: Sequence[float], cmd: Command,
                  n_next: Sequence[float], lead: float = 0.0) -> float:  # fmt: skip
    """How much the flown state ``n_next`` may have lost of the predicted one's clearance
    of a backup after a lead-in of ``lead`` loiter radii (units): a bound from its geometry,
    ``|dp| + rho |d chi| + V_g,max |d tan(gamma)| / level_gain + |d drift|`` (a backup
    moves with the position, turns with the course about it with the lever arm ``rho = R
    hypot(lead, 1)`` of its circle's centre, its band moves with the level-off, its drift
    with the bank). Its largest value over a flight is the one-step part of the tracking
    bound delta (docs/safety.md)."""
    x, y, z, bank, gamma, chi = backup.predict(n, cmd)
    g = MAX_LEVEL_GAMMA
    r, v_max = backup.speeds_at(z)
    d_tan = math.tan(clamp(n_next[4], -g, g)) - math.tan(clamp(gamma, -g, g))
    d_drift = max(abs(backup.drift(n_next[3], side, r, v_max) - backup.drift(bank, side, r, v_max))
                  for side in (1.0, -1.0))  # fmt: skip
    return (
        math.dist((x, y, z), n_next[:3])
        + r * math.hypot(lead, 1.0) * abs(wrap_angle(n_next[5] - chi))
        + v_max * abs(d_tan) / backup.level_gain
        + d_drift
    )


def loiter_offset(loiter: Loiter, n: Sequence[float]) -> float:
    """The distance (units) of the vehicle at ``n`` from the backup -- its lead-in and its
    loiter's circle, thickened by its ``drift`` -- and its altitude band: while the backup
    flies, its largest value is the loiter part of delta."""
    x, y, z = n[0], n[1], n[2]
    cx, cy, r, _, z_lo, z_hi, _, drift, lead, _ = loiter
    dz = z_lo - z if z < z_lo else (z - z_hi if z > z_hi else 0.0)
    off = abs(math.hypot(x - cx, y - cy) - r)
    if lead:
        off = min(off, segment_distance(x, y, *loiter.lead_in()))
    return math.hypot(max(off - drift, 0.0), dz)


class SafeLaw:
    """A law flown under a :class:`BackupFilter`: ``SafeLaw(law, filter)(n) -> Command``
    through the interface of :mod:`nav.law`.

    Per call it keeps ``last_overridden`` (the backup flew the last command: the flag the
    loop logs per sample), and counts ``samples`` and ``overrides`` (the override share is
    their ratio). ``name`` is the law's, with ``+backup``. It measures the tracking bound
    of the proposition (docs/safety.md) on the states it is called with: ``delta_step``,
    the largest :func:`one_step_loss` after a passed command (A6's ``delta_s``), and
    ``delta_loiter``, the largest :func:`loiter_offset` from a loiter flown the sample
    before (A6's ``delta_L``); ``delta_step_excess``, the largest excess of a one-step loss
    over the filter's step bound at that altitude (the proposition's ``delta_s'``), and
    ``v_ground_max``, the largest ground speed at the altitudes flown (``V_g,max``). The premise
    check is :meth:`measured`. ``flown`` keeps, per overridden sample, its index and the
    backup flown from it (what :meth:`measured` measures the true state against).
    """

    def __init__(self, law: Law, backup: BackupFilter, name: str):
        self.law = law
        self.filter = backup
        self.name = name
        self.last_overridden = False
        self.samples = 0
        self.overrides = 0
        self.delta_step = 0.0
        self.delta_step_excess = 0.0
        self.delta_loiter = 0.0
        self.v_ground_max = 0.0
        self.flown: list[tuple[int, Loiter]] = []
        self._last: tuple[Sequence[float], Command, Loiter | None] | None = None

    def __call__(self, n: Sequence[float]) -> Command:
        """The command to fly at state ``n``."""
        last = self._last
        if last is not None:
            if last[2] is None:
                f = self.filter
                loss = one_step_loss(f, *last[:2], n)
                self.delta_step = max(self.delta_step, loss)
                # each backup's loss against its own step bound: both grow linearly with the
                # lever arm, so the largest excess is the shortest lead-in's or the longest's
                short, long = f.leads[0], f.leads[-1]
                excess = max(
                    (loss if short == 0.0 else one_step_loss(f, *last[:2], n, short))
                    - f.step_bound(n[2], short),
                    one_step_loss(f, *last[:2], n, long) - f.step_bound(n[2], long),
                )
                self.delta_step_excess = max(self.delta_step_excess, excess)
            else:
                self.delta_loiter = max(self.delta_loiter, loiter_offset(last[2], n))
        self.v_ground_max = max(self.v_ground_max, self.filter.speeds_at(n[2])[1])
        cmd, overridden = self.filter(n, self.law(n))
        self._last = (n, cmd, self.filter.loiter)
        if overridden:
            self.flown.append((self.samples, self.filter.loiter))
        self.last_overridden = overridden
        self.samples += 1
        self.overrides += overridden
        return cmd

    def measured(self, truth: np.ndarray | None = None,
                 seen: np.ndarray | None = None) -> dict[str, float | bool]:  # fmt: skip
        """The premise A6 as measured on this flight (units): ``delta_step`` (the largest
        one-step loss), ``delta_step_excess`` (``delta_s'``), ``delta_loiter``
        (``delta_L``), ``sample_gap`` (``V_g,max h / 2``: how far the path strays between
        samples), and ``premise_held``: ``margin + e_s > delta_s' + max(delta_L, e) + V_g,max
        h / 2``, the proposition's condition (docs/safety.md) -- where it held, the
        clearance it promises is the left side less the right.

        ``truth`` and ``seen``: the flight's true states and the states the law was called
        with, one row per call (``(N, >= 6)``, :mod:`nav.sensors` layout). Given, ``delta_L``
        is the true state's distance from the backup flown (not the sensed one's) and
        ``sensing_error`` ``e``, the largest distance of the true position from the sensed
        one, which the filter's ``sensing_inflation`` ``e_s`` (0 without sensor errors)
        must cover while the law flies. Without them (the law saw the truth) ``delta_L`` is
        the one measured on the calls and ``e`` is 0."""
        f = self.filter
        gap = self.v_ground_max * f.period / 2.0
        loiter, error = self.delta_loiter, 0.0
        if truth is not None:
            last = len(truth) - 1
            loiter = max((loiter_offset(b, truth[k + 1]) for k, b in self.flown if k < last),
                         default=0.0)  # fmt: skip
            if seen is not None and len(seen):
                error = float(np.max(np.linalg.norm(truth[:, :3] - seen[:, :3], axis=1)))
        spent = self.delta_step_excess + max(loiter, error) + gap
        return {
            "delta_step": self.delta_step,
            "delta_step_excess": self.delta_step_excess,
            "delta_loiter": loiter,
            "sample_gap": gap,
            "sensing_error": error,
            "sensing_inflation": f.sensing_inflation,
            "premise_held": f.margin + f.sensing_inflation > spent,
        }


def measured_premise(law: Law, truth: np.ndarray | None = None,
                     seen: np.ndarray | None = None) -> dict[str, float | bool] | None:  # fmt: skip
    """:meth:`SafeLaw.measured` of a law flown under the layer (on the flight's ``truth`` and
    ``seen`` states), ``None`` for any other."""
    return law.measured(truth, seen) if isinstance(law, SafeLaw) else None


def safe_law(
    law: Law,
    scenario: Scenario,
    vehicle: VehicleLimits,
    margin: float,
    *,
    period: float,
    **options: Any,
) -> SafeLaw:
    """``law`` made safe for ``scenario``'s workspace and ``vehicle``: a :class:`SafeLaw`
    over a :class:`BackupFilter` with the scenario's obstacles, boundary and ``k_phi``.
    ``period``: the loop's guidance period (``1 / flight.guidance_rate_hz`` on an aircraft,
    ``1 / control.rate_hz`` on the kinematic model); ``options``: the filter's keyword-only
    parameters (``floor_down``, ``wind_units``, ``g_units``, ``turn_lag``, ...)."""
    centers, radii_sum, r_bound = scenario.workspace.chord_geometry()
    k_phi = scenario.control.k_phi
    backup = BackupFilter(centers, radii_sum, r_bound, vehicle, margin, period, k_phi, **options)
    return SafeLaw(law, backup, law_name(law, scenario.law) + LAYER)
