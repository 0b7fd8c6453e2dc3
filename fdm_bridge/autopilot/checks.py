"""Checks of an inner loop on JSBSim: step responses, bank reversals, the climbing turn and
level flight held in turbulence.

Each check starts the aircraft trimmed in level flight at a calibrated airspeed (the
floor speed of the guidance or the cruise speed), writes references the way the closed
loop does (course gain off: the bank is flown directly) and records the response at
20 Hz. Results are data (:class:`Response`); tests assert on them, ``dnfsim climb-table``
draws them.

Metrics: rise time 10 % -> 90 % of the step, overshoot = the peak beyond the step in
percent of the step, steady error = |mean over the last 3 s - the step's end|.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from fdm_bridge.aircraft import KT_TO_MPS, Aircraft
from fdm_bridge.frames import GeoReference
from fdm_bridge.profile import AircraftProfile
from fdm_bridge.trim import InitialCondition

SAMPLE_STEPS = 6  # 20 Hz on a 120 Hz JSBSim
SPEED_MARGIN = 1.2  # the guidance's floor speed: this times the 45-deg-bank stall speed
STEADY_WINDOW_S = 3.0
BANK_STEP_RAD = math.radians(30.0)
GAMMA_STEP_RAD = math.radians(3.0)
AIRSPEED_STEP_MPS = 10.0 * KT_TO_MPS  # calibrated
REVERSAL_BANK_RAD = math.radians(35.0)
STEP_WINDOW_S = {"bank": 20.0, "gamma": 20.0, "airspeed": 30.0, "reversal": 20.0}
STEPS = tuple(STEP_WINDOW_S)
TURBULENCE_HOLD_S = 60.0


def floor_airspeed_mps(profile: AircraftProfile) -> float:
    """The guidance's lowest calibrated airspeed: 1.2 times the level minimum speed scaled
    to the largest bank, ``1.2 * v_min / sqrt(cos(max_bank))``."""
    env = profile.envelope
    return SPEED_MARGIN * env.min_airspeed_mps / math.sqrt(math.cos(env.max_bank_rad))


@dataclass(frozen=True)
class Response:
    """One check flown: the time series (SI, rad) and the metrics of its step.

    ``value`` is the stepped quantity (bank, gamma or true airspeed; the bank for a
    reversal and the climbing turn); ``step`` its start and end. Metrics of a reversal
    are those of the second half (the reversal), of a climbing turn the whole flight.
    """

    kind: str
    autopilot: str
    calibrated_airspeed_mps: float
    t_s: np.ndarray
    reference: np.ndarray
    value: np.ndarray
    bank_rad: np.ndarray
    gamma_rad: np.ndarray
    airspeed_mps: np.ndarray
    calibrated_mps: np.ndarray
    altitude_m: np.ndarray
    alpha_rad: np.ndarray
    beta_rad: np.ndarray
    load_factor: np.ndarray
    throttle: np.ndarray
    elevator: np.ndarray
    step: tuple[float, float]
    max_throttle: float
    stalled_at_s: float | None = None

    def _after(self) -> np.ndarray:
        return self.t_s >= (self.t_s[-1] / 2 if self.kind == "reversal" else 0.0)

    @property
    def rise_s(self) -> float:
        """10 % -> 90 % of the step (inf if it never gets to 90 %)."""
        y0, y1 = self.step
        keep = self._after()
        t, frac = self.t_s[keep], (self.value[keep] - y0) / (y1 - y0)
        if frac.max() < 0.9:
            return math.inf
        return float(t[np.argmax(frac >= 0.9)] - t[np.argmax(frac >= 0.1)])

    @property
    def overshoot_pct(self) -> float:
        y0, y1 = self.step
        frac = (self.value[self._after()] - y0) / (y1 - y0)
        return max(0.0, float(frac.max()) - 1.0) * 100.0

    @property
    def steady_error(self) -> float:
        """In the step's unit (rad, m/s)."""
        tail = self.t_s > self.t_s[-1] - STEADY_WINDOW_S
        return abs(float(np.mean(self.value[tail])) - self.step[1])

    @property
    def altitude_change_m(self) -> float:
        """Largest |altitude - start| (a pure airspeed step should hold altitude)."""
        return float(np.abs(self.altitude_m - self.altitude_m[0]).max())

    @property
    def airspeed_change_mps(self) -> float:
        """Largest |true airspeed - start| (a pure climb step should hold the speed)."""
        return float(np.abs(self.airspeed_mps - self.airspeed_mps[0]).max())

    @property
    def max_beta_rad(self) -> float:
        return float(np.abs(self.beta_rad[self._after()]).max())

    @property
    def full_throttle_s(self) -> float:
        """Time with the throttle within 0.5 % of its cap."""
        dt = float(self.t_s[1] - self.t_s[0])
        return float(np.count_nonzero(self.throttle >= 0.995 * self.max_throttle)) * dt


