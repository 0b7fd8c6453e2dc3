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

from nav.control import BANK_LAWS, ControlParams
from nav.environment import (
    GUST_FRAMES,
    MAX_WIND_MPS,
    TURBULENCE_LEVELS,
    TURBULENCE_SEED_RANGE,
    EnvironmentParams,
    Gust,
    wind_from_meteorological,
)
from nav.errors import InputError, ScenarioError
from nav.law import DEFAULT_LAW, LawError, check_law_name
from nav.navfun import DipolarNavigationFunction
from nav.safety import SAFETY_MODES, SafetyParams
from nav.sensors import SensorParams
from nav.tomlcheck import Interval, Table, toml_text
from nav.workspace import Obstacle, Workspace

BANK_MODES = ("coordinated", "paper")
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
    """The aircraft models' run: every model's finish line and stop rule, the scale, and
    the guidance adapter (nothing in it is JSBSim's: the inner loop is the aircraft
    profile's ``[autopilot] kind``).

    ``capture_radius`` (units) and the heading / flight-path-angle tolerances (deg) define
    ``arrived`` vs ``captured`` (``None``: the aircraft profile's ``[capture]`` values, else
    5 units, 15 deg and the smaller of the envelope's sustained climb and descent);
    ``duration`` (s) bounds the flight (``None``: 600 s).
    The capture sphere, its tolerances, ``gate_radius`` (units, ``None``: the capture
    radius) and ``fly_past_s`` are the finish line of every model (:mod:`nav.finish`):
    a vehicle that cannot stop flies on past its capture until it leaves the capture
    sphere again, at most ``fly_past_s`` seconds.

    ``metres_per_unit`` (``None``: the aircraft profile's) scales the workspace for the
    aircraft models; ``guidance_rate_hz`` is the rate the law and the adapter run at;
    ``bank`` is the adapter's bank translation (``coordinated`` or ``paper``) and
    ``lateral`` its course-to-turn-rate law (``latched`` or ``plain``,
    :mod:`fdm_bridge.guidance`); ``twin_start`` is where the kinematic twin of a flight
    starts: ``scenario`` (the scenario's start) or ``flown`` (the aircraft's trimmed start:
    its position, flight-path angle, course and bank).
    """

    capture_radius: float | None = None
    heading_tolerance_deg: float | None = None
    gamma_tolerance_deg: float | None = None
    bank: str = "coordinated"
    metres_per_unit: float | None = None
    duration: float | None = None
    guidance_rate_hz: float = 20.0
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
    safety: SafetyParams = field(default_factory=SafetyParams)
    tables: dict[str, Any] = field(default_factory=dict, compare=False, hash=False, repr=False)
    """The validated tables as given (the user's keys and spellings): what
    :meth:`to_dict` returns and case files are written from."""

    @property
    def start_state(self) -> tuple[float, ...]:
        """n(0) = [x, y, z, phi1, phi2, phi3]."""
        return (*self.start_ned, *self.start_attitude)

    def to_dict(self) -> dict[str, Any]:
        """The scenario as TOML tables, with the keys and spellings its file used."""
        from nav.scenario_edit import scenario_to_dict

        return copy.deepcopy(self.tables) if self.tables else scenario_to_dict(self)

    def with_overrides(self, **tables: dict[str, Any]) -> Scenario:
        """A copy with some table keys replaced, e.g. ``navigation={"k": 5}``; re-validated.

        A key replaces whichever spelling of its setting the scenario used (``attitude_deg``
        replaces ``attitude``, ``k_u`` replaces ``k_u_speed_one_unit_behind``, ...).
        ``obstacles={"0.radius": 20}`` sets a key of one table of an array of tables,
        ``obstacles=[...]`` replaces the whole array.
        """
        from nav.scenario_edit import apply_overrides

        return scenario_from_dict(apply_overrides(self.to_dict(), tables), self.source)


# --- the file format -------------------------------------------------------------------
# --- the file format -------------------------------------------------------------------

