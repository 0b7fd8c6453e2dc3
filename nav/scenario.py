"""Scenario files (TOML): load, validate, and write back.

A scenario is a frozen :class:`Scenario`; every table and key is documented in README.md.
Unknown keys, wrong types, impossible workspaces and starts or targets outside free space
raise :class:`~nav.errors.ScenarioError` with one line naming the file and the field.
"""

from __future__ import annotations

import copy
import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import tomli_w

from nav.control import BANK_LAWS, ControlParams
from nav.environment import (
    GUST_FRAMES,
    JSBSIM_SEED_RANGE,
    MAX_WIND_MPS,
    TURBULENCE_LEVELS,
    EnvironmentParams,
    Gust,
    wind_from_meteorological,
)
from nav.errors import InputError, ScenarioError
from nav.law import DEFAULT_LAW, LawError, check_law_name
from nav.navfun import DipolarNavigationFunction
from nav.sensors import SensorParams
from nav.workspace import Obstacle, Workspace

BANK_MODES = ("coordinated", "paper")
AUTOPILOTS = ("tecs", "classic")  # fdm_bridge's inner loops
MAX_SAMPLES = 1e6  # per run and model: the result arrays (and rows) stay below ~1 GB
DEFAULT_FLIGHT_DURATION_S = 600.0  # [flight] duration when the scenario gives none
DEFAULT_FLY_PAST_S = 60.0  # [flight] fly_past_s: the longest flight past the capture
TWIN_STARTS = ("scenario", "flown")
LATERAL_MODES = ("latched", "plain")  # fdm_bridge.guidance
MAX_LATENCY_S = 10.0
DEFAULT_K_U_RULE = 0.3  # [control] k_u_speed_one_unit_behind when neither k_u spelling is given


@dataclass(frozen=True)
class NavigationParams:
    """Tuning of eq. (3): exponent ``k`` and the dipole constant ``eps_nh``."""

    k: float = 4.0
    eps_nh: float = 1e-3


@dataclass(frozen=True)
class SimulationParams:
    """Kinematic run: ``duration`` (s) and arrival tolerances (units, degrees)."""

    duration: float = 200.0
    position_tolerance: float = 1e-3
    angle_tolerance_deg: float = 1.0


@dataclass(frozen=True)
class FlightParams:
    """JSBSim run options.

    ``capture_radius`` (units) and the heading / flight-path-angle tolerances (deg) define
    ``arrived`` vs ``captured`` (``None``: the aircraft profile's ``[capture]`` values, else
    5 units, 15 deg and the smaller of the envelope's sustained climb and descent);
    ``bank`` is the bank translation (``coordinated`` or ``paper``); ``duration`` (s)
    bounds the flight (``None``: 600 s);
    ``metres_per_unit`` ``None`` takes the aircraft profile's; ``autopilot`` is the inner
    loop (:data:`AUTOPILOTS`; ``None``: the aircraft profile's).

    The capture sphere, its tolerances, ``gate_radius`` (units, ``None``: the capture
    radius) and ``fly_past_s`` are the finish line of every model (:mod:`nav.finish`):
    a vehicle that cannot stop flies on past its capture until it leaves the capture
    sphere again, at most ``fly_past_s`` seconds. ``twin_start`` is where the kinematic
    twin of a flight starts: ``scenario`` (the scenario's start) or ``flown`` (the
    aircraft's trimmed start: its position, flight-path angle, course and bank).
    ``lateral`` is the guidance adapter's course-to-turn-rate law (``latched`` or ``plain``,
    :mod:`fdm_bridge.guidance`).
    """

    capture_radius: float | None = None
    heading_tolerance_deg: float | None = None
    gamma_tolerance_deg: float | None = None
    bank: str = "coordinated"
    metres_per_unit: float | None = None
    duration: float | None = None
    guidance_rate_hz: float = 20.0
    autopilot: str | None = None
    gate_radius: float | None = None
    fly_past_s: float = DEFAULT_FLY_PAST_S
    twin_start: str = "scenario"
    lateral: str = "latched"


