"""An aircraft profile as frozen dataclasses: :class:`AircraftProfile` and its tables
(angles in radians), the defaults of the ``[autopilot]`` table, the capture's flight-path
tolerance.

Read from a file by :mod:`fdm_bridge.profile`; the bundled files: :mod:`fdm_bridge.bundled`.
"""

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from fdm_bridge.climb_table import ClimbTable

FCS_KINDS = ("surfaces", "fbw")
ENGINE_KINDS = ("piston", "turbine")
AUTOPILOT_KINDS = ("tecs", "classic")
"""The inner loops (:mod:`fdm_bridge.autopilot`): ``[autopilot] kind`` picks the default."""


@dataclass(frozen=True)
class TrimPoint:
    """Where the aircraft is trimmed before the inner loop takes over."""

    altitude_m: float
    calibrated_airspeed_kts: float
    gear_down: bool
    engine: str


@dataclass(frozen=True)
class Envelope:
    """Closed-loop limits; also the clip limits of the inner loop's references."""

    min_airspeed_mps: float
    max_airspeed_mps: float
    cruise_airspeed_mps: float
    max_bank_rad: float
    max_climb_gamma_rad: float
    max_descent_gamma_rad: float
    max_turn_rate_rps: float
    max_alpha_rad: float
    max_load_factor: float
    min_load_factor: float
    upset_bank_rad: float
    turn_efficiency: float = 1.0  # heading rate / (g tan(bank) / V) in a steady turn


@dataclass(frozen=True)
class Gains:
    """Inner-loop gains (surface commands are normalised to [-1, 1])."""

    course_to_bank: float
    bank_kp: float
    bank_ki: float
    roll_rate_kd: float
    gamma_kp: float
    gamma_ki: float
    pitch_rate_kd: float
    turn_compensation: float
    airspeed_kp: float
    airspeed_ki: float
    sideslip_kp: float
    sideslip_ki: float


@dataclass(frozen=True)
class Actuators:
    """Rate limits of the loop's commands (normalised units per second), throttle cap and
    slew limits of the flight-path-angle reference (a climb step otherwise pulls several g)
    and of the airspeed reference,
    and the rate the inner loop runs at inside JSBSim (a divisor of the simulation rate)."""

    aileron_rate_per_s: float
    elevator_rate_per_s: float
    rudder_rate_per_s: float
    throttle_rate_per_s: float
    max_throttle: float
    gamma_ref_rate_rps: float
    airspeed_ref_rate_mps2: float
    loop_rate_hz: float


@dataclass(frozen=True)
class Capture:
    """When a flight counts as at the target: the first entry into a sphere of ``radius``
    (workspace units) is ``arrived`` with heading and flight-path-angle errors inside the
    tolerances, ``captured`` otherwise. A scenario's ``[flight]`` values override these.
    ``gamma_tolerance_rad`` ``None`` takes the envelope's: the smaller of the sustained
    climb and descent (a flight-path angle the aircraft holds is no misalignment)."""

    radius: float = 5.0
    heading_tolerance_rad: float = math.radians(15.0)
    gamma_tolerance_rad: float | None = None


@dataclass(frozen=True)
class SafetyDefaults:
    """The optional ``[safety]`` table: the runtime safety layer's defaults for this aircraft
    (docs/safety.md), what a scenario's ``[control] safety_margin`` and
    ``safety_turn_lag_s`` override: ``margin_m`` (m; ``None``: 2 workspace units) above the
    tracking bound measured on the reduced rung and JSBSim, ``turn_lag_s`` the aircraft's
    lag behind a commanded turn."""

    margin_m: float | None = None
    turn_lag_s: float = 2.5


