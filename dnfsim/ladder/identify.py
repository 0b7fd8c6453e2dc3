"""Identification of the reduced rung's parameters from JSBSim, cached per aircraft.

``identify(profile)`` flies the manoeuvres of :mod:`fdm_bridge.step_responses` with the
profile's inner loop and fits :class:`~dnfsim.models.reduced.ReducedParams` to them by least
squares (scipy), one channel at a time:

* the energy model first (:mod:`dnfsim.ladder.energy_fit`: the drag polar, the lift curve
  and the thrust map, from the trims of :func:`fdm_bridge.trim_grid.trim_grid`): every
  manoeuvre below is simulated on it;
* bank: ``omega_b``, ``zeta_b``, the reference rate's lead, ``p_max`` and the roll
  acceleration's lag ``tau_p`` to the bank steps and the bank sweep;
* course: the turn efficiency ``eta`` (the lift's tilt, ``tan(mu) = eta tan(phi)``,
  at most 1: the coordinated turn) to the course the steady turn adds, from 10 s after the
  roll-in to the roll-out (its entry and roll-out are the other channels' business);
* flight-path angle: ``tau_gamma``, the reference slew ``gamma_dot_max``, the load
  factor's lag ``tau_n`` and the turn entry's sag per bank rate to the gamma steps (large
  and small) and the flight path in the bank manoeuvres;
* the turn entry, where the turn slips (``eta`` below ``1 - SLIP``; elsewhere ``c`` and
  ``tau_beta`` are 0): the excess load of the loop's turn compensation ``c`` and its
  wash-out ``tau_w`` to the flight path in the bank step and the turn, then the sideslip's
  lag ``tau_beta`` to the course of both;
* airspeed: ``tau_V`` to the airspeed steps and the climb beyond the envelope (where the
  throttle saturates and the energy model decides).

The residuals (RMS of model minus JSBSim, per manoeuvre and channel; the energy fit's
under ``trims``) are part of the result. Results are cached in the user cache folder,
keyed by the profile's text, the JSBSim version, the inner-loop definition it flew with
and this module's version, so a run identifies once per profile and automatically again
when any of them changes.
"""

from __future__ import annotations

import dataclasses
import hashlib
import math
import os
from dataclasses import dataclass
from pathlib import Path

import jsbsim
import numpy as np
import orjson
import platformdirs
from filelock import FileLock
from scipy.optimize import least_squares

from dnfsim.ladder.energy_fit import fit_energy
from dnfsim.models.energy import EnergyModel
from dnfsim.models.reduced import (
    ReducedLimits,
    ReducedParams,
    reduced_limits,
    simulate_response,
)
from fdm_bridge.build import inner_loop_fingerprint
from fdm_bridge.profile import AircraftProfile
from fdm_bridge.step_responses import (
    TURN_HOLD_S,
    TURN_ROLL_IN_S,
    StepResponse,
    fly_step_responses,
)
from fdm_bridge.trim_grid import TrimGrid, trim_grid

VERSION = "7"  # of the manoeuvres, the model and the fit: a change re-identifies every aircraft
CACHE_ENV = "DNFSIM_CACHE_DIR"  # overrides the cache folder
TURN_SETTLE_S = 10.0  # the turn manoeuvre's steady window starts this long after its roll-in


@dataclass(frozen=True)
class Identification:
    """Identified parameters, their residuals and what they were identified on."""

    params: ReducedParams
    residuals: dict[str, dict[str, float]]
    aircraft: str
    autopilot: str
    key: str

    def as_dict(self) -> dict:
        return {
            "params": dataclasses.asdict(self.params),
            "residuals": self.residuals,
            "aircraft": self.aircraft,
            "autopilot": self.autopilot,
            "key": self.key,
        }

    @classmethod
    def from_dict(cls, data: dict) -> Identification:
        params, energy = data["params"], data["params"]["energy"]
        energy = EnergyModel(**energy | {"thrust_n": tuple(energy["thrust_n"])})
        return cls(
            ReducedParams(**params | {"energy": energy}),
            data["residuals"],
            data["aircraft"],
            data["autopilot"],
            data["key"],
        )


@dataclass(frozen=True)
class Flown:
    """What an identification flew: the manoeuvres and the trims."""

    responses: dict[str, StepResponse]
    trims: TrimGrid


def cache_key(profile: AircraftProfile, autopilot: str) -> str:
    """What the identified parameters depend on, hashed."""
    digest = hashlib.sha256()
    for part in (
        VERSION,
        jsbsim.__version__,
        autopilot,
        profile.text,
        inner_loop_fingerprint(profile, autopilot),
    ):
        digest.update(part.encode() + b"\0")
    return digest.hexdigest()[:32]