@dataclass(frozen=True)
class Scenario:
    """Everything one run needs; positions NED in workspace units, angles in rad.

    ``start_attitude`` is ``[phi1, phi2, phi3]`` (bank, elevation, azimuth).
    ``k_u_rule`` is the speed (units/s) the k_u term asks for one unit behind the target,
    when the file gave k_u that way (``control.k_u`` then holds the resolved gain).
    ``law`` names the guidance law (:mod:`nav.law`); ``environment`` and ``sensors`` are the
    air and the sensor errors (:mod:`nav.environment`, :mod:`nav.sensors`).
    """

    name: str
    description: str
    workspace: Workspace
    start_ned: tuple[float, float, float]
    start_attitude: tuple[float, float, float]
    target_ned: tuple[float, float, float]
    target_azimuth: float
    navigation: NavigationParams
    control: ControlParams
    simulation: SimulationParams
    flight: FlightParams = field(default_factory=FlightParams)
    k_u_rule: float | None = None
    seed: int | None = None
    source: str = "<scenario>"
    text: str = ""
    environment: EnvironmentParams = field(default_factory=EnvironmentParams)
    sensors: SensorParams = field(default_factory=SensorParams)
    law: str = DEFAULT_LAW
    tables: dict[str, Any] = field(default_factory=dict, compare=False, hash=False, repr=False)
    """The validated tables as given (the user's keys and spellings): what
    :meth:`to_dict` returns and case files are written from."""

    @property
    def start_state(self) -> tuple[float, ...]:
        """n(0) = [x, y, z, phi1, phi2, phi3]."""
        return (*self.start_ned, *self.start_attitude)

    def to_dict(self) -> dict[str, Any]:
        """The scenario as TOML tables, with the keys and spellings its file used."""
        return copy.deepcopy(self.tables) if self.tables else scenario_to_dict(self)

    def with_overrides(self, **tables: dict[str, Any]) -> Scenario:
        """A copy with some table keys replaced, e.g. ``navigation={"k": 5}``; re-validated.

        A key replaces whichever spelling of its setting the scenario used (``attitude_deg``
        replaces ``attitude``, ``k_u`` replaces ``k_u_speed_one_unit_behind``, ...).
        ``obstacles={"0.radius": 20}`` sets a key of one table of an array of tables,
        ``obstacles=[...]`` replaces the whole array.
        """
        return scenario_from_dict(apply_overrides(self.to_dict(), tables), self.source)


def parse_setting(item: str) -> tuple[str, str, Any]:
    """``"TABLE.KEY=VALUE"`` (or ``KEY=VALUE`` for a top-level key, ``TABLE.INDEX.KEY`` in an
    array of tables) as ``(table, key, value)``; the value is read as a TOML value, else as a
    bare string. Raises :class:`ScenarioError` naming the argument."""
    key, sep, text = item.partition("=")
    key = key.strip()
    if not sep or not key:
        raise ScenarioError(f"--set {item}: expected TABLE.KEY=VALUE, e.g. flight.bank=paper")
    table, dot, name = key.partition(".")
    if not dot:
        table, name = "", table
    try:
        value = tomllib.loads(f"v = {text}")["v"]
    except tomllib.TOMLDecodeError:
        value = text.strip()  # a bare word: a string
    return table, name, value


def with_settings(scenario: Scenario, items: list[str]) -> Scenario:
    """``scenario`` with ``--set`` arguments applied, re-validated.

    Each one replaces whichever spelling the file used. An error names the ``--set``
    argument that made the scenario invalid: they are applied one after the other; only
    when that fails but all of them together are valid (two keys that must change
    together) is the combination used.
    """
    if not items:
        return scenario
    settings = [(item, *parse_setting(item)) for item in items]
    data = scenario.to_dict()
    first_error: ScenarioError | None = None
    for item, table, key, value in settings:
        where = f"--set {item}"
        try:
            data = apply_overrides(data, {table: {key: value}})
        except ScenarioError as err:
            raise ScenarioError(f"{where}: {err}") from None
        try:
            scenario_from_dict(data, where)
        except ScenarioError as err:
            first_error = first_error or err
    try:
        return scenario_from_dict(data, scenario.source)
    except ScenarioError:
        raise first_error or ScenarioError(f"--set {' --set '.join(items)}: invalid") from None


def apply_overrides(data: dict[str, Any], tables: dict[str, dict[str, Any]]) -> dict[str, Any]:
    """``data`` (scenario tables) with ``tables`` of overrides applied (see
    :meth:`Scenario.with_overrides`); raises :class:`ScenarioError` for an index out of range
    or a key into something that is not a table."""
    data = {k: (list(v) if isinstance(v, list) else dict(v) if isinstance(v, dict) else v)
            for k, v in data.items()}  # fmt: skip
    for table, values in tables.items():
        if not isinstance(values, dict):  # a whole array of tables, e.g. obstacles=[]
            data[table] = values
            continue
        for key, value in values.items():
            _override(data, table, key, value)
    return data


