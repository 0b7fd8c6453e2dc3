"""The result of a flight through the guidance adapter (the JSBSim aircraft, or a point-mass
rung of the ladder): time series at the guidance rate, and its summary.

Like :class:`nav.KinematicResult`, a plain data object of arrays; the MCAP writer and the
plots consume it, and :meth:`FlightResult.summary` is computed from the arrays alone.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from fdm_bridge.dispersion import summary as dispersion_summary
from fdm_bridge.profile import AircraftProfile
from fdm_bridge.samples import ATTRS, BY_SOURCE, FLAG_FIELDS
from fdm_bridge.setup import Setup
from nav import Scenario
from nav.finish import FinishLine, finish_summary
from nav.monitor import STATUSES
from nav.result import wrap
from nav.vmetrics import v_metrics

FLIGHT_STATUSES = STATUSES
"""Every status a flight can end in (:data:`nav.monitor.STATUSES`)."""
LOOP_FLAGS = tuple(c.key for c in BY_SOURCE["flight"])
"""Flags of the flight itself: the throttle at idle or full, a surface command at +-1."""
FLIGHT_FLAGS = FLAG_FIELDS
"""Every flag of :attr:`FlightResult.flags`, in column order (:mod:`fdm_bridge.samples`)."""
SATURATION_FLAGS = (
    "speed_clipped",
    "rate_capped",
    "gamma_clipped",
    "throttle_saturated",
    "surface_saturated",
)
"""The flags that mean a limit was hit (the translations ``reversing`` and ``front_side``
and the safety layer's override are not saturations)."""
TRACKING_MAX_LAG_S = 3.0  # the lag searched for the lag-free tracking figure
FLOAT64_ARRAYS = (
    *(a for a, cols in ATTRS.items() if cols[0].dtype == "float64"),
    "clearance_obstacles",
    "clearance_boundary",
)
"""The arrays a flight keeps in float64 (the schema's, :mod:`fdm_bridge.samples`, and the
clearances); ``flags`` is bool, every other array float32
(:class:`fdm_bridge.flight.SampleStore`)."""
assert FLOAT64_ARRAYS == ("t", "p_ned_m", "geodetic", "clearance_obstacles", "clearance_boundary")


_BOOL = next(a for a, cols in ATTRS.items() if cols[0].dtype == "bool")


def as_stored(arrays: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """``arrays`` (FlightResult attributes) in the dtypes a flight keeps them in."""
    out = {}
    for name, value in arrays.items():
        if name == _BOOL:
            out[name] = np.asarray(value).astype(bool)
        elif name in FLOAT64_ARRAYS:
            out[name] = np.asarray(value, dtype=np.float64)
        else:
            out[name] = np.asarray(value, dtype=np.float32)
    return out


@dataclass(frozen=True)
class FlightResult:
    """Sampled time series of one flight (row i at guidance sample ``t[i]``).

    Attributes
    ----------
    scenario, profile : what was flown, on which aircraft.
    metres_per_unit : the workspace scale used, m/unit.
    status, detail : how the flight ended (:data:`FLIGHT_STATUSES`) and why.
    t : (N,) time since the trimmed start, s.
    p_ned_m : (N, 3) position, local NED about the workspace centre, m.
    geodetic : (N, 3) [latitude rad, longitude rad, altitude above sea level m].
    h_agl_m : (N,) height above ground, m.
    euler_rad : (N, 3) [roll phi, pitch theta, yaw psi], rad.
    course_rad, gamma_rad : (N,) course over ground chi and flight-path angle, rad.
    v_ned_mps : (N, 3) velocity, NED, m/s.
    airspeed_mps : (N, 2) [true, calibrated] airspeed, m/s.
    alpha_rad, beta_rad : (N,) angle of attack, sideslip, rad.
    pqr_rps : (N, 3) body rates, rad/s.
    load_factor : (N,) normal load factor n_z, g.
    surfaces : (N, 4) normalised [aileron, elevator, rudder, throttle] commands.
    Time, positions and clearances are float64, flags bool, every other array float32
    (:data:`FLOAT64_ARRAYS`).

    law : (N, 14) the law's command on what the aircraft's sensors told it,
        :class:`nav.Command` order (u in units/s, omega, phi_d, V, grad V, x_along, u_raw,
        backwards).
    references : (N, 5) [course, gamma, bank (rad), airspeed (m/s), turn rate (rad/s)].
    flags : (N, 8) bool, :data:`FLIGHT_FLAGS` order (the adapter's translations, then the
        throttle and surface saturation, then the safety layer's override).
    wind_ned_mps : (N, 3) the total wind at the aircraft (steady + gusts + turbulence), the
        air-mass velocity NED, m/s.
    turbulence_ned_mps : (N, 3) the turbulence part of it, m/s.
    sensed : (N, 7) what the law and the adapter saw, :data:`nav.sensors` layout (x, y, z
        units, bank, gamma, course rad, true airspeed m/s); the true state without sensors.
    clearance_obstacles : (N, m) smallest clearance to each obstacle over the guidance
        step ending at sample i, units of the workspace.
    clearance_boundary : (N,) the same for the world boundary, units.
    start_note : how the trimmed start differs from the one asked when JSBSim could not
        trim it (:attr:`fdm_bridge.Aircraft.start_note`), else ``None``.
    autopilot : the inner loop that flew (``tecs``, ``classic``; ``none`` for a point mass).
    finish : the finish line the flight was judged by.
    kind : ``jsbsim``, or the point-mass rung (``envelope``, ``reduced``): columns a point
        mass does not model (alpha, beta, body rates, surfaces) are NaN.
    law_name : the law flown (:mod:`nav.law`; empty: the scenario's ``control.law``).
    setup : the case's resolved set-up (:class:`fdm_bridge.setup.Setup`; rebuilt from the
        log's metadata when read back).
    safety_measured : the safety layer's premise as measured on the flight
        (:func:`nav.safe_law.measured_premise`; ``None`` without the layer).
    """

    scenario: Scenario
    profile: AircraftProfile
    metres_per_unit: float
    status: str
    detail: str
    t: np.ndarray
    p_ned_m: np.ndarray
    geodetic: np.ndarray
    h_agl_m: np.ndarray
    euler_rad: np.ndarray
    course_rad: np.ndarray
    gamma_rad: np.ndarray
    v_ned_mps: np.ndarray
    airspeed_mps: np.ndarray
    alpha_rad: np.ndarray
    beta_rad: np.ndarray
    pqr_rps: np.ndarray
    load_factor: np.ndarray
    surfaces: np.ndarray
    law: np.ndarray
    references: np.ndarray
    flags: np.ndarray
    clearance_obstacles: np.ndarray
    clearance_boundary: np.ndarray
    wind_ned_mps: np.ndarray
    turbulence_ned_mps: np.ndarray
    sensed: np.ndarray
    start_note: str | None = None
    autopilot: str = "classic"
    finish: FinishLine = field(default_factory=FinishLine)
    kind: str = "jsbsim"
    law_name: str = ""
    setup: Setup | None = None
    safety_measured: dict[str, Any] | None = None

    @property
    def model(self) -> str:
        return f"{self.kind}:{self.profile.name}"

    @property
    def n(self) -> np.ndarray:
        """(N, 6) the navigation state in the law's terms: position (units), bank, gamma,
        course (the finish line's input)."""
        return np.column_stack(
            [self.p_units, self.euler_rad[:, 0], self.gamma_rad, self.course_rad]
        )

    @property
    def velocity(self) -> np.ndarray:
        """(N, 3) ground velocity, units/s NED."""
        return self.v_ned_mps / self.metres_per_unit

    @property
    def reversing(self) -> np.ndarray:
        """(N,) bool: the law asked to move backwards."""
        return self.flags[:, FLIGHT_FLAGS.index("reversing")]

    @property
    def p_units(self) -> np.ndarray:
        """(N, 3) position in workspace units."""
        return self.p_ned_m / self.metres_per_unit

    @property
    def distance_to_target(self) -> np.ndarray:
        """(N,) distance to the target, units."""
        return np.linalg.norm(self.p_units - np.asarray(self.scenario.target_ned), axis=1)

    @property
    def heading_error(self) -> np.ndarray:
        """(N,) wrapped course minus the target azimuth, rad."""
        return wrap(self.course_rad - self.scenario.target_azimuth)

    def flag_time(self) -> dict[str, float]:
        """Seconds with each translation active (a flag holds until the next sample)."""
        dt = np.diff(self.t)
        return {name: float(dt[self.flags[:-1, j]].sum()) for j, name in enumerate(FLIGHT_FLAGS)}

    def effort(self) -> dict[str, float | None]:
        """Control effort and saturation (the suite's scoreboard, docs/results.md): the
        total bank travel ``∫|dφ/dt| dt`` (deg), the total throttle travel ``∫|dδ_t/dt| dt``
        (normalised command, ``None`` on a point mass), the 99th percentile of the normal
        load factor (g, ``None`` where it is not modelled) and the seconds with any
        saturation flag (:data:`SATURATION_FLAGS`) set."""
        dt = np.diff(self.t)
        throttle = np.diff(self.surfaces[:, 3])
        travel = float(np.abs(throttle).sum()) if np.isfinite(throttle).all() else None
        bank = np.abs(wrap(np.diff(self.euler_rad[:, 0])))
        load = self.load_factor[np.isfinite(self.load_factor)]
        columns = [FLIGHT_FLAGS.index(f) for f in SATURATION_FLAGS]
        saturated = self.flags[:-1][:, columns].any(axis=1)
        return {
            "bank_travel_deg": float(np.degrees(bank.sum())),
            "throttle_travel": travel,
            "load_factor_p99": float(np.percentile(load, 99)) if load.size else None,
            "saturated_time_s": float(dt[saturated].sum()),
        }

    def safety_summary(self, override_time_s: float) -> dict[str, Any] | None:
        """The safety layer's section (``None`` when ``control.safety`` is ``"none"``):
        its mode and margin (units), the share of guidance samples it overrode and their
        time (s), how many times it took over (``takeovers``), and the premise of its
        proposition as measured on the flight (:meth:`nav.safe_law.SafeLaw.measured`:
        ``delta_step``, ``delta_step_excess``, ``delta_loiter``, ``sample_gap`` in units,
        ``premise_held``)."""
        safety = None if self.setup is None else self.setup.scenario.safety
        if safety is None or safety.mode == "none":
            return None
        flag = self.flags[:, FLIGHT_FLAGS.index("safety_override")]
        return {
            "mode": safety.mode,
            "margin": self.setup.safety_margin,
            "override_share": float(flag.mean()) if flag.size else 0.0,
            "override_time_s": override_time_s,
            "takeovers": takeovers(flag),
            **(self.safety_measured or {}),
        }

    def tracking(self) -> dict[str, dict[str, float]]:
        """How the inner loop flies its references, per channel (bank and gamma in deg,
        airspeed in m/s, turn rate in deg/s):

        * ``rms_one_step`` -- the state one guidance period after each reference (written at
          sample i, held until i+1) against it: with a loop time constant near a second
          this mostly measures the loop's lag;
        * ``lag_s`` and ``rms_at_lag`` -- the delay (0 .. 3 s) at which the state matches
          the reference best, and the RMS there: the error without the lag.

        ``course_vs_law_deg`` is the flown course against the law's demanded course (no
        inner loop tracks it: the bank flies the turn rate).
        """
        ref = self.references
        dt = float(np.median(np.diff(self.t))) if self.t.size > 1 else 0.0
        flown = {
            "bank_deg": (np.degrees(self.euler_rad[:, 0]), np.degrees(ref[:, 2])),
            "gamma_deg": (np.degrees(self.gamma_rad), np.degrees(ref[:, 1])),
            "airspeed_mps": (self.airspeed_mps[:, 0], ref[:, 3]),
        }
        if self.t.size > 1:
            chi_dot = np.degrees(wrap(np.diff(self.course_rad)) / np.diff(self.t))
            flown["turn_rate_dps"] = (np.r_[chi_dot, chi_dot[-1]], np.degrees(ref[:, 4]))
        out: dict[str, dict[str, float]] = {}
        for name, (state, wanted) in flown.items():
            out[name] = _lag_tracking(state, wanted, dt)
        out["course_vs_law_deg"] = {
            "rms": _rms(np.degrees(wrap(self.course_rad - ref[:, 0]))) if ref.size else 0.0
        }
        return out

    def environment_summary(self) -> dict:
        """The air flown in: the settings, the total wind's mean and max speed, and the
        turbulence RMS per axis (m/s)."""
        env = self.scenario.environment
        speed = np.linalg.norm(self.wind_ned_mps, axis=1)
        turb = self.turbulence_ned_mps
        return {
            "wind_ned_mps": list(env.wind_ned_mps),
            "wind_speed_mps": env.wind_speed_mps,
            "wind_from_deg": env.wind_from_deg,
            "turbulence": env.turbulence,
            "turbulence_severity": env.turbulence_severity,
            "turbulence_wind_20ft_mps": env.turbulence_wind_20ft_mps,
            "gusts": len(env.gusts),
            "total_wind_mean_mps": float(speed.mean()) if speed.size else 0.0,
            "total_wind_max_mps": float(speed.max()) if speed.size else 0.0,
            "turbulence_rms_mps": {
                axis: _rms(turb[:, k]) for k, axis in enumerate(("north", "east", "down"))
            },
        }

    def sensor_summary(self) -> dict:
        """What the sensors did: their settings and the RMS of what the law saw minus the
        truth (position m, bank / gamma / course deg, airspeed m/s)."""
        sn = self.scenario.sensors
        err = self.sensed[:, :6] - self.n
        err[:, 3:] = np.degrees(wrap(err[:, 3:]))
        return {
            "enabled": sn.enabled,
            "latency_s": sn.latency_s,
            "update_rate_hz": sn.update_rate_hz,
            "rms_error": {
                "position_m": _rms(np.linalg.norm(err[:, :3], axis=1) * self.metres_per_unit),
                "bank_deg": _rms(err[:, 3]),
                "gamma_deg": _rms(err[:, 4]),
                "course_deg": _rms(err[:, 5]),
                "airspeed_mps": _rms(self.sensed[:, 6] - self.airspeed_mps[:, 0]),
            },
        }

    def start_summary(self) -> dict:
        """The trimmed start against the scenario's: the elevation clipped into the sustained
        flight-path range, the bank into the bank limit (``clipped`` says which), and what
        the aircraft flies at its first sample."""
        asked = self.scenario.start_attitude
        initial = (self.setup or Setup.of(self.scenario, self.profile)).initial_condition
        clipped = {
            "gamma": initial.gamma_rad != asked[1],
            "bank": initial.bank_rad != wrap(np.float64(asked[0])),
        }
        return {
            "scenario_attitude_deg": np.degrees(asked).tolist(),
            "requested_gamma_deg": math.degrees(initial.gamma_rad),
            "requested_bank_deg": math.degrees(initial.bank_rad),
            "clipped": clipped,
            "trim_note": self.start_note,
            "flown_bank_deg": float(np.degrees(self.euler_rad[0, 0])),
            "flown_gamma_deg": float(np.degrees(self.gamma_rad[0])),
            "flown_course_deg": float(np.degrees(self.course_rad[0])),
            "true_airspeed_mps": float(self.airspeed_mps[0, 0]),
            "calibrated_airspeed_mps": float(self.airspeed_mps[0, 1]),
        }

    def summary(self) -> dict:
        """The flight's section of ``summary.json`` (``jsbsim``, ``envelope``, ``reduced``)."""
        d = self.distance_to_target
        env = self.profile.envelope
        s = self.scenario
        mpu = self.metres_per_unit
        clear_obs = self.clearance_obstacles.min(axis=0) if self.clearance_obstacles.size else None

        flag_time = self.flag_time()

        def finite(reduce, values: np.ndarray) -> float | None:  # None: a point mass's NaN
            values = values[np.isfinite(values)]
            return float(reduce(values)) if values.size else None

        return {
            "scenario": s.name,
            "model": self.model,
            "aircraft": self.profile.name,
            "autopilot": self.autopilot,
            "dispersion": dispersion_summary(self.profile.dispersion, self.kind),
            "law": self.law_name or s.law,
            "status": self.status,
            "detail": self.detail,
            "t_end": float(self.t[-1]),
            "duration": None if self.setup is None else self.setup.duration,
            "metres_per_unit": mpu,
            "start": self.start_summary(),
            **finish_summary(self.t, self.n, s.target_ned, s.target_azimuth, self.finish, mpu),
            "final_distance": float(d[-1]),
            "min_clearance": {
                "obstacles": [] if clear_obs is None else clear_obs.tolist(),
                "boundary": float(self.clearance_boundary.min()),
            },
            "min_clearance_m": {
                "obstacles": [] if clear_obs is None else (clear_obs * mpu).tolist(),
                "boundary": float(self.clearance_boundary.min() * mpu),
            },
            "v_metrics": v_metrics(
                self.t, self.law[:, 7], self.velocity, self.law[:, 8:11], self.reversing
            ),  # fmt: skip
            "tracking": self.tracking(),
            "translation_time": {k: v for k, v in flag_time.items() if k != "safety_override"},
            "safety": self.safety_summary(flag_time["safety_override"]),
            "max_abs_beta_deg": finite(np.max, np.degrees(np.abs(self.beta_rad))),
            "effort": self.effort(),
            "max_load_factor": finite(np.max, self.load_factor),
            "min_load_factor": finite(np.min, self.load_factor),
            "max_alpha_deg": finite(np.max, np.degrees(self.alpha_rad)),
            "max_abs_bank_deg": float(np.degrees(np.abs(self.euler_rad[:, 0]).max())),
            "altitude_change_m": float(self.geodetic[-1, 2] - self.geodetic[0, 2]),
            "environment": self.environment_summary(),
            "sensors": self.sensor_summary(),
            "translations": {
                "bank": s.flight.bank,
                "lateral": s.flight.lateral,
                "speed": "u * metres_per_unit clipped to [speed_margin * min, cruise] airspeed",
                "reversing": "fly forward at the floor speed and keep turning",
                "front_side": "nose against the motion (x > 0): fly the motion, -grad V",
                "turn_rate_cap_rps": "min(g tan(max_bank) / V_a, max_turn_rate), in the air",
                "gamma_range_deg": [
                    -float(np.degrees(env.max_descent_gamma_rad)),
                    float(np.degrees(env.max_climb_gamma_rad)),
                ],
            },
        }


def _rms(err: np.ndarray) -> float:
    err = np.asarray(err, dtype=float)
    return float(np.sqrt(np.mean(err**2))) if err.size else 0.0


def _lag_tracking(state: np.ndarray, wanted: np.ndarray, dt: float) -> dict[str, float]:
    """RMS of ``state[i + 1] - wanted[i]``, and the best delay and the RMS there."""
    if state.size < 2 or dt <= 0.0:
        return {"rms_one_step": 0.0, "lag_s": 0.0, "rms_at_lag": 0.0}
    max_lag = min(round(TRACKING_MAX_LAG_S / dt), state.size - 1)
    rms = [_rms(state[k:] - wanted[: state.size - k]) for k in range(max_lag + 1)]
    best = int(np.argmin(rms))
    return {"rms_one_step": rms[1], "lag_s": best * dt, "rms_at_lag": rms[best]}


def takeovers(flag: np.ndarray) -> int:
    """How many times a per-sample flag was raised: its runs of ``True``."""
    return int(flag[:1].sum() + np.count_nonzero(flag[1:] & ~flag[:-1]))
