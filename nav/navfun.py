r"""The dipolar navigation function V of eq. (3), its analytic gradient and Hessian.

.. math::

    V = \frac{\gamma_d}{(\gamma_d^k + H_{nh}\, G\, \beta_0)^{1/k}}, \quad
    \gamma_d = \|n_1 - n_{1d}\|^2, \quad G = \prod_i g_i, \quad
    g_i = \|n_1 - n_{oi}\|^2 - (r + r_i)^2,

    \beta_0 = r_{world}^2 - \|n_1\|^2 - r^2, \quad
    H_{nh} = \epsilon_{nh} + (J_{Id}^T (n_1 - n_{1d}))^2 .

``J_Id = [cos psi_d, sin psi_d, 0]`` is the target's longitudinal axis (zero bank and
elevation, azimuth ``psi_d``), so ``x := J_Id^T (n1 - n1d)`` is the coordinate along the
desired orientation (the paper's x for a target at the origin with zero angles).

Numerics: V as printed loses all precision for k >~ 6 and G overflows for many obstacles,
so everything is computed in log space. With ``a = k log gamma_d``,
``b = log H + sum_i log g_i + log beta_0`` and ``L = logaddexp(a, b)``:

.. math::

    \log V = -\tfrac{1}{k}\log(1 + e^{b - a}), \qquad
    \nabla V = w_b\left(2 (n_1 - n_{1d})\, e^{-L/k} - \frac{V}{k}\nabla b\right),

    w_b = \frac{e^b}{e^a + e^b}, \quad
    \nabla b = \frac{2 x J_{Id}}{H} + \sum_i \frac{2 (n_1 - n_{oi})}{g_i}
    - \frac{2 n_1}{\beta_0}.

The Hessian follows from the same log form. With ``u = grad log V = -(w_b / k)(grad b -
grad a)`` (``grad a = 2 k (n_1 - n_{1d}) / gamma_d``):

.. math::

    \nabla^2 V = V\,(u u^T + \nabla u), \qquad
    \nabla u = -\tfrac{1}{k}\left[w_b (1 - w_b)\, c\, c^T + w_b (\nabla^2 b - \nabla^2 a)\right],
    \quad c = \nabla b - \nabla a,

    \nabla^2 a = k\left(\frac{2 I}{\gamma_d} - \frac{4 d d^T}{\gamma_d^2}\right), \quad
    \nabla^2 b = \frac{2(\epsilon_{nh} - x^2)}{H^2} J_{Id} J_{Id}^T
    + \sum_i \left(\frac{2 I}{g_i} - \frac{4 e_i e_i^T}{g_i^2}\right)
    - \frac{2 I}{\beta_0} - \frac{4 n_1 n_1^T}{\beta_0^2},

with ``d = n_1 - n_{1d}`` and ``e_i = n_1 - n_{oi}``. Outside free space V is defined as 1
and the gradient and Hessian as 0; at the target itself (``gamma_d = 0``) they are 0 too.

**Obstacles of bounded reach** (``reach = D``, not in the paper and off by default: the
shipped laws fly the paper's V; ``examples/bounded_reach.py`` flies ``dnf-fixedwing`` on
this one). With many obstacles and a small ``k`` the product ``G`` makes V flat
far from the target: every obstacle, however far, repels with ``2 e_i / (k g_i)``, and the
repulsions of a few distant obstacles cancel the target's attraction ``2 d / gamma_d``.
With a reach, each ``g_i`` is replaced by

.. math::

    \hat g_i = \frac{g_i\, g_{0i}}{g_i + g_{0i}}, \quad g_{0i} = D\,(2 (r + r_i) + D),

which is ``g_i`` near the obstacle's surface (``g_i \ll g_{0i}``, within about ``D`` of it)
and tends to the constant ``g_{0i}`` far from it: its repulsion decays as ``|e_i|^{-3}``
instead of ``|e_i|^{-1}``. In ``b`` the term ``log g_i`` becomes ``log g_i + log g_{0i} -
log(g_i + g_{0i})``: the gradient and Hessian terms of ``g_i`` above, minus the same terms
with ``g_i + g_{0i}`` in place of ``g_i``. The zero set (the obstacle's clearance surface)
and the free space are unchanged. ``reach = None``: the paper's V.

The methods on (N, 3) arrays serve figures and metrics; a law evaluated at one state per
call uses the plain-float closures built once from the same constants:
:meth:`~DipolarNavigationFunction.scalar_gradient` (V, grad V: the paper's law) and
:meth:`~DipolarNavigationFunction.scalar_hessian` (V, grad V, grad^2 V: ``dnf-fixedwing``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from nav.workspace import Workspace

if TYPE_CHECKING:
    from nav.scenario import Scenario

_LOG2 = math.log(2.0)  # numpy's NPY_LOGE2, for logaddexp(a, a)


@dataclass(frozen=True)
class DipolarNavigationFunction:
    """V of eq. (3) for a workspace, a target pose and the tuning ``k``, ``eps_nh``.

    Parameters
    ----------
    workspace : the world, obstacles and vehicle radius.
    target_ned : (3,) target position n_1d, units.
    target_azimuth : azimuth psi_d of the target orientation, rad.
    k : the tuning exponent of eq. (3), > 0.
    eps_nh : the small positive constant of H_nh.
    reach : ``D``, units: each obstacle term acts within about ``D`` of its clearance
        surface (the module docstring); one per obstacle of ``workspace`` or one for all;
        ``None`` (for all or for one obstacle): the paper's term.
    """

    workspace: Workspace
    target_ned: tuple[float, float, float]
    target_azimuth: float
    k: float
    eps_nh: float
    reach: float | tuple[float | None, ...] | None = None

    @classmethod
    def from_scenario(cls, scenario: Scenario) -> DipolarNavigationFunction:
        """The navigation function a scenario defines."""
        return cls(
            workspace=scenario.workspace,
            target_ned=scenario.target_ned,
            target_azimuth=scenario.target_azimuth,
            k=scenario.navigation.k,
            eps_nh=scenario.navigation.eps_nh,
        )

    @property
    def obstacle_reach(self) -> tuple[float | None, ...]:
        """The reach of each obstacle of the workspace (``None``: the paper's term)."""
        if isinstance(self.reach, tuple):
            return self.reach
        return (self.reach,) * len(self.workspace.obstacles)

    def _reach_g0(self, i: int) -> float | None:
        """``g_0i`` of obstacle ``i`` (``D (2 (r + r_i) + D)``), or ``None`` (the paper's
        unbounded reach)."""
        reach = self.obstacle_reach[i]
        if reach is None:
            return None
        return reach * (2.0 * (self.workspace.vehicle_radius + self.workspace.obstacles[i].radius)
                        + reach)  # fmt: skip

    @property
    def target_axis(self) -> np.ndarray:
        """J_Id: unit vector of the target orientation (NED)."""
        return np.array([math.cos(self.target_azimuth), math.sin(self.target_azimuth), 0.0])

    def along_target(self, points: np.ndarray) -> np.ndarray:
        """x := J_Id^T (n1 - n1d) for (N, 3) points: signed coordinate along the target axis."""
        d = np.atleast_2d(np.asarray(points, dtype=float)) - np.asarray(self.target_ned)
        return d @ self.target_axis

    def _log_terms(self, points: np.ndarray):
        p = np.atleast_2d(np.asarray(points, dtype=float))
        d = p - np.asarray(self.target_ned)
        gamma = np.einsum("ij,ij->i", d, d)
        jid = self.target_axis
        x = d @ jid
        h = self.eps_nh + x * x
        beta = (
            self.workspace.radius**2
            - np.einsum("ij,ij->i", p, p)
            - self.workspace.vehicle_radius**2
        )
        free = beta > 0
        log_b = np.log(h)
        grad_b = (2.0 * x / h)[:, None] * jid[None, :]
        r = self.workspace.vehicle_radius
        for i, ob in enumerate(self.workspace.obstacles):
            dc = p - np.asarray(ob.center_ned)
            g = np.einsum("ij,ij->i", dc, dc) - (r + ob.radius) ** 2
            free &= g > 0
            g_safe = np.where(g > 0, g, 1.0)
            log_b += np.log(g_safe)
            grad_b += 2.0 * dc / g_safe[:, None]
            g0 = self._reach_g0(i)
            if g0 is not None:  # log g_hat = log g + log g0 - log(g + g0)
                log_b += math.log(g0) - np.log(g_safe + g0)
                grad_b -= 2.0 * dc / (g_safe + g0)[:, None]
        beta_safe = np.where(beta > 0, beta, 1.0)
        log_b += np.log(beta_safe)
        grad_b -= 2.0 * p / beta_safe[:, None]
        with np.errstate(divide="ignore"):
            a = self.k * np.log(gamma)  # -inf at the target
        z = log_b - a
        log_v = -np.logaddexp(0.0, z) / self.k  # = log(gamma) - L/k without cancellation
        w_b = np.exp(-np.logaddexp(0.0, -z))  # e^b / (e^a + e^b)
        e_l = np.exp(-np.logaddexp(a, log_b) / self.k)  # e^(-L/k)
        return d, free, log_v, w_b, e_l, grad_b

    def log_value(self, points: np.ndarray) -> np.ndarray:
        """log V at (N, 3) points (0 outside free space, -inf at the target)."""
        _, free, log_v, *_ = self._log_terms(points)
        return np.where(free, log_v, 0.0)

    def value(self, points: np.ndarray) -> np.ndarray:
        """V at (N, 3) points: in [0, 1) in free space, 1 outside it. Eq. (3)."""
        return np.exp(self.log_value(points))

    def gradient(self, points: np.ndarray) -> np.ndarray:
        """Analytic dV/dn1 at (N, 3) points, (N, 3); zero outside free space."""
        d, free, log_v, w_b, e_l, grad_b = self._log_terms(points)
        v = np.exp(log_v)
        grad = w_b[:, None] * (2.0 * d * e_l[:, None] - (v / self.k)[:, None] * grad_b)
        return np.where(free[:, None], grad, 0.0)

    def hessian(self, points: np.ndarray) -> np.ndarray:
        """Analytic d^2V/dn1^2 at (N, 3) points, (N, 3, 3) (see the module docstring); zero
        outside free space and at the target."""
        d, free, log_v, w_b, _, grad_b = self._log_terms(points)
        p = np.atleast_2d(np.asarray(points, dtype=float))
        eye = np.eye(3)
        gamma = np.einsum("ij,ij->i", d, d)
        at_target = gamma == 0.0
        gamma = np.where(at_target, 1.0, gamma)
        jid = self.target_axis
        x = d @ jid
        h = self.eps_nh + x * x
        hess_b = (2.0 * (self.eps_nh - x * x) / h**2)[:, None, None] * np.outer(jid, jid)
        r = self.workspace.vehicle_radius
        for i, ob in enumerate(self.workspace.obstacles):
            e = p - np.asarray(ob.center_ned)
            g = np.einsum("ij,ij->i", e, e) - (r + ob.radius) ** 2
            g = np.where(g > 0, g, 1.0)
            ee = e[:, :, None] * e[:, None, :]
            hess_b += (2.0 / g)[:, None, None] * eye - (4.0 / g**2)[:, None, None] * ee
            g0 = self._reach_g0(i)
            if g0 is not None:  # minus the same terms in g + g0
                gg = g + g0
                hess_b -= (2.0 / gg)[:, None, None] * eye - (4.0 / gg**2)[:, None, None] * ee
        beta = self.workspace.radius**2 - np.einsum("ij,ij->i", p, p) - r**2
        beta = np.where(beta > 0, beta, 1.0)
        hess_b -= (2.0 / beta)[:, None, None] * eye + (4.0 / beta**2)[:, None, None] * (
            p[:, :, None] * p[:, None, :]
        )
        grad_a = (2.0 * self.k / gamma)[:, None] * d
        hess_a = self.k * (
            (2.0 / gamma)[:, None, None] * eye
            - (4.0 / gamma**2)[:, None, None] * (d[:, :, None] * d[:, None, :])
        )
        c = grad_b - grad_a
        u = -(w_b / self.k)[:, None] * c
        grad_u = -(1.0 / self.k) * (
            (w_b * (1.0 - w_b))[:, None, None] * (c[:, :, None] * c[:, None, :])
            + w_b[:, None, None] * (hess_b - hess_a)
        )
        hess = np.exp(log_v)[:, None, None] * (u[:, :, None] * u[:, None, :] + grad_u)
        keep = free & ~at_target
        return np.where(keep[:, None, None], hess, 0.0)

    def scalar_gradient(self):
        """A plain-float closure ``f(x, y, z) -> (V, Vx, Vy, Vz)`` for the guidance hot path.

        Same mathematics as :meth:`value` / :meth:`gradient`, written on Python floats: one
        call costs a few microseconds instead of tens for the (1, 3) numpy path.
        """
        tx, ty, tz = (float(c) for c in self.target_ned)
        jx, jy = math.cos(self.target_azimuth), math.sin(self.target_azimuth)
        k, eps = float(self.k), float(self.eps_nh)
        inv_k = 1.0 / k
        rw2 = self.workspace.radius**2 - self.workspace.vehicle_radius**2
        r = self.workspace.vehicle_radius
        obs = tuple(
            (float(o.center_ned[0]), float(o.center_ned[1]), float(o.center_ned[2]),
             (r + o.radius) ** 2, self._reach_g0(i))
            for i, o in enumerate(self.workspace.obstacles)
        )  # fmt: skip
        log, exp = math.log, math.exp

        def v_and_gradient(px: float, py: float, pz: float) -> tuple[float, float, float, float]:
            dx, dy, dz = px - tx, py - ty, pz - tz
            gamma = dx * dx + dy * dy + dz * dz
            beta = rw2 - px * px - py * py - pz * pz
            if beta <= 0.0:
                return 1.0, 0.0, 0.0, 0.0
            x = dx * jx + dy * jy
            h = eps + x * x
            log_b = log(h) + log(beta)
            c = 2.0 * x / h
            bx, by, bz = c * jx - 2.0 * px / beta, c * jy - 2.0 * py / beta, -2.0 * pz / beta
            for ox, oy, oz, rr, g0 in obs:
                ex, ey, ez = px - ox, py - oy, pz - oz
                g = ex * ex + ey * ey + ez * ez - rr
                if g <= 0.0:
                    return 1.0, 0.0, 0.0, 0.0
                log_b += log(g)
                c = 2.0 / g
                if g0 is not None:  # the bounded reach: log g + log g0 - log(g + g0)
                    log_b += log(g0) - log(g + g0)
                    c -= 2.0 / (g + g0)
                bx += c * ex
                by += c * ey
                bz += c * ez
            if gamma == 0.0:
                return 0.0, 0.0, 0.0, 0.0
            a = k * log(gamma)
            z = log_b - a
            if z > 0.0:  # softplus(z) = log(1 + e^z), and the weight w_b = e^b / (e^a + e^b)
                sp = z + math.log1p(exp(-z))
                w_b = 1.0 / (1.0 + exp(-z))
            else:
                sp = math.log1p(exp(z))
                w_b = exp(z) / (1.0 + exp(z))
            v = exp(-sp * inv_k)
            e = 2.0 * exp(-(a + sp) * inv_k)
            s = v * inv_k
            return (
                v,
                w_b * (e * dx - s * bx),
                w_b * (e * dy - s * by),
                w_b * (e * dz - s * bz),
            )

        return v_and_gradient

    def scalar_hessian(self):
        r"""A plain-float closure ``f(x, y, z) -> (V, Vx, Vy, Vz, Vxx, Vxy, Vxz, Vyy, Vyz,
        Vzz)`` for the hot path of a law that needs the field's curvature
        (:mod:`nav.fixedwing`): V of eq. (3), its gradient and the six entries of its
        (symmetric) Hessian at one point, in the log forms of the module docstring (log V,
        ``grad V = w_b (2 (n1 - n1d) e^(-L/k) - (V/k) grad b)``,
        ``grad^2 V = V (u u^T + grad u)``).

        It does :meth:`gradient`'s and :meth:`hessian`'s operations in their order (numpy's
        ``logaddexp`` written out, the squared norms summed in the order numpy's ``einsum``
        sums three terms), so that on one point it returns what the (1, 3) numpy calls
        return, bit for bit on numpy 2.4 here (tests/nav/test_navfun_hessian.py holds it to
        1e-12 relative, plus ~ulp / gap for the Hessian near a surface: numpy's batched
        ``(N, 3) @ (3,)`` rounds ``x = J_Id^T d`` with fused multiply-adds, and the Hessian's
        1/g^2 terms cancel there). Outside free space: ``(1, 0, ..., 0)``; at the target: all
        zero (as :meth:`hessian`). A call costs about 5 us (3 obstacles), the two (1, 3)
        numpy calls about 0.3 ms.
        """
        tx, ty, tz = (float(c) for c in self.target_ned)
        jx, jy = math.cos(self.target_azimuth), math.sin(self.target_azimuth)
        k, eps = float(self.k), float(self.eps_nh)
        r = self.workspace.vehicle_radius
        rw2, r2 = self.workspace.radius**2, r**2
        obs = tuple(
            (float(o.center_ned[0]), float(o.center_ned[1]), float(o.center_ned[2]),
             (r + o.radius) ** 2, self._reach_g0(i))
            for i, o in enumerate(self.workspace.obstacles)
        )  # fmt: skip
        jxx, jxy, jyy = jx * jx, jx * jy, jy * jy  # J_Id J_Id^T (its z row and column are 0)
        minus_inv_k = -(1.0 / k)
        outside = (1.0, *(0.0,) * 9)
        at_target = (0.0, *(0.0,) * 9)

        def v_gradient_hessian(px: float, py: float, pz: float) -> tuple[float, ...]:
            # |p|^2, gamma_d and g_i summed x, z, y: numpy's einsum order for three terms
            beta = rw2 - (px * px + pz * pz + py * py) - r2
            if beta <= 0.0:
                return outside
            dx, dy, dz = px - tx, py - ty, pz - tz
            gamma = dx * dx + dz * dz + dy * dy
            x = dx * jx + dy * jy
            h = eps + x * x
            # b = log H + sum log g_i + log beta_0, its gradient and Hessian (module docstring)
            log_b = math.log(h)
            c = 2.0 * x / h
            bx, by = c * jx, c * jy
            bz = 0.0
            q = 2.0 * (eps - x * x) / (h * h)
            hxx, hxy, hyy = q * jxx, q * jxy, q * jyy
            hxz = hyz = hzz = 0.0
            for ox, oy, oz, rr, g0 in obs:
                ex, ey, ez = px - ox, py - oy, pz - oz
                g = ex * ex + ez * ez + ey * ey - rr
                if g <= 0.0:
                    return outside
                log_b += math.log(g)
                bx += 2.0 * ex / g
                by += 2.0 * ey / g
                bz += 2.0 * ez / g
                two, four = 2.0 / g, 4.0 / (g * g)
                hxx += two - four * (ex * ex)
                hyy += two - four * (ey * ey)
                hzz += two - four * (ez * ez)
                hxy -= four * (ex * ey)
                hxz -= four * (ex * ez)
                hyz -= four * (ey * ez)
                if g0 is not None:  # the bounded reach: minus the same terms in g + g0
                    gg = g + g0
                    log_b += math.log(g0) - math.log(gg)
                    bx -= 2.0 * ex / gg
                    by -= 2.0 * ey / gg
                    bz -= 2.0 * ez / gg
                    two, four = 2.0 / gg, 4.0 / (gg * gg)
                    hxx -= two - four * (ex * ex)
                    hyy -= two - four * (ey * ey)
                    hzz -= two - four * (ez * ez)
                    hxy += four * (ex * ey)
                    hxz += four * (ex * ez)
                    hyz += four * (ey * ez)
            log_b += math.log(beta)
            bx -= 2.0 * px / beta
            by -= 2.0 * py / beta
            bz -= 2.0 * pz / beta
            two, four = 2.0 / beta, 4.0 / (beta * beta)
            hxx -= two + four * (px * px)
            hyy -= two + four * (py * py)
            hzz -= two + four * (pz * pz)
            hxy -= four * (px * py)
            hxz -= four * (px * pz)
            hyz -= four * (py * pz)
            if gamma == 0.0:
                return at_target
            a = k * math.log(gamma)
            z = log_b - a
            # numpy's logaddexp(0, z), logaddexp(0, -z) and L = logaddexp(a, b), written out:
            # all three share log1p(e^-|z|) (one exp and one log1p instead of three each)
            if z > 0.0:
                lp = math.log1p(math.exp(-z))
                sp_z, sp_minus_z, log_l = z + lp, lp, log_b + lp
            elif z < 0.0:
                lp = math.log1p(math.exp(z))
                sp_z, sp_minus_z, log_l = lp, -z + lp, a + lp
            else:
                sp_z, sp_minus_z, log_l = _LOG2, _LOG2, a + _LOG2
            v = math.exp(-sp_z / k)  # eq. (3) in log space: log V = -softplus(b - a) / k
            w_b = math.exp(-sp_minus_z)  # e^b / (e^a + e^b)
            e_l = math.exp(-log_l / k)  # e^(-L/k)
            s = v / k
            gx = w_b * (2.0 * dx * e_l - s * bx)
            gy = w_b * (2.0 * dy * e_l - s * by)
            gz = w_b * (2.0 * dz * e_l - s * bz)
            # grad^2 V = V (u u^T + grad u), c = grad b - grad a, u = -(w_b / k) c
            ca = 2.0 * k / gamma
            cx, cy, cz = bx - ca * dx, by - ca * dy, bz - ca * dz
            m = -(w_b / k)
            ux, uy, uz = m * cx, m * cy, m * cz
            two, four = 2.0 / gamma, 4.0 / (gamma * gamma)
            ww = w_b * (1.0 - w_b)
            # grad^2 a = k (2 I / gamma_d - 4 d d^T / gamma_d^2), off its diagonal 0 - ...
            return (
                v, gx, gy, gz,
                v * (ux * ux + minus_inv_k * (ww * (cx * cx)
                                              + w_b * (hxx - k * (two - four * (dx * dx))))),
                v * (ux * uy + minus_inv_k * (ww * (cx * cy)
                                              + w_b * (hxy - k * (0.0 - four * (dx * dy))))),
                v * (ux * uz + minus_inv_k * (ww * (cx * cz)
                                              + w_b * (hxz - k * (0.0 - four * (dx * dz))))),
                v * (uy * uy + minus_inv_k * (ww * (cy * cy)
                                              + w_b * (hyy - k * (two - four * (dy * dy))))),
                v * (uy * uz + minus_inv_k * (ww * (cy * cz)
                                              + w_b * (hyz - k * (0.0 - four * (dy * dz))))),
                v * (uz * uz + minus_inv_k * (ww * (cz * cz)
                                              + w_b * (hzz - k * (two - four * (dz * dz))))),
            )  # fmt: skip

        return v_gradient_hessian