def _override(data: dict[str, Any], table: str, key: str, value: Any) -> None:
    if table == "":
        data[key] = value
        return
    head, dot, rest = key.partition(".")
    if isinstance(data.get(table), list) or (table in _ARRAYS and table not in data):
        items = data.setdefault(table, [])
        if not (dot and head.isdigit()):
            raise ScenarioError(f"{table}.{key}: expected {table}.INDEX.KEY, e.g. {table}.0.radius")
        index = int(head)
        if index >= len(items):
            raise ScenarioError(
                f"{table}.{key}: index {index} out of range ({len(items)} {table} in the scenario)"
            )
        items[index] = dict(items[index])
        items[index][rest] = value
        return
    target = data.setdefault(table, {})
    if not isinstance(target, dict):
        raise ScenarioError(f"{table}.{key}: [{table}] is not a table")
    target = dict(target)
    data[table] = target
    if dot and isinstance(target.get(head), list):  # e.g. environment.gusts.0.magnitude_mps
        _override(target, head, rest, value)
        return
    for other in _SPELLINGS.get((table, key), ()):
        target.pop(other, None)
    target[key] = value


# --- the file format -------------------------------------------------------------------

_NUM = (int, float)
# table -> key -> (accepted types, required)
_SCHEMA: dict[str, dict[str, tuple[tuple[type, ...], bool]]] = {
    "": {"name": ((str,), True), "description": ((str,), False), "seed": ((int,), False)},
    "workspace": {"radius": (_NUM, True), "vehicle_radius": (_NUM, True)},
    "obstacles": {"center": ((list,), True), "radius": (_NUM, True)},
    "start": {"position": ((list,), True), "attitude": ((list,), False),
              "attitude_deg": ((list,), False)},
    "target": {"position": ((list,), False), "azimuth": (_NUM, False),
               "azimuth_deg": (_NUM, False)},
    "navigation": {"k": (_NUM, False), "eps_nh": (_NUM, False)},
    "control": {"k_u": (_NUM, False), "k_u_speed_one_unit_behind": (_NUM, False),
                "k_z": (_NUM, False), "k_phi": ((list,), False), "rate_hz": (_NUM, False),
                "u_max": (_NUM, False), "bank_law": ((str,), False), "bank_fade": (_NUM, False),
                "law": ((str,), False)},
    "simulation": {"duration": (_NUM, False), "position_tolerance": (_NUM, False),
                   "angle_tolerance_deg": (_NUM, False)},
    "flight": {"capture_radius": (_NUM, False), "heading_tolerance_deg": (_NUM, False),
               "gamma_tolerance_deg": (_NUM, False), "bank": ((str,), False),
               "metres_per_unit": (_NUM, False), "duration": (_NUM, False),
               "guidance_rate_hz": (_NUM, False), "autopilot": ((str,), False),
               "gate_radius": (_NUM, False), "fly_past_s": (_NUM, False),
               "twin_start": ((str,), False), "lateral": ((str,), False)},
    "environment": {"wind_speed_mps": (_NUM, False), "wind_from_deg": (_NUM, False),
                    "wind_down_mps": (_NUM, False), "wind_ned_mps": ((list,), False),
                    "turbulence": ((str,), False), "turbulence_severity": ((int,), False),
                    "turbulence_wind_20ft_mps": (_NUM, False),
                    "turbulence_seed": ((int,), False), "gusts": ((list,), False)},
    "gusts": {"start_s": (_NUM, True), "ramp_s": (_NUM, True), "hold_s": (_NUM, False),
              "decay_s": (_NUM, True), "magnitude_mps": (_NUM, True),
              "direction": ((list,), True), "frame": ((str,), False)},
    "sensors": {"position_sigma_m": (_NUM, False), "attitude_sigma_deg": (_NUM, False),
                "course_sigma_deg": (_NUM, False), "airspeed_sigma_mps": (_NUM, False),
                "position_bias_m": ((list,), False), "attitude_bias_deg": ((list,), False),
                "course_bias_deg": (_NUM, False), "airspeed_bias_mps": (_NUM, False),
                "latency_s": (_NUM, False), "update_rate_hz": (_NUM, False),
                "seed": ((int,), False)},
}  # fmt: skip
_TABLES = (
    "workspace", "start", "target", "navigation", "control", "simulation", "flight",
    "environment", "sensors",
)  # fmt: skip
_ARRAYS = ("obstacles",)  # arrays of tables at the top level