@dataclass(frozen=True)
class Autopilot:
    """The ``[autopilot]`` table: which inner loop flies by default, and the gains of the
    TECS loop (:mod:`fdm_bridge.autopilot.tecs`; its bank loop and sideslip loop take the
    ``[gains]`` of the classic one). Every key is optional; a missing gain takes the
    default of :func:`default_autopilot` (derived from ``[gains]``), a missing ``kind`` is
    ``"classic"``.

    Attributes
    ----------
    kind
        ``"tecs"`` or ``"classic"``: what flies when the scenario does not say.
    loop_rate_hz
        The rate the TECS channels run at inside JSBSim (a divisor of the simulation rate;
        default: ``[actuators] loop_rate_hz``).
    reference_airspeed_mps
        The calibrated airspeed the gains below are stated at (the schedule scales them
        from there).
    max_roll_rate_rps
        Slew limit of the bank command (the roll rate asked of the bank loop).
    bank_kp, bank_ki, roll_rate_kd
        Aileron per rad of bank error (and per rad s), per rad/s of roll rate.
    sideslip_kp, sideslip_ki
        Rudder per rad of sideslip (and per rad s).
    speed_gain_per_s
        The acceleration demanded per m/s of true-airspeed error (1/s):
        ``dV/dt_demand = speed_gain * (V_ref - V)``.
    max_acceleration_mps2
        Limit of the acceleration demand.
    energy_kp, energy_ki
        Throttle per rad (and per rad s) of total specific energy rate error
        ``(gamma + dV/dt / g)_demand - (gamma + dV/dt / g)``.
    throttle_feed_forward
        The fraction of the climb table's throttle slope fed forward (the throttle from
        idle at the sustained descent to ``max_throttle`` at the sustained climb, linear in
        the demanded energy rate; a piston engine's thrust is not linear in the throttle,
        so less than 1 there); 0: none.
    balance_kp, balance_ki
        Elevator per rad (and per rad s) of energy balance rate error (at the reference
        dynamic pressure: scheduled).
    pitch_rate_kd, pitch_washout_s
        Elevator per rad/s of the body pitch rate q, washed out with this time constant (a
        steady turn's q is not fought).
    turn_compensation
        Elevator per unit of (1 / cos(bank) - 1) at the reference dynamic pressure.
    yaw_rate_kd, yaw_washout_s
        Yaw damper: rudder per rad/s of the washed-out body yaw rate r.
    aileron_to_rudder
        Rudder per unit of aileron command (adverse-yaw compensation).
    speed_weight
        The energy balance's weight on speed, 0..2 (1: climb and speed alike; 2: the
        elevator holds the speed alone).
    underspeed_start_mps, underspeed_full_mps
        Speed priority: the weight grows from ``speed_weight`` to 2 as the airspeed falls
        from ``underspeed_start`` to ``underspeed_full`` below the reference.
    alpha_margin_rad, alpha_gain
        Alpha protection: above ``max_alpha - alpha_margin`` the excess (times
        ``alpha_gain``) is taken off the energy balance demand.
    load_factor_margin, load_factor_gain
        Load-factor protection: n_z beyond ``[min_load_factor + margin, max_load_factor -
        margin]``, per g.
    balance_limit_rad
        Clip of the energy balance error (the protections act beyond it): bounds what a
        large error asks of the elevator (a jet's drag due to lift otherwise couples a
        hard push or pull back into the speed error).
    climb_margin_rad
        The flight-path angle is clipped to the climb table's sustained climb less this
        (so that the throttle keeps some authority), and to its descent.
    gamma_slew_load_factor
        The flight-path command slews at most at ``g * this / V`` (and at ``[actuators]
        gamma_ref_rate``): the rate this many g of extra load turn the path at the current
        airspeed (5 deg/s is 0.5 g on the c172p at 55 m/s, 2.3 g on the f16 at 260 m/s).
    """

    kind: str
    loop_rate_hz: float
    reference_airspeed_mps: float
    max_roll_rate_rps: float
    bank_kp: float
    bank_ki: float
    roll_rate_kd: float
    sideslip_kp: float
    sideslip_ki: float
    speed_gain_per_s: float
    max_acceleration_mps2: float
    energy_kp: float
    energy_ki: float
    throttle_feed_forward: float
    balance_kp: float
    balance_ki: float
    pitch_rate_kd: float
    pitch_washout_s: float
    turn_compensation: float
    yaw_rate_kd: float
    yaw_washout_s: float
    aileron_to_rudder: float
    speed_weight: float
    underspeed_start_mps: float
    underspeed_full_mps: float
    alpha_margin_rad: float
    alpha_gain: float
    load_factor_margin: float
    load_factor_gain: float
    climb_margin_rad: float
    balance_limit_rad: float
    gamma_slew_load_factor: float


SHARED_GAINS = (
    "bank_kp",
    "bank_ki",
    "roll_rate_kd",
    "sideslip_kp",
    "sideslip_ki",
    "pitch_rate_kd",
    "turn_compensation",
)
"""The TECS gains that default to the classic loop's ``[gains]`` of the same name (the bank
and sideslip loops, the pitch damping, the turn compensation)."""


