"""The International Standard Atmosphere (troposphere and the isothermal layer above it), for
the point-mass rungs of the ladder, which have no JSBSim to ask for the air density."""

from __future__ import annotations

import math

T0_K, RHO0_KGM3, LAPSE_KPM, G0, R_AIR = 288.15, 1.225, 0.0065, 9.80665, 287.05287
H_TROPOPAUSE_M = 11_000.0
_EXP = G0 / (LAPSE_KPM * R_AIR)  # 5.2559: p/p0 = (T/T0)^_EXP in the troposphere


def density_ratio(h_m: float) -> float:
    """ISA air density over its sea-level value at geopotential altitude ``h_m``."""
    h = min(h_m, H_TROPOPAUSE_M)
    ratio = (1.0 - LAPSE_KPM * h / T0_K) ** (_EXP - 1.0)
    if h_m > H_TROPOPAUSE_M:
        t11 = T0_K - LAPSE_KPM * H_TROPOPAUSE_M
        ratio *= math.exp(-G0 * (h_m - H_TROPOPAUSE_M) / (R_AIR * t11))
    return ratio


def tas_per_cas(h_m: float) -> float:
    """True over calibrated (equivalent, at low Mach) airspeed at ``h_m``: 1/sqrt(sigma)."""
    return 1.0 / math.sqrt(density_ratio(h_m))
