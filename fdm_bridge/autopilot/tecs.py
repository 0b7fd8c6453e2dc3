r"""The TECS inner loop (``autopilot = "tecs"``): total energy control, envelope
protection, damping on body rates, gains scheduled with dynamic pressure (the gains: the
profile's ``[autopilot]`` table, :class:`fdm_bridge.profile.Autopilot`; docs/autopilot.md).

Longitudinal: total energy control (Lambregts; the structure of the PX4 and ArduPilot
fixed-wing TECS), in specific energy rates normalised by the airspeed (rad):

* demands: the flight-path angle ``gamma_d = clip(gamma_ref, -max_descent, max_climb)``
  (the climb table's sustained limits at the current airspeed, bank and altitude, the
  climb less ``climb_margin``; the envelope's constants without a table), slewed; the
  airspeed reference slewed at ``a_max``; the acceleration ``Vdot_d = K_V (V_ref - V)``
  within ``+-a_max`` and within the energy left at the limits (at speed weight 1 the
  throttle alone accelerates: a speed step does not trade height);
* throttle on the **total** energy rate ``E_dot = gamma + Vdot / g``: PI on
  ``clip(gamma_d + Vdot_d / g, -max_descent, max_climb) - E_dot``, plus
  ``throttle_feed_forward`` times the throttle the climb table predicts for the demand
  (linear from idle at the sustained descent to ``max_throttle`` at the sustained climb);
* elevator on the energy **balance** rate ``B_dot = (2 - w) gamma - w Vdot / g``: PI on
  ``B_dot_d - B_dot`` (clipped to ``balance_limit``), the speed weight ``w``
  (``speed_weight``, 1: climb and speed alike) rising to 2 (the elevator holds the speed
  alone: **speed priority**) as the airspeed falls from ``underspeed_start`` to
  ``underspeed_full`` below its reference; pitch damping on the body rate q, washed out
  (a steady turn's q is not fought); the turn's extra lift as a feed-forward
  ``-K_turn (1 / cos(phi) - 1)``;
* protection: alpha above ``max_alpha - alpha_margin`` and n_z above ``max_load_factor -
  margin`` are taken off the balance demand beyond its clip, n_z below ``min_load_factor +
  margin`` is added to it (through the integrator: a limiter, steady at ``balance_limit /
  gain`` beyond its start), before the ``stall`` / ``upset`` statuses.

The airspeed and its rate are complementary filtered (as the PX4 and ArduPilot TECS speed
estimates are): the rate is the inertial acceleration along the air velocity (the
accelerometer and gravity, projected with alpha and beta, lagged ``ACCEL_FILTER_S``) plus
``(V - V_hat) / AIRSPEED_FILTER_S``, and ``V_hat`` the rate's integral. Below ``1 /
AIRSPEED_FILTER_S`` the true airspeed rules (a bias of the projection decays), above it
the aircraft's own acceleration: turbulence
moves the measured airspeed by metres per second within tenths of a second, which the
aircraft's mass does not follow; its derivative (4 m/s^2 RMS in light turbulence on the
c172p) fed to the elevator pitched the aircraft through -0.5 .. 3 g.

Lateral: the bank command slewed at ``max_roll_rate``; PI on the bank error with
roll-rate damping; rudder: PI on the sideslip, an aileron-to-rudder interconnect and a
yaw damper (the washed-out body yaw rate r).

Schedule: for a ``surfaces`` FCS the loops' gains scale with ``f = sqrt(qbar_ref / qbar)``
(a surface's authority over the roll rate and the flight-path angle grows with the
airspeed) and the turn compensation with ``f**2`` (the elevator for a given extra load
falls with the dynamic pressure); ``qbar_ref`` is the one of ``[autopilot]
reference_airspeed``. A ``fbw`` stick asks a pitch rate (blended with g) and a roll rate
of the aircraft's own FCS, whose response does not change with the airspeed: nothing is
scheduled. The schedule, the climb limits and the feed-forward gain run in a slow channel
(``SCHEDULE_HZ``).

JSBSim's filters start from a zero input: the washouts and the derivative take the
change since the trimmed start (``dnf/start/*``, written by
:meth:`fdm_bridge.Aircraft.start`). Sign conventions as in :mod:`fdm_bridge.autopilot`:
+elevator pitches nose down.
"""

