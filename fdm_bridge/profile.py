"""Aircraft profile files (``aircraft/*.toml``) read into
:class:`~fdm_bridge.profile_types.AircraftProfile`: the file's tables and bounds, strict
validation, overrides; and the check a scenario's guidance rate passes before a profile
flies it (:func:`check_guidance_rate`).

Angles are written in degrees in the files (keys ending ``_deg``) and held in radians.
Validation is strict: unknown keys, missing keys, wrong types and out-of-range values raise a
one-line :class:`~fdm_bridge.errors.ProfileError` naming the file, the field and the problem
(the checks of :mod:`nav.tomlcheck`, as for scenario and batch files).
"""

import dataclasses
import math
import tomllib
from pathlib import Path
from typing import Any

import jsbsim
import tomli_w

from fdm_bridge.bundled import profile_path
from fdm_bridge.climb_table import SECTION as CLIMB_TABLE
from fdm_bridge.climb_table import from_toml as climb_table_from_toml
from fdm_bridge.errors import ProfileError
from fdm_bridge.profile_types import (
    AUTOPILOT_KINDS,
    ENGINE_KINDS,
    FCS_KINDS,
    Actuators,
    AircraftProfile,
    Autopilot,
    Capture,
    Dispersion,
    Envelope,
    Gains,
    SafetyDefaults,
    TrimPoint,
    default_autopilot,
)
from fdm_bridge.profile_types import gamma_tolerance as gamma_tolerance  # fdm_bridge.setup's
from nav.errors import ScenarioError
from nav.scenario import Scenario
from nav.tomlcheck import Spec, Table, number_text, suggestion, toml_text

JSBSIM_RATE_HZ = 120.0
"""The rate JSBSim integrates a flight at (:class:`fdm_bridge.Aircraft`'s ``dt_s``)."""

_NUMBER = "(0, inf)"
_AIRSPEED = "(0, 1000)"  # m/s: anything faster is no aircraft JSBSim flies (and squares overflow)
_ANGLE = "(0, 90)"
_GAIN = "[0, inf)"

_Spec = dict[str, Spec]
_TOP: _Spec = {"model": str, "fcs_kind": FCS_KINDS, "metres_per_unit": _NUMBER}
_TRIM: _Spec = {
    "altitude_m": "(0, 20000)",
    "calibrated_airspeed_kts": "(0, 1000)",
    "gear_down": bool,
    "engine": ENGINE_KINDS,
}
_ENVELOPE: _Spec = {
    "min_airspeed_mps": _AIRSPEED,
    "max_airspeed_mps": _AIRSPEED,
    "cruise_airspeed_mps": _AIRSPEED,
    "max_bank_deg": _ANGLE,
    "max_climb_gamma_deg": _ANGLE,
    "max_descent_gamma_deg": _ANGLE,
    "max_turn_rate_deg_s": _NUMBER,
    "max_alpha_deg": _ANGLE,
    "max_load_factor": "(1, inf)",
    "min_load_factor": "(-inf, 1)",
    "upset_bank_deg": "(0, 180]",
}
_ENVELOPE_OPTIONAL: _Spec = {"turn_efficiency": "(0, 1]"}  # default 1: the coordinated turn
_GAINS: _Spec = dict.fromkeys(Gains.__dataclass_fields__, _GAIN)
_ACTUATORS: _Spec = {
    "aileron_rate_per_s": _NUMBER,
    "elevator_rate_per_s": _NUMBER,
    "rudder_rate_per_s": _NUMBER,
    "throttle_rate_per_s": _NUMBER,
    "max_throttle": "(0, 1]",
    "gamma_ref_rate_deg_s": _NUMBER,
    "airspeed_ref_rate_mps2": _NUMBER,
    "loop_rate_hz": "(0, 1000]",
}
_SECTIONS = {"trim": _TRIM, "envelope": _ENVELOPE, "gains": _GAINS, "actuators": _ACTUATORS}
_AUTOPILOT: _Spec = {  # optional table, every key optional
    "kind": AUTOPILOT_KINDS,
    "loop_rate_hz": "(0, 1000]",
    "reference_airspeed_mps": _AIRSPEED,
    "max_roll_rate_deg_s": _NUMBER,
    "bank_kp": _GAIN,
    "bank_ki": _GAIN,
    "roll_rate_kd": _GAIN,
    "sideslip_kp": _GAIN,
    "sideslip_ki": _GAIN,
    "speed_gain_per_s": _GAIN,
    "max_acceleration_mps2": _NUMBER,
    "energy_kp": _GAIN,
    "energy_ki": _GAIN,
    "throttle_feed_forward": "[0, 1]",
    "balance_kp": _GAIN,
    "balance_ki": _GAIN,
    "pitch_rate_kd": _GAIN,
    "pitch_washout_s": _NUMBER,
    "turn_compensation": _GAIN,
    "yaw_rate_kd": _GAIN,
    "yaw_washout_s": _NUMBER,
    "aileron_to_rudder": "(-inf, inf)",
    "speed_weight": "[0, 2]",
    "underspeed_start_mps": _GAIN,
    "underspeed_full_mps": _NUMBER,
    "alpha_margin_deg": "[0, 90)",
    "alpha_gain": _GAIN,
    "load_factor_margin": _GAIN,
    "load_factor_gain": _GAIN,
    "climb_margin_deg": "[0, 90)",
    "balance_limit_deg": "(0, 90)",
    "gamma_slew_load_factor": _NUMBER,
}
_CAPTURE: _Spec = {  # optional table, every key optional
    "radius": _NUMBER,
    "heading_tolerance_deg": "(0, 180]",
    "gamma_tolerance_deg": "(0, 90]",
}


