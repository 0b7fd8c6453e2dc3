r"""The discontinuous control law of eq. (4a)/(4b), with two documented deviations.

.. math::

    u = -\mathrm{sgn}(J_I^T \nabla V)\,[k_u \|\nabla V\|^2 + k_z \|n_1 - n_{1d}\|^2]
    \quad (4a), \qquad
    \omega_i = k_{\phi_i}\, \mathrm{wrap}(\phi_{id} - \phi_i) \quad (4b),

    \phi_{3d} = \mathrm{atan2}(s V_y, s V_x), \quad
    \phi_{2d} = \mathrm{atan2}(-s V_z, \sqrt{V_x^2 + V_y^2}), \quad
    \phi_{1d} = \mathrm{atan2}(s\, c\phi_2\, \omega_3, s\, \omega_2),

with ``s = sgn(x)``, ``x := J_Id^T (n1 - n1d)`` and ``sgn(0) = 1``. For a target away from
the origin the k_z term uses the distance to the target (the paper's target is the origin).
The bank demand uses omega2 and omega3 from (4b) at the same instant.

Deviations (both switchable, both reported):

* ``bank_law = "faded"`` (default): the unit vector of phi_1d is blended towards wings
  level, ``phi_1d <- atan2(c sin phi_1d, 1 - c + c cos phi_1d)`` with
  ``c = min(1, m / bank_fade)`` and ``m = |(omega2, c phi2 omega3)|``. As printed
  (``"paper"``), phi_1d is a ratio of two rates that both vanish at the goal, so the bank
  does not converge (docs/findings.md, finding 1); the fade also removes ``atan2(-0, -0) = -pi`` (an
  inverted roll on the -x axis).
* ``u_max`` (default on): ``|u| <= u_max``. It keeps the sign of (4a), hence
  ``dV/dt <= 0``, and stops the vehicle jumping across a level set in one sample.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

from nav.navfun import DipolarNavigationFunction

BANK_LAWS = ("faded", "paper")


@dataclass(frozen=True)
class ControlParams:
    """Gains and options of the law.

    Parameters
    ----------
    k_u, k_z : gains of F_1 in eq. (4a).
    k_phi : (k_phi1, k_phi2, k_phi3) gains of eq. (4b), 1/s.
    rate_hz : sample rate of the law (zero-order hold between samples).
    u_max : speed cap, units/s; ``None`` flies (4a) unsaturated.
    bank_law : ``"faded"`` or ``"paper"`` (as printed).
    bank_fade : rate magnitude (rad/s) below which the faded bank demand fades to 0.
    """

    k_u: float
    k_z: float
    k_phi: tuple[float, float, float]
    rate_hz: float = 50.0
    u_max: float | None = 20.0
    bank_law: str = "faded"
    bank_fade: float = 0.05


class Command(NamedTuple):
    """One evaluation of a law (:mod:`nav.law`): inputs [u, omega1..3] and what they were
    made of."""

    u: float  # forward speed, units/s (after the cap)
    omega1: float  # bank rate, rad/s
    omega2: float  # elevation rate, rad/s
    omega3: float  # azimuth rate, rad/s
    phi1_d: float  # desired bank, rad
    phi2_d: float  # desired elevation, rad
    phi3_d: float  # desired azimuth, rad
    v: float  # V, eq. (3)
    v_x: float  # dV/dx (NED x), 1/units
    v_y: float
    v_z: float
    x_along: float  # x := J_Id^T (n1 - n1d), units
    u_raw: float  # u of (4a) before the cap, units/s
    backwards: float  # 1: the nose is steered against the motion (x >= 0: along +grad V)


_new = tuple.__new__


def clamp(x: float, lo: float, hi: float) -> float:
    """``x`` clipped to ``[lo, hi]``: ``min(max(x, lo), hi)`` for the hot paths (two plain
    comparisons cost a third of the builtins' calls)."""
    x = lo if lo > x else x
    return hi if hi < x else x


def wrap_angle(a: float) -> float:
    """Wrap an angle to (-pi, pi]."""
    w = math.remainder(a, math.tau)
    return math.pi if w == -math.pi else w


class Controller:
    """Eq. (4a)/(4b) on plain floats for one navigation function and parameter set.

    ``Controller(nf, params)(n)`` with ``n = (x, y, z, phi1, phi2, phi3)`` returns a
    :class:`Command`. Evaluating it costs a few microseconds (3 obstacles), which is what
    lets the law ride at 20-50 Hz on a JSBSim loop without dominating it.
    """

    def __init__(self, nf: DipolarNavigationFunction, params: ControlParams):
        if params.bank_law not in BANK_LAWS:
            raise ValueError(f"bank_law: must be one of {BANK_LAWS}, got {params.bank_law!r}")
        self.nf = nf
        self.params = params
        self._grad = nf.scalar_gradient()
        u_max = math.inf if params.u_max is None else params.u_max
        # the constants of __call__, unpacked once per call (cheaper than attribute lookups)
        self._constants = (
            *(float(c) for c in nf.target_ned),
            math.cos(nf.target_azimuth),
            math.sin(nf.target_azimuth),
            params.k_u,
            params.k_z,
            u_max,
            *params.k_phi,
            params.bank_law == "faded",
            params.bank_fade,
        )

    def __call__(self, n) -> Command:
        """Evaluate the law at state ``n = (x, y, z, phi1, phi2, phi3)`` (NED units, rad)."""
        x, y, z, phi1, phi2, phi3 = n
        tx, ty, tz, jx, jy, k_u, k_z, u_max, k1, k2, k3, faded, fade = self._constants
        v, vx, vy, vz = self._grad(x, y, z)
        dx, dy, dz = x - tx, y - ty, z - tz
        x_along = dx * jx + dy * jy
        s = 1.0 if x_along >= 0.0 else -1.0  # sgn(x), sgn(0) = 1
        c2 = math.cos(phi2)
        # J_I^T dV/dn1: projection of the gradient on the body axis l_1
        proj = math.cos(phi3) * c2 * vx + math.sin(phi3) * c2 * vy - math.sin(phi2) * vz
        f1 = k_u * (vx * vx + vy * vy + vz * vz) + k_z * (dx * dx + dy * dy + dz * dz)
        u_raw = -f1 if proj >= 0.0 else f1  # eq. (4a)
        u = clamp(u_raw, -u_max, u_max)
        phi3_d = math.atan2(s * vy, s * vx)
        phi2_d = math.atan2(-s * vz, math.hypot(vx, vy))
        w2 = k2 * wrap_angle(phi2_d - phi2)  # eq. (4b)
        w3 = k3 * wrap_angle(phi3_d - phi3)  # eq. (4b)
        phi1_d = math.atan2(s * c2 * w3, s * w2)
        if faded:  # fade the bank vector (not the angle: no 2 pi jumps)
            c = min(1.0, math.hypot(w2, c2 * w3) / fade)
            phi1_d = math.atan2(c * math.sin(phi1_d), 1.0 - c + c * math.cos(phi1_d))
        w1 = k1 * wrap_angle(phi1_d - phi1)  # eq. (4b)
        # tuple.__new__: half the cost of Command(...) (this runs at every sample)
        return _new(Command, (u, w1, w2, w3, phi1_d, phi2_d, phi3_d, v, vx, vy, vz, x_along,
                              u_raw, 1.0 if s > 0.0 else 0.0))  # fmt: skip
