"""One JSBSim aircraft with the inner loop: trimmed start, references, stepping, state."""

import math
import weakref
from dataclasses import dataclass

import jsbsim
import numpy as np
from numpy.typing import NDArray

from fdm_bridge.autopilot import AUTOPILOTS
from fdm_bridge.build import load_fdm, make_build, remove_build
from fdm_bridge.dispersion import check_dispersed
from fdm_bridge.errors import FlightModelError, ProfileError, TrimError
from fdm_bridge.frames import GeoReference, radii_of_curvature_m
from fdm_bridge.profile import AircraftProfile
from fdm_bridge.properties import (
    ALL_NAMES,
    CONTROL,
    DISPERSION_FORCE_MAGNITUDE,
    ENV,
    FORCES,
    INTEGRATOR_START,
    LOOP,
    PISTON_ONLY,
    REF,
    STATE,
    TECS,
    TECS_NAMES,
    TECS_OPTIONAL,
    TECS_START,
    TRIM,
    check_properties,
)
from fdm_bridge.samples import FT_TO_M, LBF_TO_N, RECORD, RECORD_FIELDS, RECORD_TO_SI
from fdm_bridge.samples import KT_TO_MPS as KT_TO_MPS  # re-exported: where callers look
from fdm_bridge.trim import InitialCondition, trim_fallbacks, trim_start

# where raw_record() finds the geodetic position (the schema's JSBSim columns, in order)
_LAT, _LON, _H_MSL = (RECORD_FIELDS.index(f) for f in ("lat_rad", "lon_rad", "h_msl_m"))
_GET = jsbsim.FGPropertyNode.get_double_value
_SET = jsbsim.FGPropertyNode.set_double_value
_STATE_VECTOR = tuple(
    RECORD_FIELDS.index(f)
    for f in ("north_m", "east_m", "down_m", "phi_rad", "gamma_rad", "course_rad", "airspeed_mps")
)
_RECORD_TO_SI = tuple(RECORD_TO_SI.tolist())  # plain floats, for single records
_STATE_VECTOR_TO_SI = tuple(_RECORD_TO_SI[i] for i in _STATE_VECTOR)

GUST_FRAME_CODES = {"body": 1, "wind": 2, "ned": 3}
"""Gust frame name -> JSBSim's ``atmosphere/cosine-gust/frame`` code."""


@dataclass(frozen=True)
class References:
    """Inner-loop references (SI); ``course_gain_enabled`` False flies ``bank_rad`` alone."""

    course_rad: float
    gamma_rad: float
    bank_rad: float
    airspeed_mps: float
    course_gain_enabled: bool


@dataclass(frozen=True)
class Surfaces:
    """Normalised pilot commands as sent to the aircraft's FCS."""

    aileron: float
    elevator: float
    rudder: float
    throttle: float


@dataclass(frozen=True)
class AircraftState:
    """Aircraft state in SI units and radians; positions in the start's NED frame."""

    t_s: float
    p_ned_m: NDArray[np.float64]
    lat_rad: float
    lon_rad: float
    h_msl_m: float
    h_agl_m: float
    euler_rad: NDArray[np.float64]
    course_rad: float
    gamma_rad: float
    v_ned_mps: NDArray[np.float64]
    airspeed_mps: float
    calibrated_airspeed_mps: float
    alpha_rad: float
    beta_rad: float
    pqr_rps: NDArray[np.float64]
    load_factor: float
    surfaces: Surfaces
    gear_force_n: float
    weight_on_wheels: bool
    references: References
    bank_cmd_rad: float
    gamma_cmd_rad: float

    @property
    def on_ground(self) -> bool:
        """Ground contact: weight on wheels, gear load or height above ground <= 0."""
        return self.weight_on_wheels or self.gear_force_n != 0.0 or self.h_agl_m <= 0.0


