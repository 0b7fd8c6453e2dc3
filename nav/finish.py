r"""One finish line for every model: the capture sphere, the gate, the closest approach.

Every model (the kinematic twin, the ladder's rungs, the JSBSim aircraft) is judged on its
navigation state in the law's terms, ``n = [x, y, z, phi1, phi2, phi3]`` (units, rad), where
for an aircraft the elevation is its flight-path angle gamma and the azimuth its course:

* **capture** -- the first sample inside the sphere of radius ``capture_radius`` about the
  target; ``arrived`` when there the heading error ``|wrap(phi3 - psi_d)|`` and ``|gamma|``
  are within their tolerances, ``captured`` otherwise;
* **gate** -- suited to fixed-wing aircraft, which cannot stop at a point: the first crossing
  of the target's lateral plane ``x = J_Id^T (n1 - n1d) = 0`` from behind (``x < 0`` to
  ``x >= 0``) within ``gate_radius`` of the target, interpolated linearly between the two
  samples; the lateral miss (along the target's right axis ``[-sin psi_d, cos psi_d, 0]``)
  and the vertical miss (down positive) there, and the heading and gamma errors;
* **closest approach** -- the smallest distance to the target over the whole run, and the
  errors there. Every model flies on past its capture (until it leaves the sphere, at most
  ``fly_past_s``: the one stop rule, :mod:`nav.monitor`), so that this is the true closest
  approach.

These functions judge a run's arrays for its summary; the run itself is stopped, sample by
sample, by :class:`nav.monitor.FinishMonitor` on the same definitions.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from nav.scenario import Scenario

DEFAULT_CAPTURE_RADIUS = 5.0
DEFAULT_HEADING_TOLERANCE_DEG = 15.0
DEFAULT_GAMMA_TOLERANCE_DEG = 5.0  # without an aircraft: the c172p's sustained climb


@dataclass(frozen=True)
class FinishLine:
    """The finish line's settings (units, rad, s)."""

    capture_radius: float = DEFAULT_CAPTURE_RADIUS
    heading_tolerance: float = math.radians(DEFAULT_HEADING_TOLERANCE_DEG)
    gamma_tolerance: float = math.radians(DEFAULT_GAMMA_TOLERANCE_DEG)
    gate_radius: float = DEFAULT_CAPTURE_RADIUS
    fly_past_s: float = 60.0

    def aligned(self, heading_error: float, gamma: float) -> bool:
        """Heading error and flight-path angle (rad) inside the tolerances."""
        return abs(heading_error) <= self.heading_tolerance and abs(gamma) <= self.gamma_tolerance

    def as_dict(self) -> dict:
        """The settings for ``summary.json`` (degrees, without the float noise of the
        conversion: 15 deg is 15, not 14.999999999999998)."""
        return {
            "radius": self.capture_radius,
            "heading_tolerance_deg": round(math.degrees(self.heading_tolerance), 9),
            "gamma_tolerance_deg": round(math.degrees(self.gamma_tolerance), 9),
            "gate_radius": self.gate_radius,
            "fly_past_s": self.fly_past_s,
        }


def finish_line(
    scenario: Scenario,
    radius: float | None = None,
    heading_tolerance: float | None = None,
    gamma_tolerance: float | None = None,
) -> FinishLine:
    """The scenario's finish line: its ``[flight]`` keys where given, else the defaults
    passed in (an aircraft profile's), else this module's defaults."""
    fl = scenario.flight
    r = fl.capture_radius if fl.capture_radius is not None else radius
    r = DEFAULT_CAPTURE_RADIUS if r is None else r
    hdg = (
        math.radians(fl.heading_tolerance_deg)
        if fl.heading_tolerance_deg is not None
        else heading_tolerance
    )
    gam = (
        math.radians(fl.gamma_tolerance_deg)
        if fl.gamma_tolerance_deg is not None
        else gamma_tolerance
    )
    return FinishLine(
        capture_radius=r,
        heading_tolerance=math.radians(DEFAULT_HEADING_TOLERANCE_DEG) if hdg is None else hdg,
        gamma_tolerance=math.radians(DEFAULT_GAMMA_TOLERANCE_DEG) if gam is None else gam,
        gate_radius=r if fl.gate_radius is None else fl.gate_radius,
        fly_past_s=fl.fly_past_s,
    )


