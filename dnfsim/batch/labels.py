"""Words and units for the report: swept parameters, their values, metrics, numbers."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

from dnfsim.batch.file import PROFILE_PREFIX, value_text

PARAMETERS = {
    "navigation.k": "exponent k of V (eq. 3)",
    "navigation.eps_nh": "dipole constant eps_nh of V (eq. 3)",
    "control.k_u": "speed gain k_u",
    "control.k_u_speed_one_unit_behind": "speed one unit behind the target (units/s)",
    "control.u_max": "speed cap u_max (units/s)",
    "control.bank_law": "bank law",
    "control.law": "guidance law",
    "flight.bank": "bank translation",
    "flight.metres_per_unit": "workspace scale (m per unit)",
    "flight.capture_radius": "capture radius (units)",
    "environment.wind_ned_mps": "steady wind (speed, from direction)",
    "environment.wind_speed_mps": "wind speed (m/s)",
    "environment.wind_from_deg": "wind direction, from (deg true)",
    "environment.turbulence": "turbulence (MIL-F-8785C level)",
    "sensors.position_sigma_m": "position noise sigma (m)",
    "sensors.attitude_sigma_deg": "attitude noise sigma (deg)",
    "sensors.course_sigma_deg": "course noise sigma (deg)",
    "sensors.airspeed_sigma_mps": "airspeed noise sigma (m/s)",
    "sensors.latency_s": "sensor latency (s)",
    "sensors.update_rate_hz": "position fix rate (Hz)",
    "aircraft.metres_per_unit": "aircraft scale (m per unit)",
}
_UNITS = (
    ("_deg_s", "deg/s"),
    ("_mps2", "m/s^2"),
    ("_mps", "m/s"),
    ("_kts", "kt"),
    ("_deg", "deg"),
    ("_hz", "Hz"),
    ("_m", "m"),
    ("_s", "s"),
)
_TABLES = {
    "navigation": "navigation",
    "control": "control",
    "simulation": "simulation",
    "flight": "flight",
    "environment": "air",
    "sensors": "sensors",
    "workspace": "workspace",
    "obstacles": "obstacle",
    "start": "start",
    "target": "target",
}


def parameter(key: str) -> str:
    """A swept key in words with its unit: ``sensors.latency_s`` -> ``sensor latency (s)``."""
    if key in PARAMETERS:
        return PARAMETERS[key]
    if key.startswith(PROFILE_PREFIX):
        where, words = "aircraft", key.removeprefix(PROFILE_PREFIX)
    else:
        table, _, words = key.partition(".")
        where = _TABLES.get(table, table)
    unit = ""
    for suffix, name in _UNITS:
        if words.endswith(suffix):
            words, unit = words.removesuffix(suffix), f" ({name})"
            break
    return f"{where} {words.replace('.', ' ').replace('_', ' ')}{unit}"


def value(key: str, v: Any) -> str:
    """A swept value as the report shows it; a wind vector says speed and direction."""
    if v is None:
        return "any"
    if key == "environment.wind_ned_mps" and isinstance(v, list) and len(v) == 3:
        speed = math.hypot(v[0], v[1])
        if speed == 0:
            return "calm" if not v[2] else f"calm, {-v[2]:g} m/s up"
        from_deg = math.degrees(math.atan2(-v[1], -v[0])) % 360
        return f"{speed:g} m/s from {from_deg:03.0f}°"
    return value_text(v).strip('"')


def number(x: Any, digits: int = 3) -> str:
    """A number with ``digits`` significant digits; ``-`` for a missing one."""
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return "-"
    if isinstance(x, bool | str):
        return str(x)
    if x != 0 and abs(x) >= 10**digits:
        return f"{x:.0f}"
    return f"{x:.{digits}g}"


def percent(p: float) -> str:
    """A rate in percent (``-`` for ``nan``)."""
    return "-" if not math.isfinite(p) else f"{100 * p:.0f} %"


def law(name: str) -> str:
    """A law as tables and figures name it: a built-in by its name, a law file by its file
    name and object (``gate_law.py:make``)."""
    if ".py:" not in name:
        return name
    path, _, obj = name.rpartition(":")
    return f"{Path(path).name}:{obj}"
