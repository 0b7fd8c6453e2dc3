r"""The kinematic model of eq. (2) and its exact sampled-data propagation.

State ``n = [x, y, z, phi1, phi2, phi3]``: ``n[0:3]`` position, NED, units;
``n[3:6]`` xyz Euler angles bank, elevation, azimuth, rad.
Inputs ``v_A = [u, omega1, omega2, omega3]``: forward speed u (units/s) along the body
axis l_1 and the earth-fixed Euler-angle rates (rad/s).

.. math::

    \dot n_1 = J_I(n_2)\, u, \quad J_I = [c\phi_3 c\phi_2,\ s\phi_3 c\phi_2,\ -s\phi_2]^T,
    \qquad \dot n_2 = [\omega_1, \omega_2, \omega_3]^T .

Only the first column of J_1 enters (v = w = 0), so the misprinted third column of J_1 in
the paper never matters.
"""

from __future__ import annotations

import math

import numpy as np


def body_axis(elevation: float, azimuth: float) -> tuple[float, float, float]:
    """J_I of eq. (2): the body l_1 axis in NED for elevation phi2 and azimuth phi3."""
    c2 = math.cos(elevation)
    return (math.cos(azimuth) * c2, math.sin(azimuth) * c2, -math.sin(elevation))


def body_axes(elevation: np.ndarray, azimuth: np.ndarray) -> np.ndarray:
    """:func:`body_axis` of arrays: (N,) elevations and azimuths give (N, 3) axes."""
    c2 = np.cos(elevation)
    return np.column_stack([np.cos(azimuth) * c2, np.sin(azimuth) * c2, -np.sin(elevation)])


def body_rates(n2: np.ndarray, omega: np.ndarray) -> np.ndarray:
    r"""Body rates ``[p, q, r]`` (rad/s) from Euler rates via :math:`J_2^{-1}` (section IV-A).

    .. math::

        J_2^{-1} = \begin{bmatrix} 1 & 0 & -s\phi_2 \\ 0 & c\phi_1 & c\phi_2 s\phi_1 \\
        0 & -s\phi_1 & c\phi_2 c\phi_1 \end{bmatrix}

    Vectorised: ``n2`` and ``omega`` are (..., 3) arrays of [phi1, phi2, phi3] and
    [omega1, omega2, omega3].
    """
    n2 = np.asarray(n2, dtype=float)
    w = np.asarray(omega, dtype=float)
    s1, c1 = np.sin(n2[..., 0]), np.cos(n2[..., 0])
    s2, c2 = np.sin(n2[..., 1]), np.cos(n2[..., 1])
    p = w[..., 0] - s2 * w[..., 2]
    q = c1 * w[..., 1] + c2 * s1 * w[..., 2]
    r = -s1 * w[..., 1] + c2 * c1 * w[..., 2]  # r = -s(phi1) w2 + c(phi2) c(phi1) w3
    return np.stack([p, q, r], axis=-1)


def _mean_cos_sin(alpha: float, rate: float, h: float) -> tuple[float, float]:
    """(1/h) * integral over [0, h] of (cos, sin)(alpha + rate t), stable for rate -> 0."""
    half = 0.5 * rate * h
    sinc = math.sin(half) / half if abs(half) > 1e-8 else 1.0 - half * half / 6.0
    mid = alpha + half
    return math.cos(mid) * sinc, math.sin(mid) * sinc


def propagate(
    n: tuple[float, ...], u: float, omega: tuple[float, float, float], h: float
) -> tuple[float, ...]:
    """Exact solution of eq. (2) over ``h`` seconds with inputs held (zero-order hold).

    The angles are linear in t, so with ``phi2 = a2 + w2 t`` and ``phi3 = a3 + w3 t`` the
    position integral has the closed form

    ``x' = u h (C(a3+a2, w3+w2) + C(a3-a2, w3-w2)) / 2``,
    ``y' = u h (S(a3+a2, w3+w2) + S(a3-a2, w3-w2)) / 2``,
    ``z' = -u h S(a2, w2)``,

    where C and S are the mean over the step of cos and sin of a linear angle.
    """
    x, y, z, a1, a2, a3 = n
    w1, w2, w3 = omega
    cp, sp = _mean_cos_sin(a3 + a2, w3 + w2, h)
    cm, sm = _mean_cos_sin(a3 - a2, w3 - w2, h)
    _, s2 = _mean_cos_sin(a2, w2, h)
    uh = u * h
    return (
        x + 0.5 * uh * (cp + cm),
        y + 0.5 * uh * (sp + sm),
        z - uh * s2,
        a1 + w1 * h,
        a2 + w2 * h,
        a3 + w3 * h,
    )