_DISPERSION: _Spec = {  # optional table, every key optional (fdm_bridge.dispersion)
    "mass_factor": "[0.7, 1.3]",
    "cg_shift_m": "[-0.3, 0.3]",
    "thrust_factor": "[0.5, 1.5]",
}
_SAFETY: _Spec = {"margin_m": _NUMBER, "turn_lag_s": "[0, inf)"}  # optional, every key too

_OPTIONAL = ("capture", "autopilot", "dispersion", "safety", CLIMB_TABLE)  # optional tables
_OVERRIDABLE = {
    **_SECTIONS,
    "envelope": _ENVELOPE | _ENVELOPE_OPTIONAL,
    "capture": _CAPTURE,
    "autopilot": _AUTOPILOT,
    "dispersion": _DISPERSION,
    "safety": _SAFETY,
}


def load_profile(name_or_path: str | Path) -> AircraftProfile:
    """Load and validate an aircraft profile.

    Parameters
    ----------
    name_or_path
        A bundled profile name (see :func:`fdm_bridge.bundled.list_profiles`) or the path
        of a ``.toml`` file.

    Returns
    -------
    AircraftProfile
        The validated profile, angles in radians.

    Raises
    ------
    ProfileError
        One line naming the file, the field and the problem.
    """
    path = profile_path(name_or_path)
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise ProfileError(f"{path}: cannot read: {exc}") from None
    return profile_from_text(text, path)


def profile_from_text(text: str, path: Path) -> AircraftProfile:
    """Validate the text of a profile file (``path`` names it in errors and gives its name)."""
    src = str(path)
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ProfileError(f"{src}: malformed TOML: {exc}") from None
    file = Table(src, "", data, [*_TOP, *_SECTIONS, *_OPTIONAL], ProfileError,
                 required=[*_TOP, *_SECTIONS])  # fmt: skip
    head = file.read(_TOP)
    trim, env, gains, actuators = (file.table(name, _OVERRIDABLE[name]).read(spec)
                                   for name, spec in _SECTIONS.items())  # fmt: skip
    env |= file.table("envelope", None).read(_ENVELOPE_OPTIONAL, required=False)
    models = Path(jsbsim.get_default_root_dir()) / "aircraft"
    if not (models / head["model"] / f"{head['model']}.xml").is_file():
        raise file.fail(
            "model",
            f"no JSBSim aircraft {toml_text(head['model'])} in {models} "
            "(e.g. c172p, J3Cub, t6texan2, f16)",
        )
    if not env["min_airspeed_mps"] < env["cruise_airspeed_mps"] < env["max_airspeed_mps"]:
        raise file.fail(
            "envelope.cruise_airspeed_mps",
            "must lie between min_airspeed_mps and max_airspeed_mps, got "
            f"{number_text(env['cruise_airspeed_mps'])}",
        )
    rad = math.radians
    envelope = Envelope(
        min_airspeed_mps=env["min_airspeed_mps"],
        max_airspeed_mps=env["max_airspeed_mps"],
        cruise_airspeed_mps=env["cruise_airspeed_mps"],
        max_bank_rad=rad(env["max_bank_deg"]),
        max_climb_gamma_rad=rad(env["max_climb_gamma_deg"]),
        max_descent_gamma_rad=rad(env["max_descent_gamma_deg"]),
        max_turn_rate_rps=rad(env["max_turn_rate_deg_s"]),
        max_alpha_rad=rad(env["max_alpha_deg"]),
        max_load_factor=env["max_load_factor"],
        min_load_factor=env["min_load_factor"],
        upset_bank_rad=rad(env["upset_bank_deg"]),
        turn_efficiency=env.get("turn_efficiency", Envelope.turn_efficiency),
    )
    gain_values = Gains(**gains)
    actuator_values = Actuators(
        **{k: v for k, v in actuators.items() if k != "gamma_ref_rate_deg_s"},
        gamma_ref_rate_rps=rad(actuators["gamma_ref_rate_deg_s"]),
    )
    climb = data.get(CLIMB_TABLE)
    return AircraftProfile(
        name=path.stem,
        model=head["model"],
        fcs_kind=head["fcs_kind"],
        metres_per_unit=head["metres_per_unit"],
        trim=TrimPoint(**trim),
        envelope=envelope,
        gains=gain_values,
        actuators=actuator_values,
        source=path,
        capture=_capture(file.table("capture", _CAPTURE, default={})),
        safety=SafetyDefaults(
            **file.table("safety", _SAFETY, default={}).read(_SAFETY, required=False)
        ),
        text=text,
        autopilot=_autopilot(
            file.table("autopilot", _AUTOPILOT), gain_values, TrimPoint(**trim), actuator_values
        )
        if "autopilot" in data
        else None,
        climb_table=None if climb is None else climb_table_from_toml(climb, src),
        dispersion=Dispersion(
            **file.table("dispersion", _DISPERSION, default={}).read(_DISPERSION, required=False)
        ),
    )