def _start(profile: AircraftProfile, autopilot: str, cas_mps: float) -> tuple[Aircraft, object]:
    at = profile.with_overrides({"trim.calibrated_airspeed_kts": cas_mps / KT_TO_MPS})
    aircraft = Aircraft(at, autopilot=autopilot)
    try:
        state = aircraft.start(InitialCondition(ref=GeoReference(h_m=profile.trim.altitude_m)))
    except BaseException:
        aircraft.close()
        raise
    return aircraft, state


def _held(s0, gamma_rad: float = 0.0, bank_rad: float = 0.0) -> dict:
    """References holding the start's course and airspeed at this flight-path angle and
    bank (the course loop off)."""
    return {
        "course_rad": s0.course_rad,
        "gamma_rad": gamma_rad,
        "bank_rad": bank_rad,
        "airspeed_mps": s0.airspeed_mps,
        "course_gain_enabled": False,
    }


def _fly(aircraft: Aircraft, s0, kind: str, seconds: float, refs, changes, cas_mps, stop_alpha):
    """Fly ``seconds`` writing ``refs`` (updated by ``changes[k]`` at sample k); returns the
    :class:`Response` (``stop_alpha``: end at the first alpha beyond it)."""
    env = aircraft.profile.envelope
    n = round(seconds / (SAMPLE_STEPS * aircraft.dt_s))
    cols = {
        k: np.empty(n)
        for k in (
            "t",
            "ref",
            "bank",
            "gamma",
            "v",
            "cas",
            "h",
            "alpha",
            "beta",
            "nz",
            "thr",
            "elev",
        )
    }
    stalled = None
    key = {"bank": "bank_rad", "reversal": "bank_rad", "climbing_turn": "bank_rad"}.get(
        kind, "gamma_rad" if kind in ("gamma", "turbulence") else "airspeed_mps"
    )
    count = n
    for k in range(n):
        refs.update(changes.get(k, {}))
        aircraft.set_references(**refs)
        aircraft.run(SAMPLE_STEPS)
        s = aircraft.state()
        row = (s.t_s - s0.t_s, refs[key], s.euler_rad[0], s.gamma_rad, s.airspeed_mps,
               s.calibrated_airspeed_mps, s.h_msl_m, s.alpha_rad, s.beta_rad, s.load_factor,
               s.surfaces.throttle, s.surfaces.elevator)  # fmt: skip
        for col, x in zip(cols.values(), row, strict=True):
            col[k] = x
        if stop_alpha and s.alpha_rad > env.max_alpha_rad:
            stalled, count = s.t_s - s0.t_s, k + 1
            break
    c = {name: col[:count] for name, col in cols.items()}
    value = {"bank_rad": c["bank"], "gamma_rad": c["gamma"], "airspeed_mps": c["v"]}[key]
    start = {"bank_rad": 0.0, "gamma_rad": 0.0, "airspeed_mps": s0.airspeed_mps}[key]
    end = refs[key]
    if kind == "reversal":
        start = -end
    return Response(
        kind=kind,
        autopilot=aircraft.autopilot,
        calibrated_airspeed_mps=cas_mps,
        t_s=c["t"],
        reference=c["ref"],
        value=value,
        bank_rad=c["bank"],
        gamma_rad=c["gamma"],
        airspeed_mps=c["v"],
        calibrated_mps=c["cas"],
        altitude_m=c["h"],
        alpha_rad=c["alpha"],
        beta_rad=c["beta"],
        load_factor=c["nz"],
        throttle=c["thr"],
        elevator=c["elev"],
        step=(start, end),
        max_throttle=aircraft.profile.actuators.max_throttle,
        stalled_at_s=stalled,
    )


