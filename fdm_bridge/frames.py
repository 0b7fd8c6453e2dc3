"""Geodetic <-> local NED metres about a reference point (flat earth, WGS84 radii).

The north and east axes are scaled by the WGS84 meridian and prime-vertical radii of
curvature at the reference latitude; down is the negated height above the reference. Unlike
an exact tangent plane, this keeps constant-altitude flight at constant ``down``.
"""

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

WGS84_A_M = 6378137.0
WGS84_F = 1.0 / 298.257223563
WGS84_E2 = WGS84_F * (2.0 - WGS84_F)


@dataclass(frozen=True)
class GeoReference:
    """Origin of the local NED frame.

    Attributes
    ----------
    lat_rad, lon_rad
        Geodetic latitude and longitude of the origin.
    h_m
        Height above mean sea level of the origin (``p_ned_m[2] = h_m - h_msl_m``).
    """

    lat_rad: float = float(np.radians(47.0))
    lon_rad: float = float(np.radians(8.0))
    h_m: float = 0.0


def radii_of_curvature_m(lat_rad: float) -> tuple[float, float]:
    """Meridian and prime-vertical WGS84 radii of curvature at ``lat_rad``."""
    s2 = np.sin(lat_rad) ** 2
    w = np.sqrt(1.0 - WGS84_E2 * s2)
    return float(WGS84_A_M * (1.0 - WGS84_E2) / w**3), float(WGS84_A_M / w)


def geodetic_to_ned(
    lat_rad: ArrayLike, lon_rad: ArrayLike, h_m: ArrayLike, ref: GeoReference
) -> NDArray[np.float64]:
    """Local NED position of geodetic points.

    Parameters
    ----------
    lat_rad, lon_rad, h_m
        Geodetic latitude, longitude and height above MSL, broadcastable arrays.
    ref
        Frame origin.

    Returns
    -------
    numpy.ndarray
        ``p_ned_m`` with shape ``broadcast_shape + (3,)``.
    """
    r_n, r_e = radii_of_curvature_m(ref.lat_rad)
    d_lon = np.angle(np.exp(1j * (np.asarray(lon_rad, dtype=float) - ref.lon_rad)))
    north = (np.asarray(lat_rad, dtype=float) - ref.lat_rad) * r_n
    east = d_lon * r_e * np.cos(ref.lat_rad)
    down = ref.h_m - np.asarray(h_m, dtype=float)
    return np.stack(np.broadcast_arrays(north, east, down), axis=-1)


def ned_to_geodetic(
    p_ned_m: ArrayLike, ref: GeoReference
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Inverse of :func:`geodetic_to_ned`.

    Parameters
    ----------
    p_ned_m
        Local NED positions, shape ``(..., 3)``.
    ref
        Frame origin.

    Returns
    -------
    tuple of numpy.ndarray
        ``(lat_rad, lon_rad, h_m)``, each of shape ``(...)``.
    """
    p = np.asarray(p_ned_m, dtype=float)
    r_n, r_e = radii_of_curvature_m(ref.lat_rad)
    lat = ref.lat_rad + p[..., 0] / r_n
    lon = ref.lon_rad + p[..., 1] / (r_e * np.cos(ref.lat_rad))
    return lat, lon, ref.h_m - p[..., 2]
