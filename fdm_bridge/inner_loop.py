"""The inner loop as a JSBSim ``<system>``, generated from an aircraft profile.

Four loops in two channels (16 standard components) run inside JSBSim at the profile's
``loop_rate_hz`` (before the aircraft's own FCS), and only while ``dnf/ref/enable`` is
non-zero (the channels' ``execute`` property): the trim runs on the aircraft alone, and
the loop's components cost nothing. (Switched off in flight, the commands would keep their
last values and the integrators their state; nothing does that: each start reloads the
model.)

* lateral: ``bank_cmd = clip(bank_ref + course_enable * K_chi * wrap(course_ref - course),
  +-max_bank)``; aileron = PI on the bank error with roll-rate damping;
* pitch: ``gamma_cmd = clip(gamma_ref, -max_descent, max_climb)``, slew-rate limited;
  elevator = PI on the flight-path-angle error, pitch-attitude-rate damping and a turn
  feed-forward ``-K_turn * (1 / cos(phi) - 1)``;
* speed: throttle = PI on the true-airspeed error, capped at ``max_throttle``;
* yaw: rudder = PI driving the sideslip to zero (coordinated turns).

Each loop is one ``<pid>`` (the rate damping is its D term on the measured rate,
``<pvdot>``) whose integrator starts at the trimmed command
(``.../initial-integrator-value``, written by :meth:`fdm_bridge.Aircraft.start`), then one
``<actuator>`` that rate limits and clips it and writes the pilot command (its first value,
which JSBSim does not rate limit, is the trimmed command: ``start`` runs the enabled loop
once at dt = 0). Integrators hold while their actuator is saturated (anti-windup).

Sign conventions, measured on all four bundled models: +aileron rolls right, +elevator
pitches nose down, +rudder yaws nose left.
"""

from fdm_bridge.errors import ProfileError
from fdm_bridge.profile import AircraftProfile
from fdm_bridge.properties import CONTROL, INTEGRATOR_START, LOOP, REF, STATE, TRIM

SYSTEM_NAME = "dnf_inner_loop"
FPS_TO_MPS = 0.3048
MIN_COS_BANK = 0.3


def _prop(name: str) -> str:
    return f"<property>{name}</property>"


def _v(value: float) -> str:
    return f"<value>{value!r}</value>"


def _function(name: str, body: str, clip: tuple | None = None) -> str:
    clipto = f"<clipto><min>{clip[0]!r}</min><max>{clip[1]!r}</max></clipto>" if clip else ""
    return f'<fcs_function name="{name}"><function>{body}</function>{clipto}</fcs_function>'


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
    actuator = f"dnf/{surface}/command"
    pid = getattr(TRIM, surface).removesuffix(INTEGRATOR_START)
    parts = []
    if signed_input is None:
        parts.append(_function(f"dnf/{surface}/error", error))
        signed_input = f"dnf/{surface}/error"
    if 0.0 in limits:
        out = _prop(actuator)
        at_limit = f"<or><ge>{out}{_v(limits[1])}</ge><le>{out}{_v(limits[0])}</le></or>"
        parts.append(
            _function(f"dnf/{surface}/saturated", f"<ifthen>{at_limit}{_v(1.0)}{_v(0.0)}</ifthen>")
        )
        trigger = f"dnf/{surface}/saturated"
    else:
        trigger = f"{actuator}/saturated"
    kd, pvdot = damping or (0.0, "")
    parts.append(
        f'<pid name="{pid}"><input>{signed_input}</input><kp>{kp!r}</kp><ki>{ki!r}</ki>'
        f"<kd>{kd!r}</kd>{f'<pvdot>{pvdot}</pvdot>' if pvdot else ''}"
        f"<trigger>{trigger}</trigger></pid>"
    )
    demand = pid
    if feed_forward:
        demand = f"dnf/{surface}/demand"
        parts.append(_function(demand, f"<sum>{_prop(pid)}{feed_forward}</sum>"))
    parts.append(
        f'<actuator name="{actuator}"><input>{demand}</input><rate_limit>{rate!r}</rate_limit>'
        f"<clipto><min>{limits[0]!r}</min><max>{limits[1]!r}</max></clipto>"
        f"<output>{command}</output></actuator>"
    )
    return "".join(parts)


