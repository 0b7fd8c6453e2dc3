"""Export a dnfsim log: one CSV per channel, or a Tacview ACMI 2.1 text file.

ACMI placement: a model with geodetic position (an aircraft) is written as logged. A model
without one (the kinematic vehicle) is placed with the flight's own flat-earth conversion
(:func:`fdm_bridge.frames.ned_to_geodetic`) of its NED position (workspace units x the
run's ``metres_per_unit``, else the scenario's ``flight.metres_per_unit``, else
:data:`DEFAULT_METRES_PER_UNIT`) about the run's reference point (the workspace centre,
logged by ``dnfsim run``), else the default :class:`~fdm_bridge.frames.GeoReference` at an
altitude that puts the bottom of the workspace sphere at sea level. The scenario's
obstacles, start and target are static objects placed the same way, so Tacview shows the
scene Foxglove's ``/scene`` shows.
"""

from __future__ import annotations

import csv
import datetime as _dt
import math
from pathlib import Path

import numpy as np
import orjson

import nav
from dnfsim.log import channels as ch
from dnfsim.log.reader import load_channels, load_run
from fdm_bridge.frames import GeoReference, ned_to_geodetic

DEFAULT_METRES_PER_UNIT = 36.0


FOXGLOVE_UNITS = {
    "t": "s",
    "timestamp.sec": "s",
    "timestamp.nsec": "ns",
    "latitude": "deg",
    "longitude": "deg",
    "altitude": "m",
    "translation.x": "units",
    "translation.y": "units",
    "translation.z": "units",
}
"""Units of the columns of Foxglove's own schemas (``LocationFix``, ``FrameTransform``,
``Log``) and of ``t``."""
GEODETIC_ANGLES = ("lat", "lon")
"""dnfsim's geodetic columns logged in rad, exported in degrees (as ``LocationFix``)."""


def _units(topic: str) -> dict[str, str]:
    """Column -> unit of one topic (dnfsim's channels: their fields' units)."""
    units = dict(FOXGLOVE_UNITS)
    for spec in ch.MODELS.values():
        for channel in spec.channels:
            if channel.topic == topic:
                units |= {f.key: f.unit for f in channel.fields}
    return units


def _csv_columns(topic: str, cols: dict[str, np.ndarray]) -> tuple[list[str], list[list]]:
    """Header (``name [unit]``) and per-column value lists, rows in time order; 2-D columns
    become ``key[i]``; objects JSON; dnfsim's latitude and longitude in degrees."""
    units = _units(topic)
    order = np.argsort(cols["t"], kind="stable")  # twins are logged ahead of the flight
    header: list[str] = []
    columns: list[list] = []

    def name(key: str) -> str:
        unit = units.get(key.split("[")[0], "")
        return f"{key} [{unit}]" if unit and unit != "0/1" else key

    for key, arr in cols.items():
        arr = arr[order]
        if arr.dtype == object:
            header.append(name(key))
            columns.append([orjson.dumps(v).decode() for v in arr])
        elif arr.ndim == 2:
            for i in range(arr.shape[1]):
                header.append(name(f"{key}[{i}]"))
                columns.append(arr[:, i].tolist())
        else:
            if key in GEODETIC_ANGLES and units.get(key) == "rad":
                arr, units[key] = np.degrees(arr), "deg"
            header.append(name(key))
            columns.append(arr.tolist())
    return header, columns


def export_csv(path: str | Path, out_dir: str | Path) -> list[Path]:
    """Write ``out_dir/<topic>.csv`` (``/kinematic/state`` -> ``kinematic_state.csv``).

    One header row of column names with their units (``north [m]``; see
    :func:`dnfsim.log.reader.load_channels` for the names), then one row per message in
    time order (``events.csv`` too: the twins' events are logged ahead of the flight's);
    floats are written with ``repr`` (they read back exactly). Latitude and longitude are in
    degrees in every file (the state channels log them in rad).

    Returns
    -------
    The files written.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    written = []
    for topic, cols in load_channels(path).items():
        header, columns = _csv_columns(topic, cols)
        file = out / (topic.strip("/").replace("/", "_") + ".csv")
        with file.open("w", newline="") as f:
            writer = csv.writer(f)
            writer.writerow(header)
            writer.writerows(zip(*columns, strict=True))
        written.append(file)
    return written


def _track(spec: ch.ModelSpec, result: object, mpu: float, ref: GeoReference) -> np.ndarray:
    """(N, 6) lon, lat, alt (m), roll, pitch, yaw (deg) of one model's result."""
    a_attr, a_col = spec.pose.attitude
    att = np.degrees(getattr(result, a_attr)[:, a_col : a_col + 3])
    if spec.pose.geodetic is not None:
        g_attr, g_col = spec.pose.geodetic
        lat, lon, alt = getattr(result, g_attr)[:, g_col : g_col + 3].T
    else:  # NED about the reference, the aircraft's own flat-earth frame
        p_attr, p_col = spec.pose.position
        scale = mpu if spec.pose.in_units else 1.0
        lat, lon, alt = ned_to_geodetic(getattr(result, p_attr)[:, p_col : p_col + 3] * scale, ref)
    return np.column_stack(
        [np.degrees(lon), np.degrees(lat), alt, att[:, 0], att[:, 1], np.mod(att[:, 2], 360.0)]
    )


