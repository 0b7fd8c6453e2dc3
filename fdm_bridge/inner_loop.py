"""The inner loop as a JSBSim ``<system>``, generated from an aircraft profile.

Four loops in two channels run inside JSBSim at the profile's ``loop_rate_hz`` (before the
aircraft's own FCS):

* lateral: ``bank_cmd = clip(bank_ref + course_enable * K_chi * wrap(course_ref - course),
  +-max_bank)``; aileron = PI on the bank error with roll-rate damping;
* pitch: ``gamma_cmd = clip(gamma_ref, -max_descent, max_climb)``, slew-rate limited;
  elevator = PI on the
  flight-path-angle error, pitch-attitude-rate damping and a turn feed-forward
  ``K_turn * (1 / cos(phi) - 1)``;
* speed: throttle = PI on the true-airspeed error, capped at ``max_throttle``;
* yaw: rudder = PI driving the sideslip to zero (coordinated turns).

Each correction is added to the trimmed command (``dnf/trim/*``), rate limited by an
``<actuator>`` and clipped. Integrators hold while their surface is saturated and are reset
while ``dnf/ref/enable`` is 0; then every surface command passes through unchanged, so the
trim routine and hands-off flight are unaffected.

Sign conventions, measured on all four bundled models: +aileron rolls right, +elevator
pitches nose down, +rudder yaws nose left.
"""

from fdm_bridge.errors import ProfileError
from fdm_bridge.profile import AircraftProfile
from fdm_bridge.properties import CONTROL, LOOP, REF, STATE, TRIM

SYSTEM_NAME = "dnf_inner_loop"
FPS_TO_MPS = 0.3048
MIN_COS_BANK = 0.3


def _prop(name: str) -> str:
    return f"<property>{name}</property>"


def _v(value: float) -> str:
    return f"<value>{value!r}</value>"


def _function(name: str, body: str, output: str | None = None, clip: tuple | None = None) -> str:
    out = f"<output>{output}</output>" if output else ""
    clipto = f"<clipto><min>{clip[0]!r}</min><max>{clip[1]!r}</max></clipto>" if clip else ""
    return f'<fcs_function name="{name}"><function>{body}</function>{clipto}{out}</fcs_function>'


def _channel(
    tag: str,
    error: str,
    kp: float,
    ki: float,
    extra: str,
    rate: float,
    trim: str,
    command: str,
    limits: tuple[float, float],
) -> str:
    """One surface: PI on ``error`` + ``extra`` -> actuator -> + trim -> clip -> command."""
    enable = _prop(REF.enable)
    raw = f"dnf/{tag}/raw"
    high = f"<gt>{_prop(raw)}{_v(limits[1])}</gt>"
    low = f"<lt>{_prop(raw)}{_v(limits[0])}</lt>"
    held = f"<ifthen><or>{high}{low}</or>{_v(1.0)}{_v(0.0)}</ifthen>"
    trigger = f"<ifthen><lt>{enable}{_v(0.5)}</lt>{_v(-1.0)}{held}</ifthen>"
    return "".join(
        [
            _function(f"dnf/{tag}/error", error),
            _function(f"dnf/{tag}/trigger", trigger),
            f'<pid name="dnf/{tag}/pi"><input>dnf/{tag}/error</input><kp>{kp!r}</kp>'
            f"<ki>{ki!r}</ki><kd>0.0</kd><trigger>dnf/{tag}/trigger</trigger></pid>",
            _function(
                f"dnf/{tag}/delta",
                f"<product>{enable}<sum>{_prop(f'dnf/{tag}/pi')}{extra}</sum></product>",
            ),
            f'<actuator name="dnf/{tag}/rate-limited"><input>dnf/{tag}/delta</input>'
            f"<rate_limit>{rate!r}</rate_limit></actuator>",
            f'<summer name="{raw}"><input>{trim}</input>'
            f"<input>dnf/{tag}/rate-limited</input></summer>",
            _function(f"dnf/{tag}/clipped", _prop(raw), clip=limits),
            f'<switch name="dnf/{tag}/command"><default value="{command}"/>'
            f'<test logic="AND" value="dnf/{tag}/clipped">{REF.enable} GT 0.5</test>'
            f"<output>{command}</output></switch>",
        ]
    )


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
    declared += (REF.airspeed_mps, TRIM.aileron, TRIM.elevator, TRIM.rudder, TRIM.throttle)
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
    aileron = _channel(
        "aileron",
        f"<difference>{_prop(LOOP.bank_cmd_rad)}{_prop(STATE.phi_rad)}</difference>",
        g.bank_kp,
        g.bank_ki,
        f"<product>{_v(-g.roll_rate_kd)}{_prop(STATE.p_rad_sec)}</product>",
        act.aileron_rate_per_s,
        TRIM.aileron,
        CONTROL.aileron_cmd_norm,
        (-1.0, 1.0),
    )
    elevator = _channel(
        "elevator",
        f"<difference>{_prop(STATE.gamma_rad)}{_prop(LOOP.gamma_cmd_rad)}</difference>",
        g.gamma_kp,
        g.gamma_ki,
        f"<product>{_v(g.pitch_rate_kd)}{_prop(STATE.thetadot_rad_sec)}</product>"
        f"<product>{_v(-g.turn_compensation)}<difference>{turn_ff}{_v(1.0)}</difference></product>",
        act.elevator_rate_per_s,
        TRIM.elevator,
        CONTROL.elevator_cmd_norm,
        (-1.0, 1.0),
    )
    throttle = _channel(
        "throttle",
        f"<difference>{_prop(REF.airspeed_mps)}"
        f"<product>{_v(FPS_TO_MPS)}{_prop(STATE.vt_fps)}</product></difference>",
        g.airspeed_kp,
        g.airspeed_ki,
        _v(0.0),
        act.throttle_rate_per_s,
        TRIM.throttle,
        CONTROL.throttle_cmd_norm,
        (0.0, act.max_throttle),
    )
    rudder = _channel(
        "rudder",
        f"<product>{_v(-1.0)}{_prop(STATE.beta_rad)}</product>",
        g.sideslip_kp,
        g.sideslip_ki,
        _v(0.0),
        act.rudder_rate_per_s,
        TRIM.rudder,
        CONTROL.rudder_cmd_norm,
        (-1.0, 1.0),
    )
    props = "".join(f'<property value="0">{name}</property>' for name in declared)
    body = (
        f'<channel name="dnf-lateral" execrate="{execrate}">{bank_cmd}{aileron}{rudder}</channel>'
        f'<channel name="dnf-longitudinal" execrate="{execrate}">'
        f"{gamma_cmd}{elevator}{throttle}</channel>"
    )
    return f'<?xml version="1.0"?>\n<system name="{SYSTEM_NAME}">{props}{body}</system>\n'