def system_xml(profile: AircraftProfile, dt_s: float) -> str:
    """XML text of the inner-loop ``<system>`` for ``profile`` at simulation step ``dt_s``.

    The channels run every ``execrate = round(1 / (dt_s * loop_rate_hz))`` steps (JSBSim
    scales their integrators and rate limits by it).
    """
    execrate = round(1.0 / (dt_s * profile.actuators.loop_rate_hz))
    if execrate < 1 or abs(execrate * dt_s * profile.actuators.loop_rate_hz - 1.0) > 1e-9:
        raise ProfileError(
            f"{profile.source}: [actuators] loop_rate_hz: must divide the JSBSim rate "
            f"{1.0 / dt_s:g} Hz (e.g. 30, 40, 60, 120), got {profile.actuators.loop_rate_hz:g}"
        )
    g, env, act = profile.gains, profile.envelope, profile.actuators
    declared = (REF.enable, REF.course_enable, REF.course_rad, REF.gamma_rad, REF.bank_rad)
    declared += (REF.airspeed_mps,)
    course_diff = f"<difference>{_prop(REF.course_rad)}{_prop(STATE.psi_gt_rad)}</difference>"
    course_err = f"<atan2><sin>{course_diff}</sin><cos>{course_diff}</cos></atan2>"
    bank_cmd = _function(
        LOOP.bank_cmd_rad,
        f"<sum>{_prop(REF.bank_rad)}<product>{_prop(REF.course_enable)}"
        f"{_v(g.course_to_bank)}{course_err}</product></sum>",
        clip=(-env.max_bank_rad, env.max_bank_rad),
    )
    gamma_cmd = _function(
        "dnf/lon/gamma-clipped-rad",
        _prop(REF.gamma_rad),
        clip=(-env.max_descent_gamma_rad, env.max_climb_gamma_rad),
    ) + (
        f'<actuator name="{LOOP.gamma_cmd_rad}"><input>dnf/lon/gamma-clipped-rad</input>'
        f"<rate_limit>{act.gamma_ref_rate_rps!r}</rate_limit></actuator>"
    )
    cos_bank = f"<max><cos>{_prop(STATE.phi_rad)}</cos>{_v(MIN_COS_BANK)}</max>"
    turn_ff = f"<quotient>{_v(1.0)}{cos_bank}</quotient>"
    aileron = _loop(
        "aileron",
        f"<difference>{_prop(LOOP.bank_cmd_rad)}{_prop(STATE.phi_rad)}</difference>",
        g.bank_kp,
        g.bank_ki,
        act.aileron_rate_per_s,
        CONTROL.aileron_cmd_norm,
        (-1.0, 1.0),
        damping=(-g.roll_rate_kd, STATE.p_rad_sec),
    )
    elevator = _loop(
        "elevator",
        f"<difference>{_prop(STATE.gamma_rad)}{_prop(LOOP.gamma_cmd_rad)}</difference>",
        g.gamma_kp,
        g.gamma_ki,
        act.elevator_rate_per_s,
        CONTROL.elevator_cmd_norm,
        (-1.0, 1.0),
        damping=(g.pitch_rate_kd, STATE.thetadot_rad_sec),
        feed_forward=f"<product>{_v(-g.turn_compensation)}"
        f"<difference>{turn_ff}{_v(1.0)}</difference></product>",
    )
    throttle = _loop(
        "throttle",
        f"<difference>{_prop(REF.airspeed_mps)}"
        f"<product>{_v(FPS_TO_MPS)}{_prop(STATE.vt_fps)}</product></difference>",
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
    props = "".join(f'<property value="0">{name}</property>' for name in declared)
    on = f'execute="{REF.enable}" execrate="{execrate}"'
    body = (
        f'<channel name="dnf-lateral" {on}>{bank_cmd}{aileron}{rudder}</channel>'
        f'<channel name="dnf-longitudinal" {on}>{gamma_cmd}{elevator}{throttle}</channel>'
    )
    return f'<?xml version="1.0"?>\n<system name="{SYSTEM_NAME}">{props}{body}</system>\n'