import math

from fdm_bridge.autopilot.components import (
    actuator,
    clamp,
    function,
    integrator,
    lag,
    operand,
    pid,
    positive_part,
    prop,
    slew,
    table,
    v,
    washout,
)
from fdm_bridge.profile import AircraftProfile
from fdm_bridge.properties import (
    CONTROL,
    INTEGRATOR_START,
    LOOP,
    REF,
    STATE,
    TECS,
    TECS_OPTIONAL,
    TECS_START,
    TRIM,
)

FPS_TO_MPS = 0.3048
G0_MPS2 = 9.80665
G0_FPS2 = G0_MPS2 / FPS_TO_MPS  # JSBSim's standard gravity: Nx, Nz are specific force / g0
KT_TO_MPS = 1852.0 / 3600.0
PA_PER_PSF = 47.880259
RHO0_KGPM3 = 1.225
MIN_COS_BANK = 0.3
AIRSPEED_FILTER_S = 4.0  # time constant of the airspeed rate's complementary filter
ACCEL_FILTER_S = 0.25  # lag of its acceleration (a direct path to the elevator at 15 Hz)
SCHEDULE_HZ = 5.0
SCHEDULE_LIMITS = (0.5, 2.0)  # clip of f = sqrt(qbar_ref / qbar)
MIN_ENERGY_RANGE_RAD = math.radians(1.0)  # floor of (climb + descent) in the feed-forward
IDLE_THROTTLE = 1e-6

DECLARED = (TECS_START.vt_fps, TECS_START.q_rad_sec, TECS_START.r_rad_sec)
"""Properties the TECS system declares (the starts its filters subtract)."""

_SCHED = "dnf/sched/"
_ALONG = "dnf/tecs/accel-along-fps2"  # the inertial acceleration along the air velocity
GAMMA_SLEW = f"{_SCHED}gamma-slew-rps"  # the gamma command's slew at this airspeed


def _pid_name(surface: str) -> str:
    return getattr(TRIM, surface).removesuffix(INTEGRATOR_START)


def _schedule(profile: AircraftProfile) -> tuple[str, dict[str, str | float]]:
    """The slow channel's components and the scheduled gains (property names, or
    literals where nothing is scheduled)."""
    ap = profile.autopilot_settings
    qbar_ref_psf = 0.5 * RHO0_KGPM3 * ap.reference_airspeed_mps**2
    qbar_ref_psf /= PA_PER_PSF
    lo, hi = SCHEDULE_LIMITS
    factor = f"{_SCHED}speed-factor"
    parts = [
        function(
            factor,
            f"<pow><quotient>{v(qbar_ref_psf)}<max>{prop(STATE.qbar_psf)}"
            f"{v(0.01 * qbar_ref_psf)}</max></quotient>{v(0.5)}</pow>",
            clip=(lo, hi),
        )
    ]
    # the gamma command's slew: gamma_ref_rate, at most g * gamma_slew_load_factor / V
    parts.append(
        function(
            GAMMA_SLEW,
            f"<min>{v(profile.actuators.gamma_ref_rate_rps)}<quotient>"
            f"{v(G0_MPS2 * ap.gamma_slew_load_factor)}<max><product>{v(FPS_TO_MPS)}"
            f"{prop(STATE.vt_fps)}</product>{v(1.0)}</max></quotient></min>",
        )
    )
    surfaces = profile.fcs_kind == "surfaces"
    # gain name -> (value at the reference, power of the factor)
    wanted = {
        "bank-kp": (ap.bank_kp, 1 if surfaces else 0),
        "bank-ki": (ap.bank_ki, 1 if surfaces else 0),
        "roll-kd": (-ap.roll_rate_kd, 1 if surfaces else 0),
        "balance-kp": (ap.balance_kp, 1 if surfaces else 0),
        "balance-ki": (ap.balance_ki, 1 if surfaces else 0),
        "pitch-kd": (ap.pitch_rate_kd, 1 if surfaces else 0),
        "turn-compensation": (-ap.turn_compensation, 2 if surfaces else 0),
        "sideslip-kp": (ap.sideslip_kp, 1 if surfaces else 0),
        "sideslip-ki": (ap.sideslip_ki, 1 if surfaces else 0),
        "yaw-kd": (ap.yaw_rate_kd, 1 if surfaces else 0),
    }
    gains: dict[str, str | float] = {}
    for name, (value, power) in wanted.items():
        if power == 0 or value == 0.0:
            gains[name] = value
            continue
        gains[name] = f"{_SCHED}{name}"
        scale = prop(factor) if power == 1 else f"<pow>{prop(factor)}{v(float(power))}</pow>"
        parts.append(function(gains[name], f"<product>{v(value)}{scale}</product>"))
    return "".join(parts), gains