# keys that spell the same setting: setting one removes the others
_SPELLING_GROUPS: tuple[tuple[str, tuple[str, ...]], ...] = (
    ("start", ("attitude", "attitude_deg")),
    ("target", ("azimuth", "azimuth_deg")),
    ("control", ("k_u", "k_u_speed_one_unit_behind")),
    ("environment", ("wind_ned_mps", "wind_speed_mps")),
    ("environment", ("wind_ned_mps", "wind_from_deg")),
    ("environment", ("wind_ned_mps", "wind_down_mps")),
    ("environment", ("turbulence", "turbulence_severity")),
    ("environment", ("turbulence", "turbulence_wind_20ft_mps")),
)
_SPELLINGS: dict[tuple[str, str], tuple[str, ...]] = {}
for _table, _keys in _SPELLING_GROUPS:
    for _key in _keys:
        _others = tuple(k for k in _keys if k != _key)
        _SPELLINGS[(_table, _key)] = _SPELLINGS.get((_table, _key), ()) + _others


class _Fields:
    """Typed access to one table of the file, with errors naming file and field."""

    def __init__(self, where: str, table: str, data: Any):
        self.where, self.table = where, table
        if not isinstance(data, dict):
            raise ScenarioError(f"{where}: [{table}]: must be a table")
        schema = _SCHEMA[table.split("[")[0].rsplit(".", 1)[-1]]
        for key in data:
            if key not in schema:
                raise ScenarioError(
                    f"{where}: {self.name(key)}: unknown key (allowed: {', '.join(schema)})"
                )
        for key, (types, required) in schema.items():
            if required and key not in data:
                raise ScenarioError(f"{where}: {self.name(key)}: missing")
            value = data.get(key)
            if value is not None and (not isinstance(value, types) or isinstance(value, bool)):
                raise ScenarioError(
                    f"{where}: {self.name(key)}: expected {_type_name(types)}, "
                    f"got {type(value).__name__} {value!r}"
                )
        self.data = data

    def name(self, key: str) -> str:
        return f"{self.table}.{key}" if self.table else key

    def get(self, key: str, default: Any = None) -> Any:
        return self.data.get(key, default)

    def number(self, key: str, default: float | None = None, *, lo: float | None = None,
               hi: float | None = None, open_lo: bool = True) -> float:  # fmt: skip
        value = self.data.get(key, default)
        if value is None:
            raise ScenarioError(f"{self.where}: {self.name(key)}: missing")
        value = float(value)
        bad = not math.isfinite(value)
        if lo is not None:
            bad |= value <= lo if open_lo else value < lo
        if hi is not None:
            bad |= value > hi
        if bad:
            bound = f"{'>' if open_lo else '>='} {lo}" if lo is not None else "finite"
            if hi is not None:
                bound += f" and <= {hi}"
            raise ScenarioError(f"{self.where}: {self.name(key)}: must be {bound}, got {value}")
        return value

    def optional(self, key: str, **bounds: float) -> float | None:
        """:meth:`number` for a key whose absence means "not set" (``None``)."""
        return None if self.data.get(key) is None else self.number(key, **bounds)

    def vector(self, key: str, n: int = 3, default: list | None = None) -> tuple[float, ...]:
        value = self.data.get(key, default)
        if (
            not isinstance(value, list)
            or len(value) != n
            or not all(isinstance(v, _NUM) and not isinstance(v, bool) for v in value)
            or not all(math.isfinite(v) for v in value)
        ):
            raise ScenarioError(
                f"{self.where}: {self.name(key)}: expected {n} finite numbers, got {value!r}"
            )
        return tuple(float(v) for v in value)

    def choice_free(self, key: str, default: str) -> str:
        """A non-empty string."""
        value = self.data.get(key, default)
        if not isinstance(value, str) or not value.strip():
            raise ScenarioError(f"{self.where}: {self.name(key)}: expected a non-empty string")
        return value

    def integer(self, key: str, default: int | None, lo: int, hi: int) -> int | None:
        """An integer in ``[lo, hi]`` (``default`` when absent)."""
        value = self.data.get(key, default)
        if value is None:
            return None
        if not (isinstance(value, int) and not isinstance(value, bool) and lo <= value <= hi):
            raise ScenarioError(
                f"{self.where}: {self.name(key)}: must be an integer in [{lo}, {hi}], got {value!r}"
            )
        return value

    def choice(self, key: str, options: tuple[str, ...], default: str) -> str:
        value = self.data.get(key, default)
        if value not in options:
            raise ScenarioError(
                f"{self.where}: {self.name(key)}: must be one of {', '.join(options)}, "
                f"got {value!r}"
            )
        return value