def cache_dir() -> Path:
    """Where identified parameters are kept (``$DNFSIM_CACHE_DIR`` or the user cache)."""
    return Path(os.environ.get(CACHE_ENV) or platformdirs.user_cache_dir("dnfsim")) / "identified"


def _start(response: StepResponse) -> tuple[float, float, float]:
    return response.bank[0], response.gamma[0], response.airspeed[0]


SLIP = 0.02  # a turn efficiency below 1 - SLIP slips: its turn entry is fitted
STEADY_TURN = 4  # the channel of the course the steady turn adds (``turn_window``)


def turn_window(t: np.ndarray) -> np.ndarray:
    """The steady part of the ``turn`` manoeuvre: from :data:`TURN_SETTLE_S` after the
    roll-in to the roll-out (:mod:`fdm_bridge.step_responses`), past the entry's
    transients."""
    return (t >= TURN_ROLL_IN_S + TURN_SETTLE_S) & (t <= TURN_ROLL_IN_S + TURN_HOLD_S)


def _steady_course(t: np.ndarray, course: np.ndarray) -> np.ndarray:
    window = turn_window(t)
    return course[window] - course[window][0]


def _channels(response: StepResponse) -> tuple[np.ndarray, ...]:
    """What the model is fitted to: bank, gamma, airspeed, the course's change and the
    course the steady turn adds in its window (:func:`turn_window`)."""
    course = response.course - response.course[0]
    return (response.bank, response.gamma, response.airspeed, course,
            _steady_course(response.t, course))  # fmt: skip


def _model(params: ReducedParams, limits: ReducedLimits, response: StepResponse) -> np.ndarray:
    return simulate_response(
        params,
        limits,
        response.t,
        response.reference,
        _start(response),
        float(response.altitude[0]),
    )


def _fitted(params: ReducedParams, limits: ReducedLimits, response: StepResponse) -> tuple:
    """The model's :func:`_channels` of ``response``."""
    model = _model(params, limits, response)
    return (*model.T, _steady_course(response.t, model[:, 3]))


def fit(
    responses: dict[str, StepResponse], trims: TrimGrid, profile: AircraftProfile, autopilot: str
) -> tuple[ReducedParams, dict]:
    """The reduced parameters fitted to the trims and the manoeuvres flown by
    ``autopilot``, and the residuals (see the module docstring)."""
    energy, trim_residuals = fit_energy(trims, profile)
    p = ReducedParams(
        bank_omega_rps=2.0,
        bank_zeta=0.7,
        bank_lead=0.0,
        roll_rate_max_rps=math.radians(30.0),
        gamma_tau_s=1.0,
        gamma_rate_max_rps=profile.actuators.gamma_ref_rate_rps,
        airspeed_tau_s=5.0,
        load_tau_s=0.3,
        turn_entry_s=0.0,
        energy=energy,
    )

    def solve(names, x0, lo, hi, *channels):
        """Fit ``names`` to the ``(response, column, scale)`` channels together."""

        def f(x):
            q = dataclasses.replace(p, **dict(zip(names, x, strict=True)))
            limits = reduced_limits(profile, autopilot, q)
            return np.concatenate(
                [
                    (_fitted(q, limits, response)[column] - _channels(response)[column]) / scale
                    for response, column, scale in channels
                ]
            )

        sol = least_squares(f, x0, bounds=(lo, hi), x_scale="jac")
        return dict(zip(names, (float(v) for v in sol.x), strict=True))

    p = dataclasses.replace(
        p,
        **solve(
            ("bank_omega_rps", "bank_zeta", "bank_lead", "roll_rate_max_rps", "roll_lag_s"),
            (2.0, 0.7, 0.5, math.radians(30), 0.1),
            (0.2, 0.1, 0.0, math.radians(2), 0.0),
            (20.0, 3.0, 2.0, math.radians(300), 1.0),
            (responses["bank"], 0, math.radians(1)),
            (responses["bank_sweep"], 0, math.radians(1)),
        ),
    )
    # the lift's tilt: the course the steady turn adds in its window; at most 1, the
    # coordinated turn (a loop without rudder slips; the lift tilted beyond the bank would
    # be a skid)
    steady = (responses["turn"], STEADY_TURN, math.radians(1))
    p = dataclasses.replace(p, **solve(("turn_efficiency",), (0.9,), (0.3,), (1.0,), steady))
    # the flight path's response and the load's lag: the gamma step, and the sag of the
    # flight path in the bank step (the turn entry)
    p = dataclasses.replace(
        p,
        **solve(
            ("gamma_tau_s", "gamma_rate_max_rps", "load_tau_s", "turn_entry_s"),
            (1.0, p.gamma_rate_max_rps, 0.3, 0.05),
            (0.05, math.radians(0.2), 0.01, 0.0),
            (20.0, math.radians(60), 10.0, 2.0),
            (responses["gamma"], 1, math.radians(0.1)),
            (responses["gamma_small"], 1, math.radians(0.1)),
            (responses["bank"], 1, math.radians(0.1)),
            (responses["bank_sweep"], 1, math.radians(0.1)),
        ),
    )
    # where the turn slips: the load the loop's turn compensation adds beyond the slipping
    # turn's and its wash-out (the flight path in the bank step and in the turn), then the
    # sideslip's lag (their course)
    if p.turn_efficiency <= 1.0 - SLIP:
        p = dataclasses.replace(
            p,
            **solve(
                ("turn_excess", "excess_washout_s"), (0.5, 5.0), (0.0, 0.2), (3.0, 60.0),
                (responses["bank"], 1, math.radians(0.1)),
                (responses["turn"], 1, math.radians(0.1)),
            ),
        )  # fmt: skip
        p = dataclasses.replace(
            p,
            **solve(
                ("slip_lag_s",), (2.0,), (0.0,), (30.0,),
                (responses["turn"], 3, math.radians(1)), (responses["bank"], 3, math.radians(1)),
            ),
        )  # fmt: skip
    p = dataclasses.replace(
        p,
        **solve(
            ("airspeed_tau_s",),
            (5.0,),
            (0.2,),
            (120.0,),
            (responses["airspeed"], 2, 1.0),
            (responses["climb"], 2, 1.0),
        ),
    )
    residuals: dict[str, dict[str, float]] = {"trims": trim_residuals}
    for name, model in simulate_all(p, responses, reduced_limits(profile, autopilot, p)).items():
        response = responses[name]
        residuals[name] = {
            "bank_deg": _rms(np.degrees(model[:, 0] - response.bank)),
            "gamma_deg": _rms(np.degrees(model[:, 1] - response.gamma)),
            "airspeed_mps": _rms(model[:, 2] - response.airspeed),
            "course_deg": _rms(np.degrees(model[:, 3] - _channels(response)[3])),
        }
    return p, residuals