def _climb_limits(profile: AircraftProfile) -> tuple[str, str]:
    """The slow channel's climb limits: components writing ``TECS.max_climb_rad`` (the
    table's climb less the margin) and ``TECS.max_descent_rad`` (both positive; the
    envelope's constants without a table), and the throttle feed-forward gain's property
    (``""`` without a table or a feed-forward)."""
    env, ap = profile.envelope, profile.autopilot_settings
    data = profile.climb_table
    if data is None:
        constant_climb = env.max_climb_gamma_rad - ap.climb_margin_rad
        parts = function(TECS.max_climb_rad, v(constant_climb))
        parts += function(TECS.max_descent_rad, v(env.max_descent_gamma_rad))
        return parts, ""
    bank = f"{_SCHED}bank-abs-rad"
    rows = (STATE.vc_kts, [s / KT_TO_MPS for s in data.calibrated_airspeed_mps])
    columns = (bank, list(data.bank_rad))
    layers = (STATE.h_sl_ft, [h / FPS_TO_MPS for h in data.altitude_m])

    def lookup(grid) -> str:
        if len(data.altitude_m) == 1:
            return table(rows, columns, None, [list(r) for r in grid[0]])
        return table(rows, columns, layers, [[list(r) for r in layer] for layer in grid])

    climb, descent = f"{_SCHED}climb-rad", TECS.max_descent_rad
    gain = f"{_SCHED}throttle-per-energy" if ap.throttle_feed_forward else ""
    parts = [
        function(
            bank,
            f"<max><abs>{prop(STATE.phi_rad)}</abs><abs>{prop(LOOP.bank_cmd_rad)}</abs></max>",
        ),
        function(climb, lookup(data.max_climb_rad)),
        function(descent, lookup(data.max_descent_rad)),
        function(
            TECS.max_climb_rad,
            f"<difference>{prop(climb)}{v(ap.climb_margin_rad)}</difference>",
        ),
    ]
    if gain:
        parts.append(
            function(
                gain,
                f"<quotient>{v(ap.throttle_feed_forward * data.max_throttle)}<max><sum>"
                f"{prop(climb)}{prop(descent)}</sum>{v(MIN_ENERGY_RANGE_RAD)}</max></quotient>",
            )
        )
    return "".join(parts), gain