def _type_name(types: tuple[type, ...]) -> str:
    if float in types:
        return "a number"
    return {list: "an array", str: "a string", int: "an integer"}[types[0]]


def read_toml(path: Path, error: type[InputError] = ScenarioError) -> tuple[str, dict[str, Any]]:
    """The text and the tables of a TOML file; ``error`` (one line) if unreadable or malformed."""
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as err:
        raise error(f"{path}: cannot read: {err.strerror}") from None
    except UnicodeDecodeError as err:
        raise error(f"{path}: not UTF-8 text (byte {err.start}): a TOML file is UTF-8") from None
    try:
        return text, tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        raise error(f"{path}: malformed TOML: {err}") from None


def load_scenario(path: str | Path) -> Scenario:
    """Read and validate a scenario TOML file."""
    text, data = read_toml(Path(path))
    return scenario_from_dict(data, str(path), text)


def scenario_from_dict(data: dict[str, Any], where: str = "<scenario>", text: str = "") -> Scenario:
    """Validate a parsed scenario (the TOML file's tables as dicts)."""
    top = _Fields(where, "", {k: v for k, v in data.items() if k not in (*_TABLES, "obstacles")})
    tables = {t: _Fields(where, t, data.get(t, {})) for t in _TABLES}
    raw_obstacles = data.get("obstacles", [])
    if not isinstance(raw_obstacles, list):
        raise ScenarioError(f"{where}: obstacles: must be an array of tables ([[obstacles]])")

    ws = tables["workspace"]
    obstacles = []
    for i, raw in enumerate(raw_obstacles):
        ob = _Fields(where, f"obstacles[{i}]", raw)
        obstacles.append(Obstacle(ob.vector("center"), ob.number("radius", lo=0.0)))
    workspace = Workspace(
        radius=ws.number("radius", lo=0.0),
        vehicle_radius=ws.number("vehicle_radius", lo=0.0, open_lo=False),
        obstacles=tuple(obstacles),
    )
    workspace.validate(where)

    start = tables["start"]
    if start.get("attitude") is not None and start.get("attitude_deg") is not None:
        raise ScenarioError(f"{where}: start.attitude: give attitude or attitude_deg, not both")
    if start.get("attitude_deg") is not None:
        attitude = tuple(math.radians(a) for a in start.vector("attitude_deg"))
    else:
        attitude = start.vector("attitude", default=[0.0, 0.0, 0.0])
    if abs(attitude[1]) >= math.pi / 2:
        raise ScenarioError(f"{where}: start.attitude: elevation must be in (-90, 90) deg")
    start_ned = start.vector("position")
    workspace.check_free(start_ned, "start.position", where)

    target = tables["target"]
    if target.get("azimuth") is not None and target.get("azimuth_deg") is not None:
        raise ScenarioError(f"{where}: target.azimuth: give azimuth or azimuth_deg, not both")
    if target.get("azimuth_deg") is not None:
        azimuth = math.radians(target.number("azimuth_deg"))
    else:
        azimuth = target.number("azimuth", 0.0)
    target_ned = target.vector("position", default=[0.0, 0.0, 0.0])
    workspace.check_free(target_ned, "target.position", where)
    if math.dist(start_ned, target_ned) == 0.0:
        raise ScenarioError(f"{where}: start.position: equals the target position")

    nv = tables["navigation"]
    navigation = NavigationParams(
        k=nv.number("k", NavigationParams.k, lo=0.0, hi=50.0),
        eps_nh=nv.number("eps_nh", NavigationParams.eps_nh, lo=0.0, hi=1.0),
    )

    ct = tables["control"]
    if ct.get("k_u") is not None and ct.get("k_u_speed_one_unit_behind") is not None:
        raise ScenarioError(
            f"{where}: control.k_u: give one of k_u and k_u_speed_one_unit_behind, not both"
        )
    k_u_rule = None
    if ct.get("k_u") is not None:
        k_u = ct.number("k_u", lo=0.0)
    else:
        k_u_rule = ct.number("k_u_speed_one_unit_behind", DEFAULT_K_U_RULE, lo=0.0)
        nf = DipolarNavigationFunction(workspace, target_ned, azimuth, navigation.k,
                                       navigation.eps_nh)  # fmt: skip
        k_u = k_u_from_speed_one_unit_behind(nf, k_u_rule, where)
    k_phi = ct.vector("k_phi", default=[1.0, 1.0, 1.0])
    if not all(0 < k <= 1000 for k in k_phi):
        raise ScenarioError(
            f"{where}: control.k_phi: gains must be in (0, 1000], got {list(k_phi)}"
        )
    u_max = ct.get("u_max", ControlParams.u_max)
    control = ControlParams(
        k_u=k_u,
        k_z=ct.number("k_z", 0.0, lo=0.0, open_lo=False),
        k_phi=k_phi,  # type: ignore[arg-type]
        rate_hz=ct.number("rate_hz", ControlParams.rate_hz, lo=1.0, hi=10000.0, open_lo=False),
        u_max=None if u_max == 0 else ct.number("u_max", ControlParams.u_max, lo=0.0),
        bank_law=ct.choice("bank_law", BANK_LAWS, ControlParams.bank_law),
        bank_fade=ct.number("bank_fade", ControlParams.bank_fade, lo=1e-9, hi=10.0),
    )
    try:
        law = check_law_name(ct.choice_free("law", DEFAULT_LAW), f"{where}: control.law")
    except LawError as err:
        raise ScenarioError(str(err)) from None

    sm = tables["simulation"]
    simulation = SimulationParams(
        duration=sm.number("duration", SimulationParams.duration, lo=0.0, hi=1e5),
        position_tolerance=sm.number(
            "position_tolerance", SimulationParams.position_tolerance, lo=0.0
        ),  # fmt: skip
        angle_tolerance_deg=sm.number(
            "angle_tolerance_deg", SimulationParams.angle_tolerance_deg, lo=0.0, hi=180.0
        ),  # fmt: skip
    )

    fl = tables["flight"]

    flight = FlightParams(
        capture_radius=fl.optional("capture_radius", lo=0.0),
        heading_tolerance_deg=fl.optional("heading_tolerance_deg", lo=0.0, hi=180.0),
        gamma_tolerance_deg=fl.optional("gamma_tolerance_deg", lo=0.0, hi=90.0),
        bank=fl.choice("bank", BANK_MODES, FlightParams.bank),
        metres_per_unit=fl.optional("metres_per_unit", lo=0.0),
        duration=fl.optional("duration", lo=0.0, hi=1e5),
        guidance_rate_hz=fl.number("guidance_rate_hz", FlightParams.guidance_rate_hz, lo=0.0,
                                   hi=1000.0),
        autopilot=None if fl.get("autopilot") is None else fl.choice("autopilot", AUTOPILOTS, ""),
        gate_radius=fl.optional("gate_radius", lo=0.0),
        fly_past_s=fl.number("fly_past_s", DEFAULT_FLY_PAST_S, lo=0.0, hi=1e4, open_lo=False),
        twin_start=fl.choice("twin_start", TWIN_STARTS, FlightParams.twin_start),
        lateral=fl.choice("lateral", LATERAL_MODES, FlightParams.lateral),
    )  # fmt: skip
    environment = _environment(tables["environment"], where)
    sensors = _sensors(tables["sensors"], flight.guidance_rate_hz, where)

    for table, duration, rate in (
        ("simulation", simulation.duration, control.rate_hz),
        ("flight", flight.duration or DEFAULT_FLIGHT_DURATION_S, flight.guidance_rate_hz),
    ):
        if duration * rate > MAX_SAMPLES:
            raise ScenarioError(
                f"{where}: {table}.duration: {duration:g} s at {rate:g} Hz is "
                f"{duration * rate:.3g} samples, more than the {MAX_SAMPLES:.0e} a run holds "
                "in memory"
            )
    if not top.get("name").strip():
        raise ScenarioError(f"{where}: name: must not be empty")
    return Scenario(
        name=top.get("name"),
        description=top.get("description", ""),
        workspace=workspace,
        start_ned=start_ned,  # type: ignore[arg-type]
        start_attitude=attitude,  # type: ignore[arg-type]
        target_ned=target_ned,  # type: ignore[arg-type]
        target_azimuth=azimuth,
        navigation=navigation,
        control=control,
        simulation=simulation,
        flight=flight,
        k_u_rule=k_u_rule,
        seed=top.get("seed"),
        source=where,
        text=text,
        environment=environment,
        sensors=sensors,
        law=law,
        tables=copy.deepcopy(data),
    )


