"""Foxglove well-known messages (``foxglove.SceneUpdate``, ``FrameTransform``, ``LocationFix``,
``Log``) as plain dicts, with every required field of Foxglove's published JSON schemas.

The schemas (``dnfsim/log/schemas/<Name>.json``) are copies of the foxglove-sdk
``schemas/jsonschema`` files (MIT licence); they are registered in the log under their
``title`` with schema encoding ``jsonschema``; the messages are ``json``.

Frames
------
``world``
    Foxglove's display frame, z up: x east, y north, z up (ENU).
``ned``
    The workspace frame: x north, y east, z down, in workspace **units**. Published as the
    transform world -> ned with zero translation and the rotation :data:`WORLD_FROM_NED`
    (180 deg about the axis (1, 1, 0)/sqrt 2, which swaps x and y and flips z).
``kinematic_body``, ``aircraft_body``
    Body frames (x forward, y right, z down), children of ``ned``: translation = the NED
    position in units (an aircraft's metres are divided by metres-per-unit so it flies in the
    same scene), rotation from the ZYX Euler angles (roll/bank, pitch/elevation, yaw/azimuth).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from functools import cache
from pathlib import Path
from typing import Any

import nav

SCHEMA_DIR = Path(__file__).with_name("schemas")
SCENE_UPDATE = "foxglove.SceneUpdate"
FRAME_TRANSFORM = "foxglove.FrameTransform"
LOCATION_FIX = "foxglove.LocationFix"
LOG = "foxglove.Log"
WORLD_FRAME = "world"
NED_FRAME = "ned"
LOG_LEVELS = {"debug": 1, "info": 2, "warning": 3, "error": 4, "fatal": 5}

_S = math.sqrt(0.5)
WORLD_FROM_NED: tuple[float, float, float, float] = (_S, _S, 0.0, 0.0)  # (x, y, z, w)

Color = tuple[float, float, float, float]
Vec3 = Sequence[float]


@cache
def schema_bytes(name: str) -> bytes:
    """The JSON Schema of a well-known type (e.g. ``"foxglove.Log"``) as stored in the log."""
    return (SCHEMA_DIR / f"{name.removeprefix('foxglove.')}.json").read_bytes()


def timestamp(ns: int) -> dict[str, int]:
    """A Foxglove ``time`` from nanoseconds since the epoch."""
    sec, nsec = divmod(ns, 1_000_000_000)
    return {"sec": sec, "nsec": nsec}


def quaternion_from_euler(roll: float, pitch: float, yaw: float) -> tuple[float, ...]:
    """(x, y, z, w) of the ZYX rotation yaw, then pitch, then roll (rad): NED -> body."""
    cr, sr = math.cos(roll / 2), math.sin(roll / 2)
    cp, sp = math.cos(pitch / 2), math.sin(pitch / 2)
    cy, sy = math.cos(yaw / 2), math.sin(yaw / 2)
    return (
        sr * cp * cy - cr * sp * sy,
        cr * sp * cy + sr * cp * sy,
        cr * cp * sy - sr * sp * cy,
        cr * cp * cy + sr * sp * sy,
    )


def _vec(v: Vec3) -> dict[str, float]:
    return {"x": float(v[0]), "y": float(v[1]), "z": float(v[2])}


def _quat(q: Sequence[float]) -> dict[str, float]:
    return {"x": q[0], "y": q[1], "z": q[2], "w": q[3]}


def _color(c: Color) -> dict[str, float]:
    return {"r": c[0], "g": c[1], "b": c[2], "a": c[3]}


def _pose(position: Vec3) -> dict[str, Any]:
    return {"position": _vec(position), "orientation": _quat((0.0, 0.0, 0.0, 1.0))}


def frame_transform(
    ns: int, parent: str, child: str, translation: Vec3, rotation: Sequence[float]
) -> dict[str, Any]:
    """A ``foxglove.FrameTransform``: pose of ``child`` in ``parent``; rotation (x, y, z, w)."""
    return {
        "timestamp": timestamp(ns),
        "parent_frame_id": parent,
        "child_frame_id": child,
        "translation": _vec(translation),
        "rotation": _quat(rotation),
    }


def world_from_ned(ns: int) -> dict[str, Any]:
    """The transform world (z up) -> ned."""
    return frame_transform(ns, WORLD_FRAME, NED_FRAME, (0.0, 0.0, 0.0), WORLD_FROM_NED)


def sphere(center: Vec3, diameter: float, color: Color) -> dict[str, Any]:
    """A ``foxglove.SpherePrimitive``."""
    return {
        "pose": _pose(center),
        "size": _vec((diameter, diameter, diameter)),
        "color": _color(color),
    }


def line_strip(points: Sequence[Vec3], color: Color, thickness: float) -> dict[str, Any]:
    """A ``foxglove.LinePrimitive`` of type LINE_STRIP, thickness in pixels."""
    return {
        "type": 0,
        "pose": _pose((0.0, 0.0, 0.0)),
        "thickness": thickness,
        "scale_invariant": True,
        "points": [_vec(p) for p in points],
        "color": _color(color),
        "colors": [],
        "indices": [],
    }


def entity(
    ns: int,
    frame_id: str,
    entity_id: str,
    *,
    spheres: Sequence[dict] = (),
    lines: Sequence[dict] = (),
    frame_locked: bool = False,
) -> dict[str, Any]:
    """A ``foxglove.SceneEntity`` that stays until replaced (zero lifetime)."""
    return {
        "timestamp": timestamp(ns),
        "frame_id": frame_id,
        "id": entity_id,
        "lifetime": {"sec": 0, "nsec": 0},
        "frame_locked": frame_locked,
        "metadata": [],
        "arrows": [],
        "cubes": [],
        "spheres": list(spheres),
        "cylinders": [],
        "lines": list(lines),
        "triangles": [],
        "texts": [],
        "models": [],
    }


def scene_update(entities: Sequence[dict]) -> dict[str, Any]:
    """A ``foxglove.SceneUpdate`` adding or replacing ``entities``."""
    return {"deletions": [], "entities": list(entities)}


def workspace_entities(ns: int, scenario: nav.Scenario) -> list[dict[str, Any]]:
    """The scenario as scene entities in the ``ned`` frame (units): a translucent world
    sphere, the obstacles (their own radii) and markers at the start and the target."""
    ws = scenario.workspace
    mark = max(ws.vehicle_radius, 0.01 * ws.radius)

    def spheres(entity_id: str, *items: dict[str, Any]) -> dict[str, Any]:
        return entity(ns, NED_FRAME, entity_id, spheres=items)

    return [
        spheres("workspace", sphere((0, 0, 0), 2 * ws.radius, (0.5, 0.7, 1.0, 0.08))),
        spheres(
            "obstacles",
            *(sphere(o.center_ned, 2 * o.radius, (0.9, 0.2, 0.2, 0.6)) for o in ws.obstacles),
        ),
        spheres("start", sphere(scenario.start_ned, mark, (0.2, 0.4, 1.0, 1.0))),
        spheres("target", sphere(scenario.target_ned, mark, (0.1, 0.8, 0.2, 1.0))),
    ]


def vehicle_entity(ns: int, body_frame: str, radius: float, color: Color) -> dict[str, Any]:
    """A sphere with a nose line (body x), locked to ``body_frame``."""
    return entity(
        ns,
        body_frame,
        f"{body_frame}/vehicle",
        spheres=[sphere((0, 0, 0), 2 * radius, color)],
        lines=[line_strip([(0, 0, 0), (4 * radius, 0, 0)], color, 3.0)],
        frame_locked=True,
    )


def location_fix(
    ns: int, frame_id: str, latitude_deg: float, longitude_deg: float, altitude_m: float
) -> dict[str, Any]:
    """A ``foxglove.LocationFix`` without covariance (type UNKNOWN)."""
    return {
        "timestamp": timestamp(ns),
        "frame_id": frame_id,
        "latitude": latitude_deg,
        "longitude": longitude_deg,
        "altitude": altitude_m,
        "position_covariance": [0.0] * 9,
        "position_covariance_type": 0,
    }


def log(ns: int, level: str, message: str, name: str = "dnfsim") -> dict[str, Any]:
    """A ``foxglove.Log``; ``level`` is one of :data:`LOG_LEVELS`."""
    return {
        "timestamp": timestamp(ns),
        "level": LOG_LEVELS[level],
        "message": message,
        "name": name,
        "file": "",
        "line": 0,
    }