@dataclass(frozen=True)
class Forces:
    """The forces on the aircraft in SI (what an energy model is identified from): the
    drag and lift (wind axes), the thrust along the air velocity (the propulsion force's
    body-x and body-z parts projected through alpha), the dynamic pressure, mass and wing
    area, and the throttle command."""

    drag_n: float
    lift_n: float
    thrust_n: float
    dynamic_pressure_pa: float
    mass_kg: float
    wing_area_m2: float
    alpha_rad: float
    throttle: float


SLUG_TO_KG = 14.593902937
SQFT_TO_M2 = FT_TO_M**2
PSF_TO_PA = LBF_TO_N / SQFT_TO_M2


# (integrator start, the actuator's input under TECS if not the pid, the command): what
# start() hands over
_TRIMMED = (
    (TRIM.aileron, None, CONTROL.aileron_cmd_norm),
    (TRIM.elevator, TECS.elevator_demand, CONTROL.elevator_cmd_norm),
    (TRIM.rudder, TECS_OPTIONAL.rudder_demand, CONTROL.rudder_cmd_norm),
    (TRIM.throttle, TECS_OPTIONAL.throttle_demand, CONTROL.throttle_cmd_norm),
)


class Aircraft:
    """A JSBSim executive flying ``profile.model`` with the inner-loop system.

    Parameters
    ----------
    profile
        Validated aircraft profile.
    dt_s
        JSBSim integration step.
    autopilot
        The inner loop, one of :data:`fdm_bridge.autopilot.AUTOPILOTS` (``"tecs"``,
        ``"classic"``); ``None``: the profile's ``[autopilot] kind``.

    Raises
    ------
    ProfileError
        An unknown autopilot.
    """

    def __init__(
        self, profile: AircraftProfile, dt_s: float = 1.0 / 120.0, autopilot: str | None = None
    ) -> None:
        chosen = profile.autopilot_settings.kind if autopilot is None else autopilot
        if chosen not in AUTOPILOTS:
            raise ProfileError(
                f"{profile.source}: autopilot: must be one of {', '.join(AUTOPILOTS)}, "
                f"got {chosen!r}"
            )
        self.profile = profile
        self.autopilot: str = chosen
        """The inner loop that flies (what the summary and the log record)."""
        self.dt_s = dt_s
        self._build = make_build(profile, dt_s, chosen)
        self._names = ALL_NAMES + (PISTON_ONLY if profile.trim.engine == "piston" else ())
        if chosen == "tecs":
            self._names += TECS_NAMES
        if profile.dispersion.thrust_factor != 1.0:
            self._names += (DISPERSION_FORCE_MAGNITUDE,)
        try:
            self._load()
            check_properties(self._fdm, self._names, f"{profile.source}: model {profile.model}")
        except BaseException:
            remove_build(self._build)
            raise
        self._finalizer = weakref.finalize(self, remove_build, self._build)
        self._ref: GeoReference | None = None
        self._north_per_rad = 0.0
        self._east_per_rad = 0.0
        self._started = False
        self.start_note: str | None = None
        """How the trimmed start differs from the one asked (``None``: it does not)."""

    # -- lifecycle ---------------------------------------------------------------------
    def close(self) -> None:
        """Release JSBSim and delete the build folder (also done at garbage collection)."""
        self._fdm = None
        self._finalizer()

    def __enter__(self) -> "Aircraft":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def _load(self) -> None:
        """A freshly loaded executive of the build, and handles on its properties."""
        self._fdm = load_fdm(self.profile, self._build, self.dt_s)
        manager = self._fdm.get_property_manager()
        self._node = {name: manager.get_node(name) for name in self._names}
        self._record_nodes = tuple(self._node[name] for _, name, _ in RECORD)
        refs = (REF.course_rad, REF.gamma_rad, REF.bank_rad, REF.airspeed_mps, REF.course_enable)
        self._ref_nodes = tuple(self._node[name] for name in refs)

    def _set(self, name: str, value: float) -> None:
        self._node[name].set_double_value(float(value))

    def _get(self, name: str) -> float:
        return self._node[name].get_double_value()

    def start(self, initial: InitialCondition, fallback: bool = True) -> AircraftState:
        """Place the aircraft, trim it and hand it to the inner loop.

        Every start but the first reloads the model: JSBSim keeps state (engine, FCS
        filters, the trim's starting point) across ``reset_to_initial_conditions``, and a
        closed loop amplifies it (up to kilometres after two minutes), so that a restarted
        aircraft would not repeat a fresh one. If JSBSim cannot trim the start asked, the
        starts of :func:`trim_fallbacks` are tried (each on a freshly loaded model) and
        :attr:`start_note` says which one flies (``fallback`` False: only the start
        asked is tried). References are set to the trimmed condition (course, gamma,
        bank, airspeed, course gain on); the loops' integrators start at the trimmed
        commands (under TECS less what its feed-forwards add there: every command is the
        trimmed one at t = 0). A piston engine's mixture is leaned for best power
        (:mod:`fdm_bridge.autopilot.engine`).

        Raises
        ------
        TrimError
            If JSBSim cannot trim the start asked nor any fallback (the message is the
            failure at the start asked).
        """
        failures: list[TrimError] = []
        for attempt in trim_fallbacks(initial) if fallback else [initial]:
            if self._started:
                self._load()
            self._started = True  # even a failed trim leaves state behind
            try:
                trim_start(self._fdm, self.profile, attempt)
            except TrimError as err:
                failures.append(err)
                continue
            check_dispersed(self._fdm, self.profile)
            break
        else:
            raise failures[0]
        self.start_note = None
        if failures:
            self.start_note = (
                f"JSBSim cannot trim {initial.describe()}; started at {attempt.describe()}"
            )
        self._ref = initial.ref
        r_n, r_e = radii_of_curvature_m(initial.ref.lat_rad)
        self._north_per_rad = r_n
        self._east_per_rad = r_e * math.cos(initial.ref.lat_rad)
        trimmed = {start: self._get(command) for start, _, command in _TRIMMED}
        for start, value in trimmed.items():
            self._set(start, value)
        if self.autopilot == "tecs":
            self._set(TECS_START.vt_fps, self._get(STATE.vt_fps))
            self._set(TECS_START.q_rad_sec, self._get(STATE.q_rad_sec))
            self._set(TECS_START.r_rad_sec, self._get(STATE.r_rad_sec))
        self.set_references(
            self._get(STATE.psi_gt_rad),
            self._get(STATE.gamma_rad),
            self._get(STATE.phi_rad),
            self._get(STATE.vt_fps) * FT_TO_M,
        )
        self._set(REF.enable, 1.0)
        # One pass with integration suspended (dt = 0: no time, no motion): the loops'
        # actuators take the trimmed commands as their first value, so that the rate
        # limits hold from the first step on (an actuator's first run is not rate limited).
        self._fdm.suspend_integration()
        try:
            self._fdm.run()
            if self.autopilot == "tecs":
                self._match_trim(trimmed)
        finally:
            self._fdm.resume_integration()
        return self.state()

    def _match_trim(self, trimmed: dict[str, float]) -> None:
        """Make each TECS command equal the trimmed one (a second zero-dt pass): the
        integrators start lower by what the feed-forwards (turn compensation, the climb
        table's throttle, the interconnect) add at the trimmed condition. The pass runs
        with JSBSim's trim flag up, so that the actuators take the corrected commands
        without rate limit, as on their first run."""
        manager = self._fdm.get_property_manager()
        for start, demand, _ in _TRIMMED:
            if demand is None or not manager.hasNode(demand):
                demand = start.removesuffix(INTEGRATOR_START)  # the pid is the input
            self._set(start, 2.0 * trimmed[start] - self._fdm[demand])
        self._fdm.set_trim_status(True)
        try:
            self._fdm.run()
        finally:
            self._fdm.set_trim_status(False)

    # -- the air ------------------------------------------------------------------------
    def start_turbulence(self, severity: int, wind_20ft_mps: float, seed: int) -> None:
        """Switch Milspec Dryden turbulence on (call after :meth:`start`).

        ``severity`` 1..7 (JSBSim: 3 light, 4 moderate, 6 severe) sets it above 2000 ft,
        ``wind_20ft_mps`` below 1000 ft (blended between; the altitude is above sea level);
        ``seed`` (1 .. 2**31 - 2) restarts the generator just before.
        """
        self._set(ENV.random_seed, seed)
        self._set(ENV.severity, severity)
        self._set(ENV.wind_20ft_fps, wind_20ft_mps / FT_TO_M)
        self._set(ENV.turb_type, 3.0)  # Milspec Dryden (Tustin: NaN on zero-dt passes)

    def start_gust(
        self,
        ramp_s: float,
        hold_s: float,
        decay_s: float,
        magnitude_mps: float,
        direction: tuple[float, float, float],
        frame: str,
    ) -> None:
        """Start a 1-cosine gust now: ``magnitude_mps`` along ``direction`` (normalised by
        JSBSim) in ``frame`` (:data:`nav.environment.GUST_FRAMES`), ramping up over ``ramp_s``,
        holding ``hold_s``, decaying over ``decay_s``. JSBSim runs one gust at a time."""
        for name, value in (
            (ENV.cosine_startup_sec, ramp_s),
            (ENV.cosine_steady_sec, hold_s),
            (ENV.cosine_end_sec, decay_s),
            (ENV.cosine_magnitude_fps, magnitude_mps / FT_TO_M),
            (ENV.cosine_frame, GUST_FRAME_CODES[frame]),
            (ENV.cosine_x, direction[0]),
            (ENV.cosine_y, direction[1]),
            (ENV.cosine_z, direction[2]),
            (ENV.cosine_start, 1.0),
        ):
            self._set(name, value)

    def set_altitude(self, h_msl_m: float) -> None:
        """Move the aircraft to this altitude, keeping everything else (velocity, attitude,
        the loops' state): the climb table's measurement flies its climbs and descents at
        one altitude this way (:mod:`fdm_bridge.climb_measure`)."""
        self._set(STATE.h_sl_ft, h_msl_m / FT_TO_M)

    # -- hot path ----------------------------------------------------------------------
    def set_references(
        self,
        course_rad: float,
        gamma_rad: float,
        bank_rad: float,
        airspeed_mps: float,
        course_gain_enabled: bool = True,
    ) -> None:
        """Write the inner-loop references (radians, true airspeed in m/s)."""
        course, gamma, bank, airspeed, course_gain = self._ref_nodes
        _SET(course, course_rad)
        _SET(gamma, gamma_rad)
        _SET(bank, bank_rad)
        _SET(airspeed, airspeed_mps)
        _SET(course_gain, 1.0 if course_gain_enabled else 0.0)

    def run(self, n_steps: int) -> None:
        """Advance JSBSim ``n_steps`` steps of ``dt_s``.

        The caller checks the state it reads next for non-finite values (the closed loop
        does at every guidance sample; :meth:`state` always returns what JSBSim holds).

        Raises
        ------
        FlightModelError
            If JSBSim stops or throws.
        """
        step = self._fdm.run
        try:
            for _ in range(n_steps):
                if not step():
                    raise FlightModelError(f"{self.profile.source}: JSBSim run() returned False")
        except jsbsim.BaseError as exc:
            message = " ".join(str(exc).split())
            raise FlightModelError(f"{self.profile.source}: JSBSim failed: {message}") from None

    def state_vector(self) -> tuple[float, float, float, float, float, float, float]:
        """``(n_m, e_m, d_m, bank, gamma, course, airspeed_mps)``, SI."""
        rec = self.raw_record()
        return tuple(rec[i] * _STATE_VECTOR_TO_SI[k] for k, i in enumerate(_STATE_VECTOR))  # type: ignore[return-value]

    def raw_record(self) -> list[float]:
        """Everything a flight records, as one flat list in :data:`RECORD_FIELDS` order, in
        JSBSim's units (times :data:`RECORD_TO_SI` is SI), then the position in the start's
        NED frame ``[north_m, east_m, down_m]`` in metres.

        Reads property handles only (under a microsecond): cheap enough for every guidance
        step; the conversion to SI is left to whoever keeps the numbers, for whole arrays.
        """
        rec = list(map(_GET, self._record_nodes))
        ref = self._ref
        lon = rec[_LON] - ref.lon_rad
        lon = (lon + math.pi) % (2.0 * math.pi) - math.pi
        rec += (
            (rec[_LAT] - ref.lat_rad) * self._north_per_rad,
            lon * self._east_per_rad,
            ref.h_m - rec[_H_MSL] * FT_TO_M,
        )
        return rec

    def forces(self) -> Forces:
        """The forces on the aircraft now, SI (:class:`Forces`)."""
        g = self._get
        alpha = g(STATE.alpha_rad)
        thrust = g(FORCES.prop_x_lbs) * math.cos(alpha) - g(FORCES.prop_z_lbs) * math.sin(alpha)
        return Forces(
            drag_n=g(FORCES.drag_lbs) * LBF_TO_N,
            lift_n=g(FORCES.lift_lbs) * LBF_TO_N,
            thrust_n=thrust * LBF_TO_N,
            dynamic_pressure_pa=g(STATE.qbar_psf) * PSF_TO_PA,
            mass_kg=g(FORCES.mass_slugs) * SLUG_TO_KG,
            wing_area_m2=g(FORCES.wing_area_sqft) * SQFT_TO_M2,
            alpha_rad=alpha,
            throttle=g(CONTROL.throttle_cmd_norm),
        )

    # -- full read-out -----------------------------------------------------------------
    def references(self) -> References:
        """The references the inner loop is currently flying."""
        g = self._get
        return References(
            course_rad=g(REF.course_rad),
            gamma_rad=g(REF.gamma_rad),
            bank_rad=g(REF.bank_rad),
            airspeed_mps=g(REF.airspeed_mps),
            course_gain_enabled=g(REF.course_enable) > 0.5,
        )

    def state(self) -> AircraftState:
        """Full state in SI units (slower than :meth:`state_vector`)."""
        if self._ref is None:
            raise FlightModelError(f"{self.profile.source}: state() called before start()")
        si = [v * s for v, s in zip(self.raw_record(), _RECORD_TO_SI, strict=True)]
        r = dict(zip(RECORD_FIELDS, si, strict=True))
        g = self._get
        return AircraftState(
            t_s=r["t_s"],
            p_ned_m=np.array([r["north_m"], r["east_m"], r["down_m"]]),
            lat_rad=r["lat_rad"],
            lon_rad=r["lon_rad"],
            h_msl_m=r["h_msl_m"],
            h_agl_m=r["h_agl_m"],
            euler_rad=np.array([r["phi_rad"], r["theta_rad"], r["psi_rad"]]),
            course_rad=r["course_rad"],
            gamma_rad=r["gamma_rad"],
            v_ned_mps=np.array([r["v_north_mps"], r["v_east_mps"], r["v_down_mps"]]),
            airspeed_mps=r["airspeed_mps"],
            calibrated_airspeed_mps=r["calibrated_airspeed_mps"],
            alpha_rad=r["alpha_rad"],
            beta_rad=r["beta_rad"],
            pqr_rps=np.array([r["p_rps"], r["q_rps"], r["r_rps"]]),
            load_factor=r["load_factor"],
            surfaces=Surfaces(r["aileron"], r["elevator"], r["rudder"], r["throttle"]),
            gear_force_n=r["gear_force_n"],
            weight_on_wheels=r["weight_on_wheels"] > 0.5,
            references=self.references(),
            bank_cmd_rad=g(LOOP.bank_cmd_rad),
            gamma_cmd_rad=g(LOOP.gamma_cmd_rad),
        )