def _environment(env: _Fields, where: str) -> EnvironmentParams:
    """The ``[environment]`` table (see :mod:`nav.environment`)."""
    given = [k for k in ("wind_speed_mps", "wind_from_deg", "wind_down_mps") if k in env.data]
    if given and "wind_ned_mps" in env.data:
        raise ScenarioError(
            f"{where}: environment.wind_ned_mps: give wind_ned_mps or wind_speed_mps / "
            f"wind_from_deg, not both (got {', '.join(given)})"
        )
    if "wind_ned_mps" in env.data:
        wind = env.vector("wind_ned_mps")
        if math.hypot(wind[0], wind[1]) > MAX_WIND_MPS or abs(wind[2]) > MAX_WIND_MPS / 2:
            raise ScenarioError(
                f"{where}: environment.wind_ned_mps: {list(wind)} m/s is beyond "
                f"{MAX_WIND_MPS:g} m/s horizontal or {MAX_WIND_MPS / 2:g} m/s vertical"
            )
    else:
        speed = env.number("wind_speed_mps", 0.0, lo=0.0, hi=MAX_WIND_MPS, open_lo=False)
        if speed and "wind_from_deg" not in env.data:
            raise ScenarioError(
                f"{where}: environment.wind_from_deg: missing (wind_speed_mps given)"
            )
        from_deg = env.number("wind_from_deg", 0.0)
        down = env.number("wind_down_mps", 0.0, lo=-MAX_WIND_MPS / 2, hi=MAX_WIND_MPS / 2)
        wind = wind_from_meteorological(speed, from_deg, down)
    level = env.get("turbulence")
    custom = [k for k in ("turbulence_severity", "turbulence_wind_20ft_mps") if k in env.data]
    if level is not None and custom:
        raise ScenarioError(
            f"{where}: environment.turbulence: give a level or {' / '.join(custom)}, not both"
        )
    if custom:
        severity = env.integer("turbulence_severity", 1, 0, 7) or 0
        wind_20ft = env.number("turbulence_wind_20ft_mps", 0.0, lo=0.0, hi=MAX_WIND_MPS,
                               open_lo=False)  # fmt: skip
        level = "custom"
    else:
        level = env.choice("turbulence", tuple(TURBULENCE_LEVELS), "none")
        severity, wind_20ft = TURBULENCE_LEVELS[level], 0.0
    gusts_raw = env.get("gusts", [])
    if not isinstance(gusts_raw, list):
        raise ScenarioError(f"{where}: environment.gusts: must be an array of tables")
    gusts = []
    for i, raw in enumerate(gusts_raw):
        g = _Fields(where, f"environment.gusts[{i}]", raw)
        direction = g.vector("direction")
        if not any(direction):
            raise ScenarioError(f"{where}: {g.name('direction')}: must not be zero")
        gusts.append(
            Gust(
                start_s=g.number("start_s", lo=0.0, hi=1e5, open_lo=False),
                ramp_s=g.number("ramp_s", lo=0.0, hi=1e3),
                hold_s=g.number("hold_s", 0.0, lo=0.0, hi=1e4, open_lo=False),
                decay_s=g.number("decay_s", lo=0.0, hi=1e3),
                magnitude_mps=g.number("magnitude_mps", lo=0.0, hi=MAX_WIND_MPS),
                direction=direction,  # type: ignore[arg-type]
                frame=g.choice("frame", tuple(GUST_FRAMES), "ned"),
            )
        )
    order = sorted(range(len(gusts)), key=lambda i: gusts[i].start_s)
    for a, b in zip(order, order[1:], strict=False):
        if gusts[b].start_s < gusts[a].end_s:
            raise ScenarioError(
                f"{where}: environment.gusts[{b}].start_s: starts at {gusts[b].start_s:g} s, "
                f"before gusts[{a}] ends at {gusts[a].end_s:g} s (JSBSim runs one 1-cosine "
                "gust at a time)"
            )
    return EnvironmentParams(
        wind_ned_mps=wind,  # type: ignore[arg-type]
        turbulence=level,
        turbulence_severity=severity,
        turbulence_wind_20ft_mps=wind_20ft,
        turbulence_seed=env.integer("turbulence_seed", None, *JSBSIM_SEED_RANGE),
        gusts=tuple(gusts[i] for i in order),
    )


