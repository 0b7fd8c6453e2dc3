r"""How well a run keeps the navigation function V decreasing, in seconds, for any model.

The paper's proof rests on :math:`\dot V = \nabla V^T \dot n_1 \le 0` (section IV-C). On a
vehicle that cannot fly the law's command, V depends on the position only, so
:math:`\dot V = \nabla V \cdot v`: V rises exactly when the vehicle moves up the gradient.
Counting samples where V rose says little (it depends on the sample rate); these metrics
are in seconds and in V itself:

* ``increase_s`` -- time during which V rose (``V[i+1] > V[i] (1 + rel_tol)``);
* ``increase_integral`` -- :math:`\int \max(\dot V, 0)\, dt`, the total rise of V;
* ``max_excursion`` -- the largest rise of V above its lowest value so far;
* ``increase_while_reversing_s`` -- the part of ``increase_s`` during which the law asked
  to move backwards (an aircraft keeps flying forward then);
* ``mean_cos_descent`` -- the time-averaged cosine of the angle between the velocity and
  :math:`-\nabla V` (1: straight down the gradient, 0: across it).
"""

from __future__ import annotations

import numpy as np

REL_TOL = 1e-9  # relative rise of V that counts as an increase


def v_metrics(
    t: np.ndarray,
    v: np.ndarray,
    velocity: np.ndarray,
    grad_v: np.ndarray,
    reversing: np.ndarray,
    rel_tol: float = REL_TOL,
) -> dict[str, float]:
    """The V metrics of one run (see the module docstring).

    Parameters
    ----------
    t : (N,) sample times, s.
    v : (N,) V at the samples.
    velocity : (N, 3) the vehicle's velocity (NED, any unit: only its direction counts).
    grad_v : (N, 3) grad V at the samples.
    reversing : (N,) bool, the law asking to move backwards (held until the next sample).
    """
    dt = np.diff(t)
    dv = np.diff(v)
    rising = dv > np.abs(v[:-1]) * rel_tol
    running_min = np.minimum.accumulate(v)
    speed = np.linalg.norm(velocity, axis=1)
    slope = np.linalg.norm(grad_v, axis=1)
    ok = (speed > 0) & (slope > 0) & np.isfinite(slope)
    cos = np.zeros(len(t))
    cos[ok] = -np.einsum("ij,ij->i", velocity[ok], grad_v[ok]) / (speed[ok] * slope[ok])
    weight = dt[ok[:-1]]
    mean_cos = float(np.sum(cos[:-1][ok[:-1]] * weight) / np.sum(weight)) if weight.sum() else 0.0
    return {
        "increase_s": float(dt[rising].sum()),
        "increase_integral": float(np.maximum(dv, 0.0).sum()),
        "max_excursion": float((v - running_min).max()) if v.size else 0.0,
        "increase_while_reversing_s": float(dt[rising & reversing[:-1]].sum()),
        "mean_cos_descent": mean_cos,
    }