def _lateral(profile: AircraftProfile, k: dict[str, str | float]) -> str:
    """Bank command (slewed), aileron, rudder (sideslip, yaw damper, interconnect)."""
    g, env, act, ap = profile.gains, profile.envelope, profile.actuators, profile.autopilot_settings
    course_diff = f"<difference>{prop(REF.course_rad)}{prop(STATE.psi_gt_rad)}</difference>"
    course_err = f"<atan2><sin>{course_diff}</sin><cos>{course_diff}</cos></atan2>"
    aileron, rudder = _pid_name("aileron"), _pid_name("rudder")
    parts = [
        function(
            "dnf/lat/bank-clipped-rad",
            # ifthen evaluates one branch: no trigonometry while the course gain is off
            f"<sum>{prop(REF.bank_rad)}<ifthen>{prop(REF.course_enable)}<product>"
            f"{v(g.course_to_bank)}{course_err}</product>{v(0.0)}</ifthen></sum>",
            clip=(-env.max_bank_rad, env.max_bank_rad),
        ),
        slew(LOOP.bank_cmd_rad, "dnf/lat/bank-clipped-rad", ap.max_roll_rate_rps),
        function(
            "dnf/aileron/error",
            f"<difference>{prop(LOOP.bank_cmd_rad)}{prop(STATE.phi_rad)}</difference>",
        ),
        pid(
            aileron,
            "dnf/aileron/error",
            k["bank-kp"],
            k["bank-ki"],
            k["roll-kd"],
            STATE.p_rad_sec,
            "dnf/aileron/command/saturated",
        ),
        actuator(
            "dnf/aileron/command",
            aileron,
            act.aileron_rate_per_s,
            (-1.0, 1.0),
            CONTROL.aileron_cmd_norm,
        ),
    ]
    yaw_damper = ""
    if ap.yaw_rate_kd:
        yaw_damper = "dnf/rudder/yaw-rate-washout"
        parts += [
            function(
                "dnf/rudder/yaw-rate-change",
                f"<difference>{prop(STATE.r_rad_sec)}{prop(TECS_START.r_rad_sec)}</difference>",
            ),
            washout(yaw_damper, "dnf/rudder/yaw-rate-change", 1.0 / ap.yaw_washout_s),
        ]
    parts += [
        pid(
            rudder,
            f"-{STATE.beta_rad}",
            k["sideslip-kp"],
            k["sideslip-ki"],
            k["yaw-kd"] if yaw_damper else 0.0,
            yaw_damper,
            "dnf/rudder/command/saturated",
        ),
    ]
    rudder_demand = rudder  # the pid alone, unless the interconnect adds to it
    if ap.aileron_to_rudder:
        rudder_demand = TECS_OPTIONAL.rudder_demand
        parts.append(
            function(
                TECS_OPTIONAL.rudder_demand,
                f"<sum>{prop(rudder)}<product>{v(ap.aileron_to_rudder)}"
                f"{prop(CONTROL.aileron_cmd_norm)}</product></sum>",
            )
        )
    parts += [
        actuator(
            "dnf/rudder/command",
            rudder_demand,
            act.rudder_rate_per_s,
            (-1.0, 1.0),
            CONTROL.rudder_cmd_norm,
        ),
    ]
    return "".join(parts)


def _airspeed_estimate() -> list[str]:
    """The second-order complementary filter of the airspeed: ``TECS.vdot_fps2`` (the
    rate), ``TECS.airspeed_change_fps`` (the estimate less the trimmed start's airspeed) and
    ``TECS.accel_bias_fps2`` (its integral term: the estimate meets the airspeed in the
    steady state whatever the bias of the projected acceleration)."""
    theta, phi = prop(STATE.theta_rad), prop(STATE.phi_rad)
    alpha, beta = prop(STATE.alpha_rad), prop(STATE.beta_rad)
    g0, g = v(G0_FPS2), prop(STATE.gravity_fps2)
    # inertial acceleration in body axes: the specific force plus gravity
    a_x = (
        f"<difference><product>{g0}{prop(STATE.nx_g)}</product>"
        f"<product>{g}<sin>{theta}</sin></product></difference>"
    )
    a_y = (
        f"<sum><product>{g0}{prop(STATE.ny_g)}</product>"
        f"<product>{g}<sin>{phi}</sin><cos>{theta}</cos></product></sum>"
    )
    a_z = (
        f"<difference><product>{g}<cos>{phi}</cos><cos>{theta}</cos></product>"
        f"<product>{g0}{prop(STATE.nz_g)}</product></difference>"
    )
    # along the air velocity (cos a cos b, sin b, sin a cos b)
    along = (
        f"<sum><product>{a_x}<cos>{alpha}</cos><cos>{beta}</cos></product>"
        f"<product>{a_y}<sin>{beta}</sin></product>"
        f"<product>{a_z}<sin>{alpha}</sin><cos>{beta}</cos></product></sum>"
    )
    k = 1.0 / AIRSPEED_FILTER_S
    error = "dnf/tecs/airspeed-estimate-error-fps"
    return [
        # reads the estimate's last value: the filter's loop closes across one step
        function(
            error,
            f"<difference><difference>{prop(STATE.vt_fps)}{prop(TECS_START.vt_fps)}"
            f"</difference>{prop(TECS.airspeed_change_fps)}</difference>",
        ),
        function(f"{_ALONG}-raw", along),
        lag(_ALONG, f"{_ALONG}-raw", 1.0 / ACCEL_FILTER_S),
        function(
            TECS.vdot_fps2, f"<sum>{prop(_ALONG)}<product>{v(k)}{prop(error)}</product></sum>"
        ),
        integrator(TECS.airspeed_change_fps, TECS.vdot_fps2, 1.0),
    ]