def _sensors(sn: _Fields, guidance_rate_hz: float, where: str) -> SensorParams:
    """The ``[sensors]`` table (see :mod:`nav.sensors`)."""

    def sigma(key: str, hi: float) -> float:
        return sn.number(key, 0.0, lo=0.0, hi=hi, open_lo=False)

    def bounded_vector(key: str, n: int, hi: float) -> tuple[float, ...]:
        v = sn.vector(key, n, [0.0] * n)
        if any(abs(c) > hi for c in v):
            raise ScenarioError(f"{where}: sensors.{key}: each value must be within +-{hi:g}")
        return v

    latency = sn.number("latency_s", 0.0, lo=0.0, hi=MAX_LATENCY_S, open_lo=False)
    steps = latency * guidance_rate_hz
    if abs(steps - round(steps)) > 1e-6:
        raise ScenarioError(
            f"{where}: sensors.latency_s: {latency:g} s is not a multiple of the guidance "
            f"period {1.0 / guidance_rate_hz:g} s (flight.guidance_rate_hz {guidance_rate_hz:g})"
        )
    rate = sn.optional("update_rate_hz", lo=0.0, hi=guidance_rate_hz)
    return SensorParams(
        position_sigma_m=sigma("position_sigma_m", 1000.0),
        attitude_sigma_deg=sigma("attitude_sigma_deg", 30.0),
        course_sigma_deg=sigma("course_sigma_deg", 30.0),
        airspeed_sigma_mps=sigma("airspeed_sigma_mps", 30.0),
        position_bias_m=bounded_vector("position_bias_m", 3, 1000.0),  # type: ignore[arg-type]
        attitude_bias_deg=bounded_vector("attitude_bias_deg", 2, 30.0),  # type: ignore[arg-type]
        course_bias_deg=sn.number("course_bias_deg", 0.0, lo=-30.0, hi=30.0, open_lo=False),
        airspeed_bias_mps=sn.number("airspeed_bias_mps", 0.0, lo=-30.0, hi=30.0, open_lo=False),
        latency_s=latency,
        update_rate_hz=rate,
        seed=sn.integer("seed", None, 0, 2**63 - 1),
    )


