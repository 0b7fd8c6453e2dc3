"""The manoeuvres a reduced-order model of the closed-loop aircraft is identified from,
flown on JSBSim with the profile's own inner loop (:mod:`dnfsim.ladder.identify` fits them).

Each manoeuvre starts trimmed at the profile's trim point and writes the inner loop's
references at the guidance rate (bank flown directly, as the guidance adapter does):

* ``bank`` -- wings level, then +30 deg, -30 deg, 0 (8 s each);
* ``bank_sweep`` -- what guidance asks of the bank loop: ramps at 10, 20 and 5 deg/s
  between 0 and +-40 deg, steps of +-10 deg, a sine of 25 deg over 6 s (the reference
  written at every sample);
* ``gamma`` -- level, then +gamma_1, -gamma_1, 0 (12 s each), gamma_1 = 60 % of the
  profile's sustained climb;
* ``gamma_small`` -- level, then +1.5 deg, -1.5 deg, 0 (15 s each): the loop's response to
  the small corrections guidance asks most of the time;
* ``airspeed`` -- +5 m/s, then -5 m/s from the trim airspeed (25 s each);
* ``turn`` -- wings level, then the envelope's bank for 30 s, then wings level for 20 s:
  the steady turn's rate (an aircraft whose loop does not coordinate the turn slips and
  turns slower than ``g tan(phi) / V``) and the flight path's slow recovery after the
  entry and the roll-out;
* ``climb`` -- a climb beyond what the aircraft sustains (the sustained climb + 4 deg) at
  the trim airspeed for 40 s: the throttle saturates, and the aircraft shows the airspeed
  it can actually hold.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from fdm_bridge.aircraft import Aircraft
from fdm_bridge.frames import GeoReference
from fdm_bridge.profile import AircraftProfile
from fdm_bridge.trim import InitialCondition

GUIDANCE_HZ = 20.0
TURN_ROLL_IN_S, TURN_HOLD_S = 2.0, 30.0  # the ``turn`` manoeuvre: wings level, then banked


@dataclass(frozen=True)
class StepResponse:
    """One manoeuvre at the guidance rate (SI, rad).

    ``reference`` is the (N, 4) references written at each sample, held until the next:
    [gamma, bank, true airspeed, unused 0]; the other arrays are the aircraft's state at
    the samples.
    """

    name: str
    t: np.ndarray
    reference: np.ndarray
    bank: np.ndarray
    gamma: np.ndarray
    airspeed: np.ndarray
    calibrated_airspeed: np.ndarray
    course: np.ndarray
    altitude: np.ndarray
    throttle: np.ndarray


def _bank_sweep(v0: float) -> list[tuple[float, tuple]]:
    """The ``bank_sweep`` manoeuvre's segments, one per guidance sample."""
    dt = 1.0 / GUIDANCE_HZ
    b = math.radians
    # (duration s, bank at its start, bank at its end): ramps and holds
    pieces = [(2.0, 0, 0), (4.0, 0, 40), (4.0, 40, 40), (4.0, 40, -40), (4.0, -40, -40),
              (8.0, -40, 0), (3.0, 0, 0), (4.0, 10, 10), (4.0, -10, -10), (3.0, 0, 0)]  # fmt: skip
    banks: list[float] = []
    for duration, start, end in pieces:
        n = round(duration * GUIDANCE_HZ)
        banks += [b(start + (end - start) * (i + 1) / n) for i in range(n)]
    n = round(12.0 * GUIDANCE_HZ)
    banks += [b(25.0) * math.sin(2.0 * math.pi * i * dt / 6.0) for i in range(n)]
    return [(dt, (0.0, bank, v0)) for bank in banks]


def _schedule(profile: AircraftProfile, v0: float) -> dict[str, list[tuple[float, tuple]]]:
    """(duration s, (gamma, bank, airspeed)) segments of each manoeuvre."""
    g1 = 0.6 * profile.envelope.max_climb_gamma_rad
    b1 = math.radians(30.0)
    small = math.radians(1.5)
    beyond = profile.envelope.max_climb_gamma_rad + math.radians(4.0)
    return {
        "bank": [
            (2.0, (0.0, 0.0, v0)),
            (8.0, (0.0, b1, v0)),
            (8.0, (0.0, -b1, v0)),
            (8.0, (0.0, 0.0, v0)),
        ],
        "bank_sweep": _bank_sweep(v0),
        "gamma": [
            (2.0, (0.0, 0.0, v0)),
            (12.0, (g1, 0.0, v0)),
            (12.0, (-g1, 0.0, v0)),
            (12.0, (0.0, 0.0, v0)),
        ],
        "gamma_small": [
            (2.0, (0.0, 0.0, v0)),
            (15.0, (small, 0.0, v0)),
            (15.0, (-small, 0.0, v0)),
            (15.0, (0.0, 0.0, v0)),
        ],
        "airspeed": [
            (2.0, (0.0, 0.0, v0)),
            (25.0, (0.0, 0.0, v0 + 5.0)),
            (25.0, (0.0, 0.0, v0 - 5.0)),
        ],
        "turn": [
            (TURN_ROLL_IN_S, (0.0, 0.0, v0)),
            (TURN_HOLD_S, (0.0, profile.envelope.max_bank_rad, v0)),
            (20.0, (0.0, 0.0, v0)),
        ],
        "climb": [(2.0, (0.0, 0.0, v0)), (40.0, (beyond, 0.0, v0))],
    }


def fly_step_responses(
    profile: AircraftProfile, autopilot: str | None = None
) -> dict[str, StepResponse]:
    """Fly every manoeuvre of the module docstring; ``{name: StepResponse}``."""
    out: dict[str, StepResponse] = {}
    with Aircraft(profile, autopilot=autopilot) as aircraft:
        steps = round(1.0 / (GUIDANCE_HZ * aircraft.dt_s))
        initial = InitialCondition(ref=GeoReference(h_m=profile.trim.altitude_m))
        v0 = aircraft.start(initial).airspeed_mps
        for name, segments in _schedule(profile, v0).items():
            s0 = aircraft.start(initial)
            rows, refs = [], []
            for duration, (gamma, bank, airspeed) in segments:
                for _ in range(round(duration * GUIDANCE_HZ)):
                    s = aircraft.state()
                    rows.append(
                        (
                            s.t_s,
                            s.euler_rad[0],
                            s.gamma_rad,
                            s.airspeed_mps,
                            s.calibrated_airspeed_mps,
                            s.course_rad,
                            s.h_msl_m,
                            s.surfaces.throttle,
                        )
                    )
                    refs.append((gamma, bank, airspeed, 0.0))
                    aircraft.set_references(s0.course_rad, gamma, bank, airspeed, False)
                    aircraft.run(steps)
            a = np.array(rows)
            out[name] = StepResponse(
                name,
                a[:, 0] - a[0, 0],
                np.array(refs),
                a[:, 1],
                a[:, 2],
                a[:, 3],
                a[:, 4],
                np.unwrap(a[:, 5]),
                a[:, 6],
                a[:, 7],
            )
    return out