def default_autopilot(gains: Gains, trim: TrimPoint, actuators: Actuators) -> Autopilot:
    """The ``[autopilot]`` of a profile that has none (or the keys it leaves out): the
    classic loop by default; TECS gains from the classic ``[gains]`` (:data:`SHARED_GAINS`
    as they are; the balance error of a pure climb step is twice the flight-path-angle
    error, hence half the gamma gains), stated at the trim airspeed."""
    return Autopilot(
        kind="classic",
        loop_rate_hz=actuators.loop_rate_hz,
        reference_airspeed_mps=trim.calibrated_airspeed_kts * 1852.0 / 3600.0,
        max_roll_rate_rps=math.radians(20.0),
        speed_gain_per_s=0.2,
        max_acceleration_mps2=1.0,
        energy_kp=1.0,
        energy_ki=0.3,
        throttle_feed_forward=1.0,
        balance_kp=gains.gamma_kp / 2.0,
        balance_ki=gains.gamma_ki / 2.0,
        pitch_washout_s=1.0,
        yaw_rate_kd=0.0,
        yaw_washout_s=1.0,
        aileron_to_rudder=0.0,
        speed_weight=1.0,
        underspeed_start_mps=1.0,
        underspeed_full_mps=4.0,
        alpha_margin_rad=math.radians(3.0),
        alpha_gain=4.0,
        load_factor_margin=0.5,
        load_factor_gain=0.2,
        climb_margin_rad=math.radians(0.5),
        balance_limit_rad=math.radians(10.0),
        gamma_slew_load_factor=1.0,
        **{name: getattr(gains, name) for name in SHARED_GAINS},
    )


@dataclass(frozen=True)
class Dispersion:
    """How this aircraft departs from the JSBSim model's nominal one (the optional
    ``[dispersion]`` table; every key sweeps in a batch as ``aircraft.dispersion.KEY``).

    ``mass_factor``: the gross weight at the start over the model's (a point mass at the
    centre of gravity: the inertia stays the nominal one); ``cg_shift_m``: the centre of
    gravity moved along the body's x axis, positive aft (JSBSim's structural frame: the
    empty aircraft's centre of gravity moves by what makes the whole aircraft's move so
    far); ``thrust_factor``: every engine's thrust times this factor (the difference as an
    external force along the body's x axis through the centre of gravity, one JSBSim step
    behind the engine). Applied by :mod:`fdm_bridge.dispersion` when the model is built."""

    mass_factor: float = 1.0
    cg_shift_m: float = 0.0
    thrust_factor: float = 1.0

    @property
    def nominal(self) -> bool:
        """The model as JSBSim ships it."""
        return self == Dispersion()


@dataclass(frozen=True)
class AircraftProfile:
    """Everything ``fdm_bridge`` needs to fly one JSBSim model."""

    name: str
    model: str
    fcs_kind: str
    metres_per_unit: float
    trim: TrimPoint
    envelope: Envelope
    gains: Gains
    actuators: Actuators
    source: Path
    capture: Capture = Capture()
    safety: SafetyDefaults = SafetyDefaults()
    text: str = ""
    """The profile file's TOML text (with any overrides applied): what a log stores."""
    autopilot: Autopilot | None = None
    """The ``[autopilot]`` table (``None``: :func:`default_autopilot`, see
    :attr:`autopilot_settings`)."""
    climb_table: ClimbTable | None = None
    """The measured sustained climb and descent (``None``: the profile has none; the
    envelope's constant ``max_climb_gamma`` / ``max_descent_gamma`` apply)."""
    dispersion: Dispersion = Dispersion()
    """Mass, centre of gravity and thrust departing from the model's (the ``[dispersion]``
    table; the climb table, the envelope and the identified rungs stay the nominal ones)."""

    @property
    def autopilot_settings(self) -> Autopilot:
        """The ``[autopilot]`` table, or its defaults."""
        return self.autopilot or default_autopilot(self.gains, self.trim, self.actuators)

    def with_overrides(self, overrides: dict[str, Any], where: str = "") -> "AircraftProfile":
        """A copy with keys replaced, e.g. ``{"gains.bank_kp": 1.2, "metres_per_unit": 50}``
        (``TABLE.KEY`` or a top-level ``KEY``); re-validated like a file.

        Raises
        ------
        fdm_bridge.errors.ProfileError
            A key the profile does not have, or a value out of range (``where``, e.g. the
            batch file's sweep field, prefixes the message).
        """
        from fdm_bridge.profile import with_overrides  # the file's reader imports this module

        return with_overrides(self, overrides, where)


def gamma_tolerance(profile: AircraftProfile) -> float:
    """The flight-path-angle tolerance of ``arrived``: the ``[capture]`` table's, else the
    smaller of the envelope's sustained climb and descent."""
    if profile.capture.gamma_tolerance_rad is not None:
        return profile.capture.gamma_tolerance_rad
    env = profile.envelope
    return min(env.max_climb_gamma_rad, env.max_descent_gamma_rad)