def _wrap(a: np.ndarray | float) -> np.ndarray:
    w = np.remainder(np.asarray(a, dtype=float) + np.pi, 2 * np.pi) - np.pi
    return np.where(w == -np.pi, np.pi, w)


def _errors(n_row: np.ndarray, target_azimuth: float, finish: FinishLine | None = None) -> dict:
    """``{"heading_error_deg", "gamma_error_deg"}`` of a state row, and ``"aligned"`` on
    ``finish`` when given."""
    heading = float(np.degrees(_wrap(n_row[5] - target_azimuth)))
    gamma = float(np.degrees(n_row[4]))
    out = {"heading_error_deg": heading, "gamma_error_deg": gamma}
    if finish is not None:
        out["aligned"] = finish.aligned(math.radians(heading), math.radians(gamma))
    return out


def capture(
    t: np.ndarray, n: np.ndarray, target_ned, target_azimuth: float, finish: FinishLine
) -> dict | None:
    """The first entry into the capture sphere, or ``None``: ``{"t", "position_error",
    "heading_error_deg", "gamma_error_deg", "aligned"}`` (the errors at the first sample
    inside, as the run loops decide it)."""
    d = np.linalg.norm(n[:, :3] - np.asarray(target_ned, dtype=float), axis=1)
    inside = np.flatnonzero(d <= finish.capture_radius)
    if inside.size == 0:
        return None
    i = int(inside[0])
    return {
        "t": float(t[i]),
        "position_error": float(d[i]),
        **_errors(n[i], target_azimuth, finish),
    }


def gate(
    t: np.ndarray, n: np.ndarray, target_ned, target_azimuth: float, finish: FinishLine
) -> dict | None:
    """The first crossing of the target's lateral plane from behind within ``gate_radius``
    (see the module docstring), or ``None``: ``{"t", "lateral_miss", "vertical_miss",
    "miss", "heading_error_deg", "gamma_error_deg", "aligned"}``."""
    if len(t) < 2:
        return None
    axis = np.array([math.cos(target_azimuth), math.sin(target_azimuth), 0.0])
    right = np.array([-math.sin(target_azimuth), math.cos(target_azimuth), 0.0])
    d = n[:, :3] - np.asarray(target_ned, dtype=float)
    x = d @ axis
    crossing = np.flatnonzero((x[:-1] < 0.0) & (x[1:] >= 0.0))
    for i in crossing:
        s = -x[i] / (x[i + 1] - x[i])  # in (0, 1]
        p = d[i] + s * (d[i + 1] - d[i])
        lateral, vertical = float(p @ right), float(p[2])
        if math.hypot(lateral, vertical) > finish.gate_radius:
            continue
        row = n[i] + s * np.r_[n[i + 1, :3] - n[i, :3], n[i + 1, 3:] - n[i, 3:]]
        row[5] = n[i, 5] + s * float(_wrap(n[i + 1, 5] - n[i, 5]))
        return {
            "t": float(t[i] + s * (t[i + 1] - t[i])),
            "lateral_miss": lateral,
            "vertical_miss": vertical,
            "miss": math.hypot(lateral, vertical),
            **_errors(row, target_azimuth, finish),
        }
    return None


def closest_approach(t: np.ndarray, n: np.ndarray, target_ned, target_azimuth: float) -> dict:
    """The sample nearest the target: ``{"distance", "t", "heading_error_deg",
    "gamma_error_deg"}``."""
    d = np.linalg.norm(n[:, :3] - np.asarray(target_ned, dtype=float), axis=1)
    i = int(np.argmin(d))
    return {"distance": float(d[i]), "t": float(t[i]), **_errors(n[i], target_azimuth)}


def finish_summary(
    t: np.ndarray, n: np.ndarray, target_ned, target_azimuth: float, finish: FinishLine,
    metres_per_unit: float | None = None,
) -> dict:  # fmt: skip
    """``capture``, ``gate`` and ``closest_approach`` of one run (``*_m`` distances too
    when the workspace has a scale)."""
    out = {
        "finish_line": finish.as_dict(),
        "capture": capture(t, n, target_ned, target_azimuth, finish),
        "gate": gate(t, n, target_ned, target_azimuth, finish),
        "closest_approach": closest_approach(t, n, target_ned, target_azimuth),
    }
    if metres_per_unit:
        ca = out["closest_approach"]
        ca["distance_m"] = ca["distance"] * metres_per_unit
        if out["gate"] is not None:
            out["gate"]["miss_m"] = out["gate"]["miss"] * metres_per_unit
    return out
