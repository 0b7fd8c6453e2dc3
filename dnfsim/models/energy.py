r"""The energy of a point-mass aircraft (after Beard & McLain, *Small Unmanned Aircraft*,
ch. 9, and the point-mass equations of any flight-mechanics text): a drag polar, a thrust
map and the lift a load factor needs, identified per profile from JSBSim trims
(:func:`dnfsim.ladder.energy_fit.fit_energy`).

With the dynamic pressure :math:`q = \rho V^2 / 2`, wing area :math:`S`, mass :math:`m`:

.. math::

    C_L = \frac{n\, m g}{q S}, \qquad D = q S (C_{D0} + k C_L^2), \qquad
    T(\delta, V) = \frac{\rho}{\rho_0}\bigl(t_0 + t_V V + t_{VV} V^2
    + (t_\delta + t_{\delta V} V + t_{\delta\delta} \delta)\,\delta\bigr),

    \dot V = \frac{T - D}{m} - g \sin\gamma ,

with ``T`` the thrust along the air velocity at throttle ``delta`` (the map is fitted at the
identification's density ``rho_0`` and scaled by the density), ``n`` the load factor (lift
over weight). The angle of attack is the lift curve's, :math:`\alpha = (C_L - C_{L0}) /
C_{L\alpha}`; the stall load :math:`n_{stall} = q S C_{L}(\alpha_{max}) / (m g)`.

Pure functions of floats: the reduced rung (:mod:`dnfsim.models.reduced`) calls them at
every step.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from fdm_bridge.guidance import G0_MPS2

RHO_SEA_LEVEL = 1.225  # kg/m^3, ISA


@dataclass(frozen=True)
class EnergyModel:
    """The identified energy terms of one aircraft (SI, rad; see the module docstring)."""

    mass_kg: float
    wing_area_m2: float
    cd0: float
    k_induced: float
    cl0: float
    cl_alpha_per_rad: float
    thrust_n: tuple[float, float, float, float, float, float]  # t_0 t_V t_VV t_d t_dV t_dd
    density_ratio_ref: float  # rho_0 / rho_SL of the trims the map was fitted at
    throttle_min: float
    throttle_max: float

    def dynamic_pressure(self, airspeed_mps: float, density_ratio: float) -> float:
        return 0.5 * RHO_SEA_LEVEL * density_ratio * airspeed_mps * airspeed_mps

    def lift_coefficient(self, load_factor: float, q_pa: float) -> float:
        return load_factor * self.mass_kg * G0_MPS2 / (max(q_pa, 1.0) * self.wing_area_m2)

    def drag(self, load_factor: float, q_pa: float) -> float:
        """The drag polar's drag at load factor ``n`` and dynamic pressure ``q`` (N)."""
        cl = self.lift_coefficient(load_factor, q_pa)
        return q_pa * self.wing_area_m2 * (self.cd0 + self.k_induced * cl * cl)

    def alpha(self, load_factor: float, q_pa: float) -> float:
        """The angle of attack the lift needs (rad)."""
        return (self.lift_coefficient(load_factor, q_pa) - self.cl0) / self.cl_alpha_per_rad

    def stall_load(self, q_pa: float, alpha_max_rad: float) -> float:
        """The load factor at ``alpha_max`` (the lift curve's C_L there)."""
        cl_max = self.cl0 + self.cl_alpha_per_rad * alpha_max_rad
        return q_pa * self.wing_area_m2 * cl_max / (self.mass_kg * G0_MPS2)

    def thrust(self, throttle: float, airspeed_mps: float, density_ratio: float) -> float:
        """The thrust map (N) at a throttle and airspeed, scaled by the density."""
        t0, tv, tvv, td, tdv, tdd = self.thrust_n
        slope = td + tdv * airspeed_mps + tdd * throttle
        static = t0 + (tv + tvv * airspeed_mps) * airspeed_mps + slope * throttle
        return static * density_ratio / self.density_ratio_ref

    def thrust_range(self, airspeed_mps: float, density_ratio: float) -> tuple[float, float]:
        """The least and the most thrust the throttle gives (the map's minimum over the
        throttle's range, which is idle unless the fitted quadratic bottoms out above it;
        the thrust at the profile's cap)."""
        _, _, _, td, tdv, tdd = self.thrust_n
        lowest = self.throttle_min
        if tdd > 0.0:  # the quadratic's vertex, where the map stops rising
            vertex = -(td + tdv * airspeed_mps) / (2.0 * tdd)
            lowest = max(self.throttle_min, min(self.throttle_max, vertex))
        return (
            self.thrust(lowest, airspeed_mps, density_ratio),
            self.thrust(self.throttle_max, airspeed_mps, density_ratio),
        )

    def throttle(self, thrust_n: float, airspeed_mps: float, density_ratio: float) -> float:
        """The throttle that gives ``thrust_n`` (the map inverted; clipped to its stops)."""
        t0, tv, tvv, td, tdv, tdd = self.thrust_n
        c = t0 + (tv + tvv * airspeed_mps) * airspeed_mps
        c -= thrust_n * self.density_ratio_ref / density_ratio
        b = td + tdv * airspeed_mps
        # the root on the map's rising branch (dT/d delta = sqrt(disc) > 0), in the form
        # that holds as t_dd -> 0
        root = math.sqrt(max(b * b - 4.0 * tdd * c, 0.0))
        delta = -2.0 * c / (b + root) if b + root > 0.0 else self.throttle_max
        return max(self.throttle_min, min(self.throttle_max, delta))


def sustained_gamma(
    model: EnergyModel, airspeed_mps: float, load_factor: float, density_ratio: float
) -> tuple[float, float]:
    """The steepest sustained descent (at idle, positive down) and climb (at the throttle
    cap) at constant airspeed: ``sin(gamma) = (T - D) / (m g)``."""
    q = model.dynamic_pressure(airspeed_mps, density_ratio)
    idle, full = model.thrust_range(airspeed_mps, density_ratio)
    return climb_angles(model.drag(load_factor, q), idle, full, model.mass_kg * G0_MPS2)


def climb_angles(
    drag_n: float, idle_n: float, full_n: float, weight_n: float
) -> tuple[float, float]:
    """:func:`sustained_gamma` from the drag, the thrust range and the weight (N)."""
    down = (drag_n - idle_n) / weight_n
    up = (full_n - drag_n) / weight_n
    return (
        math.asin(-1.0 if down < -1.0 else 1.0 if down > 1.0 else down),
        math.asin(-1.0 if up < -1.0 else 1.0 if up > 1.0 else up),
    )