def step_response(
    profile: AircraftProfile, autopilot: str, kind: str, calibrated_airspeed_mps: float
) -> Response:
    """One step of :data:`STEPS` from trimmed level flight at this airspeed: ``bank`` 0 ->
    30 deg, ``gamma`` 0 -> 3 deg, ``airspeed`` +10 kt (calibrated, flown as true airspeed),
    ``reversal`` +35 deg of bank, then -35 deg after half of the window."""
    aircraft, s0 = _start(profile, autopilot, calibrated_airspeed_mps)
    with aircraft:
        refs = _held(s0)
        changes: dict[int, dict] = {}
        window = STEP_WINDOW_S[kind]
        if kind == "bank":
            refs["bank_rad"] = BANK_STEP_RAD
        elif kind == "gamma":
            refs["gamma_rad"] = GAMMA_STEP_RAD
        elif kind == "airspeed":
            tas_per_cas = s0.airspeed_mps / s0.calibrated_airspeed_mps
            refs["airspeed_mps"] = s0.airspeed_mps + AIRSPEED_STEP_MPS * tas_per_cas
        elif kind == "reversal":
            refs["bank_rad"] = REVERSAL_BANK_RAD
            half = round(window / 2 / (SAMPLE_STEPS * aircraft.dt_s))
            changes[half] = {"bank_rad": -REVERSAL_BANK_RAD}
        else:
            raise ValueError(f"unknown step {kind!r}: one of {', '.join(STEPS)}")
        return _fly(aircraft, s0, kind, window, refs, changes, calibrated_airspeed_mps, False)


def climbing_turn(
    profile: AircraftProfile,
    autopilot: str,
    gamma_rad: float,
    bank_rad: float,
    calibrated_airspeed_mps: float,
    seconds: float,
) -> Response:
    """Ask a climb at ``gamma_rad`` in a ``bank_rad`` turn at this airspeed (also its
    reference, as true airspeed) from trimmed level flight; ends early at the first alpha
    above the profile's ``max_alpha`` (the ``stall`` status; :attr:`Response.stalled_at_s`).
    """
    aircraft, s0 = _start(profile, autopilot, calibrated_airspeed_mps)
    with aircraft:
        refs = _held(s0, gamma_rad, bank_rad)
        return _fly(aircraft, s0, "climbing_turn", seconds, refs, {}, calibrated_airspeed_mps, True)


def turbulent_hold(
    profile: AircraftProfile,
    autopilot: str,
    severity: int,
    seed: int,
    calibrated_airspeed_mps: float,
    seconds: float = TURBULENCE_HOLD_S,
) -> Response:
    """Hold trimmed level flight (the start's course, gamma 0, bank 0, the trim airspeed)
    in Milspec Dryden turbulence of ``severity`` (JSBSim's 3 light, 4 moderate) with this
    ``seed``: what the loop does with air it cannot predict (``value``: gamma; the load
    factor's spread is the measure, an inner loop should not add to what the air does)."""
    aircraft, s0 = _start(profile, autopilot, calibrated_airspeed_mps)
    with aircraft:
        aircraft.start_turbulence(severity, 0.0, seed)
        refs = _held(s0)
        return _fly(aircraft, s0, "turbulence", seconds, refs, {}, calibrated_airspeed_mps, True)