def k_u_from_speed_one_unit_behind(
    nf: DipolarNavigationFunction, speed: float, where: str = "<scenario>"
) -> float:
    """k_u such that ``k_u |grad V|^2 = speed`` one unit behind the target (on its axis)."""
    axis = nf.target_axis
    behind = [c - a for c, a in zip(nf.target_ned, axis, strict=True)]
    grad = nf.gradient(behind)[0]
    g2 = float(grad @ grad)
    if not (g2 > 0 and math.isfinite(g2)):
        raise ScenarioError(
            f"{where}: control.k_u_speed_one_unit_behind: the point one unit behind the target "
            f"is not in free space"
        )
    return speed / g2


def scenario_to_dict(s: Scenario) -> dict[str, Any]:
    """The TOML tables of a scenario (angles in degrees where the file allows it)."""
    control: dict[str, Any] = {
        "k_z": s.control.k_z,
        "k_phi": list(s.control.k_phi),
        "rate_hz": s.control.rate_hz,
        "u_max": 0.0 if s.control.u_max is None else s.control.u_max,
        "bank_law": s.control.bank_law,
        "bank_fade": s.control.bank_fade,
    }
    if s.k_u_rule is None:
        control["k_u"] = s.control.k_u
    else:
        control["k_u_speed_one_unit_behind"] = s.k_u_rule
    flight = {k: v for k, v in vars(s.flight).items() if v is not None}
    data: dict[str, Any] = {"name": s.name, "description": s.description}
    if s.seed is not None:
        data["seed"] = s.seed
    data |= {
        "workspace": {"radius": s.workspace.radius, "vehicle_radius": s.workspace.vehicle_radius},
        "obstacles": [
            {"center": list(o.center_ned), "radius": o.radius} for o in s.workspace.obstacles
        ],
        "start": {"position": list(s.start_ned), "attitude": list(s.start_attitude)},
        "target": {"position": list(s.target_ned), "azimuth": s.target_azimuth},
        "navigation": vars(s.navigation).copy(),
        "control": control,
        "simulation": vars(s.simulation).copy(),
        "flight": flight,
    }
    return data


def dump_scenario(s: Scenario, path: str | Path) -> Path:
    """Write ``s`` as a scenario file that :func:`load_scenario` reads back equal."""
    path = Path(path)
    text = tomli_w.dumps(scenario_to_dict(s))
    path.write_text(text)
    return path