def _longitudinal(profile: AircraftProfile, k: dict[str, str | float], ff_gain: str) -> str:
    """Demands, throttle on the total energy rate, elevator on the balance, protection."""
    env, act, ap = profile.envelope, profile.actuators, profile.autopilot_settings
    climb, descent = TECS.max_climb_rad, TECS.max_descent_rad
    # the complementary-filtered true airspeed
    mps = (
        f"<product>{v(FPS_TO_MPS)}<sum>{prop(TECS_START.vt_fps)}"
        f"{prop(TECS.airspeed_change_fps)}</sum></product>"
    )
    airspeed_error = prop(TECS.airspeed_error_mps)
    vdot_g = f"<product>{v(FPS_TO_MPS / G0_MPS2)}{prop(TECS.vdot_fps2)}</product>"
    gamma_d = prop(LOOP.gamma_cmd_rad)
    # total energy rate demand, inside what the aircraft sustains here
    energy_demand = clamp(
        f"<sum>{gamma_d}{prop(TECS.vdot_demand_g)}</sum>",
        f"<product>{v(-1.0)}{prop(descent)}</product>",
        prop(climb),
    )
    # linear between idle (the sustained descent) and the sustained climb
    throttle_ff = f"<product>{prop(ff_gain)}<sum>{energy_demand}{prop(descent)}</sum></product>"
    # speed weight: from speed_weight to 2 between the underspeed thresholds (a table
    # lookup: one node, clamped at its ends; the expression cost 0.2 us a step)
    weight = (
        f"<table><independentVar>{TECS.airspeed_error_mps}</independentVar><tableData>\n"
        f"{ap.underspeed_start_mps!r} {ap.speed_weight!r}\n{ap.underspeed_full_mps!r} 2.0\n"
        f"</tableData></table>"
    )
    w = prop(TECS.speed_weight)
    alpha_p = env.max_alpha_rad - ap.alpha_margin_rad
    n_hi = env.max_load_factor - ap.load_factor_margin
    n_lo = env.min_load_factor + ap.load_factor_margin
    nz = prop(STATE.nz_g)
    # what is taken off the balance demand: alpha and n_z above their limits (pitch down),
    # less n_z below its lower limit (pitch up: a push beyond it is taken back)
    protection = (
        f"<sum><product>{v(ap.alpha_gain)}"
        f"{positive_part(f'<difference>{prop(STATE.alpha_rad)}{v(alpha_p)}</difference>')}"
        f"</product><product>{v(ap.load_factor_gain)}<difference>"
        f"{positive_part(f'<difference>{nz}{v(n_hi)}</difference>')}"
        f"{positive_part(f'<difference>{v(n_lo)}{nz}</difference>')}</difference></product></sum>"
    )
    balance = (
        f"<difference><product><difference>{v(2.0)}{w}</difference>"
        f"<difference>{gamma_d}{prop(STATE.gamma_rad)}</difference></product>"
        f"<product>{w}<difference>{prop(TECS.vdot_demand_g)}{vdot_g}</difference></product>"
        f"</difference>"
    )
    limit = ap.balance_limit_rad
    cos_bank = f"<max><cos>{prop(STATE.phi_rad)}</cos>{v(MIN_COS_BANK)}</max>"
    turn = f"<difference><quotient>{v(1.0)}{cos_bank}</quotient>{v(1.0)}</difference>"
    turn_ff = f"<product>{operand(k['turn-compensation'])}{turn}</product>"
    throttle, elevator = _pid_name("throttle"), _pid_name("elevator")
    a_max_g = ap.max_acceleration_mps2 / G0_MPS2

    def accel_room(limit: str, op: str) -> str:
        """The acceleration (in g) the energy left at the climb (``op`` difference) or
        descent (``op`` sum) limit allows, ``(2 - w) max(limit -+ gamma_d, 0) + (w - 1)
        a_max``, capped at ``a_max``: at speed weight 1 the throttle alone accelerates (the
        elevator does not trade height for a speed step), with speed priority the elevator
        does."""
        close = op.replace("<", "</")
        room = positive_part(f"{op}{limit}{gamma_d}{close}")
        blended = (
            f"<sum><product><difference>{v(2.0)}{w}</difference>{room}</product>"
            f"<product><difference>{w}{v(1.0)}</difference>{v(a_max_g)}</product></sum>"
        )
        return f"<min>{blended}{v(a_max_g)}</min>"

    return "".join(
        [
            function("dnf/lon/gamma-clipped-rad", prop(REF.gamma_rad), clip=(f"-{descent}", climb)),
            slew(LOOP.gamma_cmd_rad, "dnf/lon/gamma-clipped-rad", GAMMA_SLEW),
            slew(TECS.airspeed_ref_mps, REF.airspeed_mps, ap.max_acceleration_mps2),
            *_airspeed_estimate(),
            function(
                TECS.airspeed_error_mps,
                f"<difference>{prop(TECS.airspeed_ref_mps)}{mps}</difference>",
            ),
            function(TECS.speed_weight, weight),
            function(
                TECS.vdot_demand_g,
                clamp(
                    f"<product>{v(ap.speed_gain_per_s / G0_MPS2)}{airspeed_error}</product>",
                    f"<product>{v(-1.0)}{accel_room(prop(descent), '<sum>')}</product>",
                    accel_room(prop(climb), "<difference>"),
                ),
            ),
            # throttle on the total energy rate
            function(
                TECS.energy_rate_error,
                f"<difference>{energy_demand}<sum>{prop(STATE.gamma_rad)}{vdot_g}</sum>"
                f"</difference>",
            ),
            pid(
                throttle,
                TECS.energy_rate_error,
                ap.energy_kp,
                ap.energy_ki,
                trigger="dnf/throttle/command/saturated",
            ),
            *(
                [
                    function(
                        TECS_OPTIONAL.throttle_demand, f"<sum>{prop(throttle)}{throttle_ff}</sum>"
                    )
                ]
                if ff_gain
                else []
            ),
            # idle a hair above 0: JSBSim flags a saturated actuator only at non-zero limits
            actuator(
                "dnf/throttle/command",
                TECS_OPTIONAL.throttle_demand if ff_gain else throttle,
                act.throttle_rate_per_s,
                (IDLE_THROTTLE, act.max_throttle),
                CONTROL.throttle_cmd_norm,
            ),
            # elevator on the energy balance rate, protections beyond its clip
            function(
                "dnf/tecs/pitch-rate-change",
                f"<difference>{prop(STATE.q_rad_sec)}{prop(TECS_START.q_rad_sec)}</difference>",
            ),
            washout(
                "dnf/tecs/pitch-rate-washout",
                "dnf/tecs/pitch-rate-change",
                1.0 / ap.pitch_washout_s,
            ),
            function(
                TECS.balance_error,
                f"<difference>{clamp(balance, v(-limit), v(limit))}{protection}</difference>",
            ),
            pid(
                elevator,
                f"-{TECS.balance_error}",
                k["balance-kp"],
                k["balance-ki"],
                k["pitch-kd"],
                "dnf/tecs/pitch-rate-washout",
                "dnf/elevator/command/saturated",
            ),
            function(TECS.elevator_demand, f"<sum>{prop(elevator)}{turn_ff}</sum>"),
            actuator(
                "dnf/elevator/command",
                TECS.elevator_demand,
                act.elevator_rate_per_s,
                (-1.0, 1.0),
                CONTROL.elevator_cmd_norm,
            ),
        ]
    )


def channels(profile: AircraftProfile, execute: str, enable: str, rate: int, dt_s: float) -> str:
    """The schedule, lateral and longitudinal ``<channel>`` elements (``execute``: the fast
    channels' ``execute``/``execrate`` attributes; the schedule runs at ``SCHEDULE_HZ``)."""
    sched, k = _schedule(profile)
    limits, ff_gain = _climb_limits(profile)
    slow = max(rate, round(1.0 / (dt_s * SCHEDULE_HZ)))
    on_slow = f'execute="{enable}" execrate="{slow}"'
    return (
        f'<channel name="dnf-schedule" {on_slow}>{sched}{limits}</channel>'
        f'<channel name="dnf-lateral" {execute}>{_lateral(profile, k)}</channel>'
        f'<channel name="dnf-longitudinal" {execute}>'
        f"{_longitudinal(profile, k, ff_gain)}</channel>"
    )