def _rms(x: np.ndarray) -> float:
    return float(np.sqrt(np.mean(np.square(x))))


def identify(
    profile: AircraftProfile, autopilot: str | None = None, *, use_cache: bool = True
) -> tuple[Identification, Flown | None]:
    """The identified reduced model of ``profile`` flown by ``autopilot`` (the profile's by
    default): from the cache when it holds one for the same key, else flown and fitted (and
    cached). Returns the identification and what was flown (``None`` from the cache).
    """
    from fdm_bridge import Aircraft

    with Aircraft(profile, autopilot=autopilot) as probe:
        autopilot = probe.autopilot
    key = cache_key(profile, autopilot)
    path = cache_dir() / f"{profile.name}-{key}.json"
    if use_cache and (cached := _cached(path)) is not None:
        return cached, None
    path.parent.mkdir(parents=True, exist_ok=True)
    # one process identifies a profile, the others (a batch's workers, the tests' workers)
    # wait for it and read its entry instead of flying and fitting the same 25 s again
    with FileLock(path.with_name(f"{path.name}.lock")):
        if use_cache and (cached := _cached(path)) is not None:
            return cached, None
        flown = Flown(fly_step_responses(profile, autopilot), trim_grid(profile, autopilot))
        params, residuals = fit(flown.responses, flown.trims, profile, autopilot)
        result = Identification(params, residuals, profile.name, autopilot, key)
        tmp = path.with_name(f"{path.name}.{os.getpid()}.tmp")  # readers take no lock
        tmp.write_bytes(orjson.dumps(result.as_dict(), option=orjson.OPT_INDENT_2))
        tmp.replace(path)
    return result, flown


def _cached(path: Path) -> Identification | None:
    """The cache entry at ``path``; ``None`` when there is none or it is damaged (then the
    aircraft is identified again)."""
    try:
        return Identification.from_dict(orjson.loads(path.read_bytes()))
    except (OSError, orjson.JSONDecodeError, KeyError, TypeError):
        return None


def simulate_all(
    params: ReducedParams, responses: dict[str, StepResponse], limits: ReducedLimits
) -> dict[str, np.ndarray]:
    """The model's [bank, gamma, airspeed] on each manoeuvre (what the figure draws)."""
    return {name: _model(params, limits, r) for name, r in responses.items()}