def _static_objects(scenario: nav.Scenario, mpu: float, ref: GeoReference) -> list[str]:
    """ACMI lines of the scenario's obstacles (spheres of their radius), start and target."""
    items = [
        (f"{0x100 + j:x}", o.center_ned, f"Name=obstacle {j},Type=Misc+Static,Color=Red,"
         f"Radius={o.radius * mpu:.2f},EngagementRange={o.radius * mpu:.2f}")
        for j, o in enumerate(scenario.workspace.obstacles)
    ]  # fmt: skip
    items.append(("ff", scenario.start_ned, "Name=start,Type=Navaid+Static+Waypoint,Color=Blue"))
    items.append(("fe", scenario.target_ned, "Name=target,Type=Navaid+Static+Waypoint,Color=Green"))
    lines = []
    for object_id, p_units, props in items:
        lat, lon, alt = ned_to_geodetic(np.asarray(p_units, dtype=float) * mpu, ref)
        lines.append(
            f"{object_id},T={math.degrees(lon):.7f}|{math.degrees(lat):.7f}|{alt:.2f},{props}"
        )
    return lines


def export_acmi(
    path: str | Path, file: str | Path, *, metres_per_unit: float | None = None
) -> Path:
    """Write the vehicles of a log as a Tacview ACMI 2.1 text file.

    Each model is one object (``Type=Air+FixedWing``) with ``T=lon|lat|alt|roll|pitch|yaw``
    (deg, m) at every logged sample; the reference time is the run's wall-clock start. At
    time 0 the static objects: each obstacle (id ``100`` + its index, hexadecimal;
    ``Radius`` and ``EngagementRange`` its radius in m, which Tacview draws as a sphere), the
    start (``ff``) and the target (``fe``), both waypoints.

    Parameters
    ----------
    path : the ``run.mcap``.
    file : the ``.acmi`` file to write.
    metres_per_unit : scale of the workspace (default: see the module docstring).
    """
    run = load_run(path)
    params = run.parameters
    mpu = (
        metres_per_unit
        or params.get("metres_per_unit")
        or run.scenario.flight.metres_per_unit
        or DEFAULT_METRES_PER_UNIT
    )
    if "geo_reference" in params:
        ref = GeoReference(*params["geo_reference"])
    else:  # a kinematic-only log: the default reference, the workspace bottom at sea level
        ref = GeoReference(h_m=run.scenario.workspace.radius * mpu)
    start = _dt.datetime.fromtimestamp(run.start_time_ns / 1e9, _dt.UTC)
    lines = [
        "FileType=text/acmi/tacview",
        "FileVersion=2.1",
        f"0,ReferenceTime={start.strftime('%Y-%m-%dT%H:%M:%S')}Z",
        f"0,Title=dnfsim {run.scenario.name}",
        "0,DataSource=dnfsim",
    ]
    lines += ["#0.000", *_static_objects(run.scenario, mpu, ref)]
    samples: list[tuple[float, int, str]] = []
    for k, (name, result) in enumerate(run.results.items()):
        track = _track(ch.MODELS[name], result, mpu, ref)
        for i, (t, row) in enumerate(zip(result.t, track, strict=True)):
            fields = "|".join(f"{v:.7f}" if j < 2 else f"{v:.2f}" for j, v in enumerate(row))
            color = "Blue" if name == "kinematic" else "Orange"  # as in Foxglove's scene
            extra = f",Name={name},Type=Air+FixedWing,Color={color}"
            samples.append((float(t), k, f"{k + 1:x},T={fields}{extra if i == 0 else ''}"))
    samples.sort(key=lambda s: (s[0], s[1]))
    last_stamp = "#0.000"
    for t, _, line in samples:
        stamp = f"#{t:.3f}"
        if stamp != last_stamp:
            lines.append(stamp)
            last_stamp = stamp
        lines.append(line)
    out = Path(file)
    out.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return out
