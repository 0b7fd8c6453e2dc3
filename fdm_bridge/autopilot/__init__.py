"""The inner loops as a JSBSim ``<system>``, generated from an aircraft profile.

Two autopilots fly the same four references (``dnf/ref/*``: course, flight-path angle,
bank, true airspeed; written by :meth:`fdm_bridge.Aircraft.set_references`):

* ``"tecs"`` (:mod:`~fdm_bridge.autopilot.tecs`): total energy control (throttle on the
  total specific energy rate, elevator on the energy balance, speed priority when
  underspeed), climb limits from the profile's measured climb table, alpha and load-factor
  protection, pitch damping on the washed-out body rate q, a yaw damper, gains scheduled
  with dynamic pressure;
* ``"classic"`` (:mod:`~fdm_bridge.autopilot.classic`): one PI(D) loop per surface.

Both lean a piston engine's mixture for best power with altitude
(:mod:`~fdm_bridge.autopilot.engine`).

The channels run inside JSBSim at the profile's ``loop_rate_hz`` (``[actuators]`` for the
classic loop, ``[autopilot]`` for TECS: 30 Hz, which makes its 25 components cost what the
classic loop's 16 cost at 60 Hz), before the aircraft's own FCS, and only while
``dnf/ref/enable`` is non-zero (the channels' ``execute`` property): the trim runs on the
aircraft alone, and the loop's components cost nothing. (Switched off in flight, the
commands would keep their last values and the integrators their state; nothing does that:
each start reloads the model.)

Every integrator starts at the trimmed command (``.../initial-integrator-value``, written by
:meth:`fdm_bridge.Aircraft.start`), every surface command goes through an ``<actuator>``
whose first value, which JSBSim does not rate limit, is the trimmed command (``start`` runs
the enabled loop once at dt = 0).

Sign conventions, measured on all four bundled models: +aileron rolls right, +elevator
pitches nose down, +rudder yaws nose left.
"""

from fdm_bridge.autopilot import classic, engine, tecs
from fdm_bridge.errors import ProfileError
from fdm_bridge.profile import AUTOPILOT_KINDS, AircraftProfile
from fdm_bridge.properties import REF

SYSTEM_NAME = "dnf_inner_loop"
AUTOPILOTS = AUTOPILOT_KINDS
"""The inner loops :func:`system_xml` builds."""


def execrate(profile: AircraftProfile, dt_s: float, autopilot: str = "classic") -> int:
    """JSBSim steps per inner-loop run: ``round(1 / (dt_s * loop_rate_hz))``, the rate of
    ``[actuators]`` (classic) or of ``[autopilot]`` (TECS).

    Raises
    ------
    ProfileError
        If the loop rate does not divide the simulation rate.
    """
    if autopilot == "tecs":
        hz, table = profile.autopilot_settings.loop_rate_hz, "autopilot"
    else:
        hz, table = profile.actuators.loop_rate_hz, "actuators"
    rate = round(1.0 / (dt_s * hz))
    if rate < 1 or abs(rate * dt_s * hz - 1.0) > 1e-9:
        raise ProfileError(
            f"{profile.source}: [{table}] loop_rate_hz: must divide the JSBSim rate "
            f"{1.0 / dt_s:g} Hz (e.g. 30, 40, 60, 120), got {hz:g}"
        )
    return rate


def system_xml(profile: AircraftProfile, dt_s: float, autopilot: str = "classic") -> str:
    """XML text of the inner-loop ``<system>`` of ``autopilot`` for ``profile`` at
    simulation step ``dt_s`` (JSBSim scales the channels' integrators, filters and rate
    limits by their execution rate).

    Raises
    ------
    ProfileError
        An unknown autopilot, or a loop rate that does not divide the simulation rate.
    """
    rate = execrate(profile, dt_s, autopilot)
    declared = (REF.enable, REF.course_enable, REF.course_rad, REF.gamma_rad, REF.bank_rad)
    declared += (REF.airspeed_mps,)
    on = f'execute="{REF.enable}" execrate="{rate}"'
    if autopilot == "classic":
        body = classic.channels(profile, on)
    elif autopilot == "tecs":
        declared += tecs.DECLARED
        body = tecs.channels(profile, on, REF.enable, rate, dt_s)
    else:
        raise ProfileError(
            f"{profile.source}: autopilot: must be one of {', '.join(AUTOPILOTS)}, "
            f"got {autopilot!r}"
        )
    if profile.trim.engine == "piston":
        slow = max(rate, round(1.0 / (dt_s * engine.RATE_HZ)))
        body += engine.channel(f'execute="{REF.enable}" execrate="{slow}"')
    props = "".join(f'<property value="0">{name}</property>' for name in declared)
    return f'<?xml version="1.0"?>\n<system name="{SYSTEM_NAME}">{props}{body}</system>\n'