# table -> its keys (those without a default are required: reading them says `missing`)
_KEYS: dict[str, tuple[str, ...]] = {
    "": ("name", "description", "seed"),
    "workspace": ("radius", "vehicle_radius"),
    "obstacles": ("center", "radius"),
    "start": ("position", "attitude", "attitude_deg"),
    "target": ("position", "azimuth", "azimuth_deg"),
    "navigation": ("k", "eps_nh"),
    "control": ("k_u", "k_u_speed_one_unit_behind", "k_z", "k_phi", "rate_hz", "u_max",
                "bank_law", "bank_fade", "law", "safety", "safety_margin", "safety_turn_lag_s"),
    "simulation": ("duration", "position_tolerance", "angle_tolerance_deg"),
    "flight": ("capture_radius", "heading_tolerance_deg", "gamma_tolerance_deg", "bank",
               "metres_per_unit", "duration", "guidance_rate_hz", "gate_radius", "fly_past_s",
               "twin_start", "lateral"),
    "environment": ("wind_speed_mps", "wind_from_deg", "wind_down_mps", "wind_ned_mps",
                    "turbulence", "turbulence_severity", "turbulence_wind_20ft_mps",
                    "turbulence_seed", "gusts"),
    "gusts": ("start_s", "ramp_s", "hold_s", "decay_s", "magnitude_mps", "direction", "frame"),
    "sensors": ("position_sigma_m", "attitude_sigma_deg", "course_sigma_deg",
                "airspeed_sigma_mps", "position_bias_m", "attitude_bias_deg", "course_bias_deg",
                "airspeed_bias_mps", "latency_s", "update_rate_hz", "seed"),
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


def _table(where: str, name: str, data: Any) -> Table:
    """One table of a scenario file, its keys checked (:mod:`nav.tomlcheck`)."""
    kind = name.rsplit(".", 2)[-2] if name[-1:].isdigit() else name  # gusts.0 -> gusts
    return Table(where, name, data, _KEYS[kind], ScenarioError)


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
    if isinstance(data.get("flight"), dict) and "autopilot" in data["flight"]:
        raise ScenarioError(
            f"{where}: flight.autopilot: the inner loop is the aircraft profile's "
            "[autopilot] kind: set aircraft.autopilot.kind instead "
            "(--set aircraft.autopilot.kind=classic; in a batch, a sweep key)"
        )
    top = _table(where, "", {k: v for k, v in data.items() if k not in (*_TABLES, *_ARRAYS)})
    tables = {t: _table(where, t, data.get(t, {})) for t in _TABLES}
    whole = Table(where, "", data, None, ScenarioError)
    name = top.string("name")

    ws = tables["workspace"]
    obstacles = [
        Obstacle(ob.vector("center"), ob.number("radius", within="(0, inf)"))
        for ob in whole.tables("obstacles", _KEYS["obstacles"])
    ]
    workspace = Workspace(
        radius=ws.number("radius", within="(0, inf)"),
        vehicle_radius=ws.number("vehicle_radius", within="[0, inf)"),
        obstacles=tuple(obstacles),
    )
    workspace.validate(where)

    start = tables["start"]
    attitude = start.angles("attitude", 3, [0.0, 0.0, 0.0])
    if abs(attitude[1]) >= math.pi / 2:
        raise start.fail("attitude", "elevation must be in (-90, 90) deg")
    start_ned = start.vector("position")
    workspace.check_free(start_ned, "start.position", where)

    target = tables["target"]
    azimuth = target.angle("azimuth", 0.0)
    target_ned = target.vector("position", default=[0.0, 0.0, 0.0])
    workspace.check_free(target_ned, "target.position", where)
    if math.dist(start_ned, target_ned) == 0.0:
        raise start.fail("position", "equals the target position")

    nv = tables["navigation"]
    navigation = NavigationParams(
        k=nv.number("k", NavigationParams.k, "(0, 50]"),
        eps_nh=nv.number("eps_nh", NavigationParams.eps_nh, "(0, 1]"),
    )

    ct = tables["control"]
    ct.one_of("k_u", "k_u_speed_one_unit_behind")
    k_u_rule = None
    if ct.has("k_u"):
        k_u = ct.number("k_u", within="(0, inf)")
    else:
        k_u_rule = ct.number("k_u_speed_one_unit_behind", DEFAULT_K_U_RULE, "(0, inf)")
        nf = DipolarNavigationFunction(workspace, target_ned, azimuth, navigation.k,
                                       navigation.eps_nh)  # fmt: skip
        k_u = k_u_from_speed_one_unit_behind(nf, k_u_rule, where)
    u_max = ct.number("u_max", ControlParams.u_max, "[0, inf)")
    control = ControlParams(
        k_u=k_u,
        k_z=ct.number("k_z", 0.0, "[0, inf)"),
        k_phi=ct.vector("k_phi", 3, [1.0, 1.0, 1.0], "(0, 1000]"),  # type: ignore[arg-type]
        rate_hz=ct.number("rate_hz", ControlParams.rate_hz, "[1, 10000]"),
        u_max=None if u_max == 0 else u_max,
        bank_law=ct.choice("bank_law", BANK_LAWS, ControlParams.bank_law),
        bank_fade=ct.number("bank_fade", ControlParams.bank_fade, "(1e-9, 10]"),
    )
    try:
        law = check_law_name(ct.string("law", DEFAULT_LAW), f"{where}: control.law")
    except LawError as err:
        raise ScenarioError(str(err)) from None
    safety = SafetyParams(
        mode=ct.choice("safety", SAFETY_MODES, SafetyParams.mode),
        margin=ct.optional("safety_margin", "(0, inf)"),
        turn_lag_s=ct.optional("safety_turn_lag_s", "[0, inf)"),
    )

    sm = tables["simulation"]
    simulation = SimulationParams(
        duration=sm.number("duration", SimulationParams.duration, "(0, 1e5]"),
        position_tolerance=sm.number(
            "position_tolerance", SimulationParams.position_tolerance, "(0, inf)"
        ),
        angle_tolerance_deg=sm.number(
            "angle_tolerance_deg", SimulationParams.angle_tolerance_deg, "(0, 180]"
        ),
    )

    fl = tables["flight"]
    flight = FlightParams(
        capture_radius=fl.optional("capture_radius", "(0, inf)"),
        heading_tolerance_deg=fl.optional("heading_tolerance_deg", "(0, 180]"),
        gamma_tolerance_deg=fl.optional("gamma_tolerance_deg", "(0, 90]"),
        bank=fl.choice("bank", BANK_MODES, FlightParams.bank),
        metres_per_unit=fl.optional("metres_per_unit", "(0, inf)"),
        duration=fl.optional("duration", "(0, 1e5]"),
        guidance_rate_hz=fl.number("guidance_rate_hz", FlightParams.guidance_rate_hz, "(0, 1000]"),
        gate_radius=fl.optional("gate_radius", "(0, inf)"),
        fly_past_s=fl.number("fly_past_s", DEFAULT_FLY_PAST_S, "[0, 1e4]"),
        twin_start=fl.choice("twin_start", TWIN_STARTS, FlightParams.twin_start),
        lateral=fl.choice("lateral", LATERAL_MODES, FlightParams.lateral),
    )
    environment = _environment(tables["environment"])
    sensors = _sensors(tables["sensors"], flight.guidance_rate_hz)

    for table, duration, rate in (
        ("simulation", simulation.duration, control.rate_hz),
        ("flight", flight.duration or DEFAULT_FLIGHT_DURATION_S, flight.guidance_rate_hz),
    ):
        if duration * rate > MAX_SAMPLES:
            raise tables[table].fail(
                "duration",
                f"{duration:g} s at {rate:g} Hz is {duration * rate:.3g} samples, more than "
                f"the {MAX_SAMPLES:.0e} a run holds in memory",
            )
    seed = top.integer("seed", None)
    return Scenario(
        name=name,
        description=top.string("description", "", empty=True),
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
        seed=seed,
        source=where,
        text=text,
        environment=environment,
        sensors=sensors,
        law=law,
        safety=safety,
        tables=copy.deepcopy(data),
    )


def _environment(env: Table) -> EnvironmentParams:
    """The ``[environment]`` table (see :mod:`nav.environment`)."""
    given = [k for k in ("wind_speed_mps", "wind_from_deg", "wind_down_mps") if env.has(k)]
    if given and env.has("wind_ned_mps"):
        raise env.fail(
            "wind_ned_mps",
            f"give wind_ned_mps or wind_speed_mps / wind_from_deg, not both "
            f"(got {', '.join(given)})",
        )
    if env.has("wind_ned_mps"):
        wind = env.vector("wind_ned_mps")
        # the tolerance: a wind of MAX_WIND_MPS given by speed and direction reads back
        if math.hypot(wind[0], wind[1]) > MAX_WIND_MPS * (1 + 1e-12) or (
            abs(wind[2]) > MAX_WIND_MPS / 2
        ):
            raise env.fail(
                "wind_ned_mps",
                f"{toml_text(list(wind))} m/s is beyond {MAX_WIND_MPS:g} m/s horizontal or "
                f"{MAX_WIND_MPS / 2:g} m/s vertical",
            )
    else:
        speed = env.number("wind_speed_mps", 0.0, Interval(0.0, MAX_WIND_MPS, True, True))
        if speed and not env.has("wind_from_deg"):
            raise env.fail("wind_from_deg", "missing (wind_speed_mps given)")
        from_deg = env.number("wind_from_deg", 0.0)
        down = env.number("wind_down_mps", 0.0, Interval(-MAX_WIND_MPS / 2, MAX_WIND_MPS / 2,
                                                         hi_closed=True))  # fmt: skip
        wind = wind_from_meteorological(speed, from_deg, down)
    custom = [k for k in ("turbulence_severity", "turbulence_wind_20ft_mps") if env.has(k)]
    if env.has("turbulence") and custom:
        raise env.fail("turbulence", f"give a level or {' / '.join(custom)}, not both")
    if custom:
        severity = env.integer("turbulence_severity", 1, "[0, 7]")
        wind_20ft = env.number("turbulence_wind_20ft_mps", 0.0,
                               Interval(0.0, MAX_WIND_MPS, True, True))  # fmt: skip
        level = "custom"
    else:
        level = env.choice("turbulence", tuple(TURBULENCE_LEVELS), "none")
        severity, wind_20ft = TURBULENCE_LEVELS[level], 0.0
    gusts = []
    for g in env.tables("gusts", _KEYS["gusts"]):
        direction = g.vector("direction")
        if not any(direction):
            raise g.fail("direction", "must not be zero")
        gusts.append(
            Gust(
                start_s=g.number("start_s", within="[0, 1e5]"),
                ramp_s=g.number("ramp_s", within="(0, 1e3]"),
                hold_s=g.number("hold_s", 0.0, "[0, 1e4]"),
                decay_s=g.number("decay_s", within="(0, 1e3]"),
                magnitude_mps=g.number("magnitude_mps", within=Interval(0.0, MAX_WIND_MPS,
                                                                        hi_closed=True)),
                direction=direction,  # type: ignore[arg-type]
                frame=g.choice("frame", GUST_FRAMES, "ned"),
            )
        )  # fmt: skip
    order = sorted(range(len(gusts)), key=lambda i: gusts[i].start_s)
    for a, b in zip(order, order[1:], strict=False):
        if gusts[b].start_s < gusts[a].end_s:
            raise env.fail(
                f"gusts.{b}.start_s",
                f"starts at {gusts[b].start_s:g} s, before gusts.{a} ends at "
                f"{gusts[a].end_s:g} s (the flight model runs one 1-cosine gust at a time)",
            )
    return EnvironmentParams(
        wind_ned_mps=wind,  # type: ignore[arg-type]
        turbulence=level,
        turbulence_severity=severity,
        turbulence_wind_20ft_mps=wind_20ft,
        turbulence_seed=env.integer("turbulence_seed", None, Interval(*TURBULENCE_SEED_RANGE,
                                                                      True, True)),
        gusts=tuple(gusts[i] for i in order),
    )  # fmt: skip


def _sensors(sn: Table, guidance_rate_hz: float) -> SensorParams:
    """The ``[sensors]`` table (see :mod:`nav.sensors`)."""

    def sigma(key: str, hi: float) -> float:
        return sn.number(key, 0.0, Interval(0.0, hi, True, True))

    def bias(key: str, n: int, hi: float) -> Any:
        return sn.vector(key, n, [0.0] * n, Interval(-hi, hi, True, True))

    latency = sn.number("latency_s", 0.0, Interval(0.0, MAX_LATENCY_S, True, True))
    steps = latency * guidance_rate_hz
    if abs(steps - round(steps)) > 1e-6:
        raise sn.fail(
            "latency_s",
            f"{latency:g} s is not a multiple of the guidance period {1.0 / guidance_rate_hz:g}"
            f" s (flight.guidance_rate_hz {guidance_rate_hz:g})",
        )
    return SensorParams(
        position_sigma_m=sigma("position_sigma_m", 1000.0),
        attitude_sigma_deg=sigma("attitude_sigma_deg", 30.0),
        course_sigma_deg=sigma("course_sigma_deg", 30.0),
        airspeed_sigma_mps=sigma("airspeed_sigma_mps", 30.0),
        position_bias_m=bias("position_bias_m", 3, 1000.0),
        attitude_bias_deg=bias("attitude_bias_deg", 2, 30.0),
        course_bias_deg=sn.number("course_bias_deg", 0.0, "[-30, 30]"),
        airspeed_bias_mps=sn.number("airspeed_bias_mps", 0.0, "[-30, 30]"),
        latency_s=latency,
        update_rate_hz=sn.optional("update_rate_hz", Interval(0.0, guidance_rate_hz,
                                                              hi_closed=True)),
        seed=sn.integer("seed", None, f"[0, {2**63 - 1}]"),
    )  # fmt: skip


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
