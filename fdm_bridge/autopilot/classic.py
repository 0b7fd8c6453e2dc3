"""The classic inner loop (``autopilot = "classic"``): one PI(D) loop per surface.

Four loops in two channels (16 standard components), the profile's ``[gains]``:

* lateral: ``bank_cmd = clip(bank_ref + course_enable * K_chi * wrap(course_ref - course),
  +-max_bank)``; aileron = PI on the bank error with roll-rate damping;
* pitch: ``gamma_cmd = clip(gamma_ref, -max_descent, max_climb)``, slew-rate limited;
  elevator = PI on the flight-path-angle error, pitch-attitude-rate damping and a turn
  feed-forward ``-K_turn * (1 / cos(phi) - 1)``;
* speed: throttle = PI on the true-airspeed error, capped at ``max_throttle``;
* yaw: rudder = PI driving the sideslip to zero (coordinated turns).

Each loop is one ``<pid>`` (the rate damping is its D term on the measured rate,
``<pvdot>``) whose integrator starts at the trimmed command, then one ``<actuator>`` that
rate limits and clips it and writes the pilot command. Integrators hold while their
actuator is saturated (anti-windup). Speed and climb are separate loops that fight each
other when the throttle saturates (a climbing turn at cruise stalls the c172p): kept for
A/B comparisons with :mod:`fdm_bridge.autopilot.tecs`.
"""

from fdm_bridge.autopilot.components import actuator, function, pid, prop, slew, v
from fdm_bridge.profile import AircraftProfile
from fdm_bridge.properties import CONTROL, INTEGRATOR_START, LOOP, REF, STATE, TRIM

FPS_TO_MPS = 0.3048
MIN_COS_BANK = 0.3


def _loop(
    surface: str,
    error: str | None,
    kp: float,
    ki: float,
    rate: float,
    command: str,
    limits: tuple[float, float],
    damping: tuple[float, str] | None = None,
    feed_forward: str | None = None,
    signed_input: str | None = None,
) -> str:
    """PI(D) on ``error`` (+ ``feed_forward``) -> rate limit -> clip -> ``command``.

    ``error`` is a function body; ``signed_input`` instead feeds a property (JSBSim's
    ``-name`` negates it) to the pid directly. ``damping = (kd, rate property)`` adds
    ``kd * rate``. The integrator holds while the actuator sits on a limit: JSBSim's
    ``saturated`` flag where both limits are non-zero, else (the throttle's idle stop at 0)
    a comparison of the command with its limits.
    """
    command_prop = f"dnf/{surface}/command"
    pid_name = getattr(TRIM, surface).removesuffix(INTEGRATOR_START)
    parts = []
    if signed_input is None:
        parts.append(function(f"dnf/{surface}/error", error))
        signed_input = f"dnf/{surface}/error"
    if 0.0 in limits:
        out = prop(command_prop)
        at_limit = f"<or><ge>{out}{v(limits[1])}</ge><le>{out}{v(limits[0])}</le></or>"
        parts.append(
            function(f"dnf/{surface}/saturated", f"<ifthen>{at_limit}{v(1.0)}{v(0.0)}</ifthen>")
        )
        trigger = f"dnf/{surface}/saturated"
    else:
        trigger = f"{command_prop}/saturated"
    kd, pvdot = damping or (0.0, "")
    parts.append(pid(pid_name, signed_input, kp, ki, kd, pvdot, trigger))
    demand = pid_name
    if feed_forward:
        demand = f"dnf/{surface}/demand"
        parts.append(function(demand, f"<sum>{prop(pid_name)}{feed_forward}</sum>"))
    parts.append(actuator(command_prop, demand, rate, limits, command))
    return "".join(parts)


def channels(profile: AircraftProfile, execute: str) -> str:
    """The two ``<channel>`` elements (``execute``: their ``execute``/``execrate``
    attributes)."""
    g, env, act = profile.gains, profile.envelope, profile.actuators
    course_diff = f"<difference>{prop(REF.course_rad)}{prop(STATE.psi_gt_rad)}</difference>"
    course_err = f"<atan2><sin>{course_diff}</sin><cos>{course_diff}</cos></atan2>"
    bank_cmd = function(
        LOOP.bank_cmd_rad,
        f"<sum>{prop(REF.bank_rad)}<product>{prop(REF.course_enable)}"
        f"{v(g.course_to_bank)}{course_err}</product></sum>",
        clip=(-env.max_bank_rad, env.max_bank_rad),
    )
    gamma_cmd = function(
        "dnf/lon/gamma-clipped-rad",
        prop(REF.gamma_rad),
        clip=(-env.max_descent_gamma_rad, env.max_climb_gamma_rad),
    ) + slew(LOOP.gamma_cmd_rad, "dnf/lon/gamma-clipped-rad", act.gamma_ref_rate_rps)
    cos_bank = f"<max><cos>{prop(STATE.phi_rad)}</cos>{v(MIN_COS_BANK)}</max>"
    turn_ff = f"<quotient>{v(1.0)}{cos_bank}</quotient>"
    aileron = _loop(
        "aileron",
        f"<difference>{prop(LOOP.bank_cmd_rad)}{prop(STATE.phi_rad)}</difference>",
        g.bank_kp,
        g.bank_ki,
        act.aileron_rate_per_s,
        CONTROL.aileron_cmd_norm,
        (-1.0, 1.0),
        damping=(-g.roll_rate_kd, STATE.p_rad_sec),
    )
    elevator = _loop(
        "elevator",
        f"<difference>{prop(STATE.gamma_rad)}{prop(LOOP.gamma_cmd_rad)}</difference>",
        g.gamma_kp,
        g.gamma_ki,
        act.elevator_rate_per_s,
        CONTROL.elevator_cmd_norm,
        (-1.0, 1.0),
        damping=(g.pitch_rate_kd, STATE.thetadot_rad_sec),
        feed_forward=f"<product>{v(-g.turn_compensation)}"
        f"<difference>{turn_ff}{v(1.0)}</difference></product>",
    )
    throttle = _loop(
        "throttle",
        f"<difference>{prop(REF.airspeed_mps)}"
        f"<product>{v(FPS_TO_MPS)}{prop(STATE.vt_fps)}</product></difference>",
        g.airspeed_kp,
        g.airspeed_ki,
        act.throttle_rate_per_s,
        CONTROL.throttle_cmd_norm,
        (0.0, act.max_throttle),
    )
    rudder = _loop(
        "rudder",
        None,
        g.sideslip_kp,
        g.sideslip_ki,
        act.rudder_rate_per_s,
        CONTROL.rudder_cmd_norm,
        (-1.0, 1.0),
        signed_input=f"-{STATE.beta_rad}",
    )
    return (
        f'<channel name="dnf-lateral" {execute}>{bank_cmd}{aileron}{rudder}</channel>'
        f'<channel name="dnf-longitudinal" {execute}>{gamma_cmd}{elevator}{throttle}</channel>'
    )
