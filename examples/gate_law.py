"""A custom law in ten lines: fly to a point 20 units behind the target, then to the target.

dnfsim run scenarios/c172p-approach.toml --law examples/gate_law.py:make --out out/gate
"""

import math


def make(scenario, vehicle):
    """Called once per run with the scenario and the vehicle's limits (None: kinematic)."""
    (tx, ty, tz), psi = scenario.target_ned, scenario.target_azimuth
    gx, gy = tx - 20.0 * math.cos(psi), ty - 20.0 * math.sin(psi)  # the gate behind the target
    speed = vehicle.cruise_speed if vehicle else 5.0  # units/s

    def law(n):  # n = (x, y, z, bank, elevation, azimuth): units, rad
        x, y, z = n[:3]
        behind = (x - gx) * math.cos(psi) + (y - gy) * math.sin(psi) < 0.0
        ax, ay = (gx, gy) if behind else (tx, ty)  # aim at the gate until past it
        azimuth = math.atan2(ay - y, ax - x)
        elevation = math.atan2(z - tz, math.hypot(ax - x, ay - y))  # down is +z
        return speed, 0.0, elevation, azimuth  # (u, bank, elevation, azimuth)

    return law