def _autopilot(table: Table, gains: Gains, trim: TrimPoint, actuators: Actuators) -> Autopilot:
    """The optional ``[autopilot]`` table: missing keys take :func:`default_autopilot`'s."""
    v = table.read(_AUTOPILOT, required=False)
    for key in ("alpha_margin_deg", "climb_margin_deg", "balance_limit_deg", "max_roll_rate_deg_s"):
        if key in v:
            v[key.replace("_deg", "_rad").replace("_rad_s", "_rps")] = math.radians(v.pop(key))
    settings = dataclasses.replace(default_autopilot(gains, trim, actuators), **v)
    if settings.underspeed_full_mps <= settings.underspeed_start_mps:
        raise table.fail(
            "underspeed_full_mps",
            f"must be above underspeed_start_mps ({number_text(settings.underspeed_start_mps)})"
            f", got {number_text(settings.underspeed_full_mps)}",
        )
    return settings


def _capture(table: Table) -> Capture:
    """The optional ``[capture]`` table: missing keys take :class:`Capture`'s defaults."""
    v = table.read(_CAPTURE, required=False)
    default = Capture()
    return Capture(
        radius=v.get("radius", default.radius),
        heading_tolerance_rad=math.radians(v["heading_tolerance_deg"])
        if "heading_tolerance_deg" in v
        else default.heading_tolerance_rad,
        gamma_tolerance_rad=math.radians(v["gamma_tolerance_deg"])
        if "gamma_tolerance_deg" in v
        else default.gamma_tolerance_rad,
    )


def with_overrides(
    profile: AircraftProfile, overrides: dict[str, Any], where: str = ""
) -> AircraftProfile:
    """:meth:`~fdm_bridge.profile_types.AircraftProfile.with_overrides`: the profile's
    text with the keys replaced, read again."""
    data = tomllib.loads(profile.text)
    for key, value in overrides.items():
        table, dot, name = key.partition(".")
        if not dot:
            table, name = "", table
        spec = _TOP if not table else _OVERRIDABLE.get(table, {})
        if name not in spec:
            known = [*_TOP, *(f"{t}.{k}" for t, keys in _OVERRIDABLE.items() for k in keys)]
            raise ProfileError(
                f"{where or profile.source}: {key}: not a profile key{suggestion(key, known)}"
            )
        (data.setdefault(table, {}) if table else data)[name] = value
    text = tomli_w.dumps(data)
    try:
        return profile_from_text(text, profile.source)
    except ProfileError as err:
        raise ProfileError(f"{where}: {err}" if where else str(err)) from None


def check_guidance_rate(scenario: Scenario, rate_hz: float = JSBSIM_RATE_HZ) -> None:
    """Raise :class:`~nav.errors.ScenarioError` naming ``scenario.source`` unless the
    scenario's ``flight.guidance_rate_hz`` divides JSBSim's rate: the check a flight makes
    when it starts (:func:`fdm_bridge.setup.guidance_period`), made before anything runs.
    Pass it as ``check`` to :func:`nav.with_settings` so that the error names the ``--set``
    that gave the rate."""
    rate = scenario.flight.guidance_rate_hz
    steps = round(rate_hz / rate)
    if steps < 1 or abs(steps * rate / rate_hz - 1.0) > 1e-9:
        raise ScenarioError(
            f"{scenario.source}: flight.guidance_rate_hz: must divide the JSBSim rate "
            f"{rate_hz:g} Hz (e.g. 10, 20, 30, 40, 60), got {rate:g}"
        )
