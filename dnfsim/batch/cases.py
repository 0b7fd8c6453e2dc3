"""A batch's cases: scenarios x sweep points, checked before anything runs, and the runs the
kinematic model shares between cases.

Every sweep point is applied to every scenario here, before any case runs: a value that
makes a scenario invalid (``"navigation.k" = [3, -4]``, an unknown key, an obstacle index
out of range) is a :class:`~dnfsim.batch.file.BatchError` naming the sweep key, the value
and the scenario. (A scenario *file* that is invalid on its own stays that case's ``error``.)

Shared kinematic runs
---------------------
The kinematic model depends on the scenario alone, and on less of it than a flight does.
**Two cases share one kinematic run when their scenarios are equal once the keys the
kinematic model ignores are removed** (:func:`kinematic_key`); the first of them in case
order runs it and the others point at it (``Case.kinematic``). The kinematic model ignores

* every ``aircraft.*`` sweep key (it flies no aircraft);
* the flight's own options ``flight.bank``, ``duration``, ``guidance_rate_hz``,
  ``autopilot``, ``twin_start`` and ``lateral`` (:data:`KINEMATIC_IGNORES_FLIGHT`), but
  not the finish line (``capture_radius``, ``heading_tolerance_deg``,
  ``gamma_tolerance_deg``, ``gate_radius``, ``fly_past_s``), which judges it too;
* the whole ``[environment]``: it flies the paper's model in still air (the steady-wind
  drift is the twin of a flight, turbulence and gusts act on JSBSim), except that in wind
  it needs ``flight.metres_per_unit`` (without it the run is an error, so that stays part
  of the key);
* ``flight.metres_per_unit`` and the top-level ``seed`` unless sensor errors are on (they
  scale the errors from metres to units and seed the noise); the ``description``.

``tests/dnfsim/batch/test_batch_cases.py`` runs the kinematic model on scenarios differing
in each of these keys and checks the summaries are equal.
"""

from __future__ import annotations

import dataclasses
import re
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import tomli_w

import nav
from dnfsim.batch import generator
from dnfsim.batch.file import (
    BatchError,
    BatchSpec,
    Value,
    is_profile_key,
    overrides,
    profile_overrides,
    sweep_field,
    value_text,
)
from fdm_bridge import AircraftProfile, check_guidance_rate
from nav.environment import EnvironmentParams

KINEMATIC_IGNORES_FLIGHT = (
    "bank",
    "duration",
    "guidance_rate_hz",
    "twin_start",
    "lateral",
)
"""``[flight]`` keys that only a flight reads."""


@dataclass(frozen=True)
class Case:
    """One scenario at one sweep point.

    ``error`` is set when its scenario file is invalid; ``kinematic`` is the id of the case
    whose kinematic run this case uses (its own id when it runs it).
    """

    id: str
    scenario_index: int
    scenario: str
    params: dict[str, Value]
    text: str
    error: str | None = None
    kinematic: str = ""

    @property
    def runs_kinematic(self) -> bool:
        """This case runs the kinematic model (others with the same key point at it)."""
        return self.kinematic == self.id


def _slug(value: Any) -> str:
    if isinstance(value, list):
        value = "_".join(f"{v:g}" for v in value)
    return re.sub(r"[^A-Za-z0-9.+-]+", "_", str(value)).strip("_")


def case_ids(spec: BatchSpec, names: Sequence[str]) -> list[str]:
    """Stable readable ids: ``<scenario index>[-<file stem>][-<key><value>...]``.

    e.g. ``0007-k4-bank_coordinated``, ``0003-wind_ned_mps-5_0_0``; ``names`` are the
    scenario file stems (empty strings for generated scenarios). Sweep keys with a single
    value are left out; a key is named by its last part unless two keys share it.
    """
    short = [key.rsplit(".", 1)[1] for key in spec.sweep]
    labels = [
        None if len(values) == 1 else name if short.count(name) == 1 else key.replace(".", "_")
        for name, (key, values) in zip(short, spec.sweep.items(), strict=True)
    ]
    width = max(4, len(str(len(names) - 1)))
    ids = []
    for i, name in enumerate(names):
        for point in spec.sweep_points():
            parts = [f"{i:0{width}d}", _slug(name)]
            parts += [
                f"{label}{'_' if isinstance(v, str | list) else ''}{_slug(v)}"
                for label, v in zip(labels, point.values(), strict=True)
                if label is not None
            ]
            ids.append("-".join(p for p in parts if p))
    return ids


def prepare_cases(spec: BatchSpec) -> list[Case]:
    """Expand scenarios x sweep points (generating or loading the scenarios), check every
    sweep point on every scenario, and decide the shared kinematic runs.

    Raises
    ------
    BatchError
        A sweep value makes a scenario invalid (the message names the key, the value and the
        scenario), or the generator cannot place a field.
    """
    points = spec.sweep_points()
    if spec.generator is not None:
        seed = spec.seed if spec.seed is not None else 0
        scenarios = generator.generate(spec.generator, seed, spec.name, str(spec.path))
        bases = [(s, "", "", None) for s in scenarios]
    else:
        bases = [_load(path, bool(spec.profiles)) for path in spec.scenario_files]
    ids = iter(case_ids(spec, [stem for _, stem, _, _ in bases]))
    cases: list[Case] = []
    owners: dict[str, str] = {}
    for index, (base, stem, text, error) in enumerate(bases):
        for point in points:
            case_id = next(ids)
            if base is None:
                cases.append(Case(case_id, index, stem, point, text, error, case_id))
                continue
            scenario = _apply(spec, base, point)
            owner = owners.setdefault(kinematic_key(scenario), case_id)
            text = tomli_w.dumps(scenario.to_dict())
            cases.append(Case(case_id, index, scenario.name, point, text, None, owner))
    return cases


def _apply(spec: BatchSpec, base: nav.Scenario, point: dict[str, Value]) -> nav.Scenario:
    """``base`` at a sweep point; an invalid result names the key (or the combination).
    With a flown model, the guidance rate must be one JSBSim flies
    (:func:`fdm_bridge.check_guidance_rate`)."""

    def at(values: dict[str, Value]) -> nav.Scenario:
        scenario = base.with_overrides(**overrides(values))
        if spec.profiles:
            check_guidance_rate(scenario)
        return scenario

    try:
        return at(point)
    except nav.InputError as err:
        problem = err
    try:
        at({})
    except nav.InputError as err:  # a generated scenario, wrong before any sweep value
        raise BatchError(str(err)) from None
    scenario_keys = [k for k in point if not is_profile_key(k)]
    for key in scenario_keys:  # the one key that is wrong on its own, if there is one
        try:
            at({key: point[key]})
        except nav.InputError as err:
            raise BatchError(
                f"{spec.path}: {sweep_field(key)} = {value_text(point[key])}: {err}"
            ) from None
    combination = ", ".join(f"{k} = {value_text(point[k])}" for k in scenario_keys)
    raise BatchError(f"{spec.path}: sweep: {combination} together: {problem}")


def _load(path: Path, flown: bool) -> tuple[nav.Scenario | None, str, str, str | None]:
    """``(scenario, stem, text, error)``: scenario ``None`` with the error if it does not load
    (or, ``flown``, if JSBSim cannot fly its guidance rate)."""
    try:
        scenario = nav.load_scenario(path)
        if flown:
            check_guidance_rate(scenario)
        return scenario, path.stem, "", None
    except nav.InputError as err:
        try:
            text = path.read_text()
        except (OSError, UnicodeDecodeError):
            text = ""
        return None, path.stem, text, str(err)


def kinematic_key(scenario: nav.Scenario) -> str:
    """What the kinematic model's run depends on (see the module docstring): the scenario
    with the keys it ignores reset, as an exact text (``repr`` round-trips floats)."""
    sensors = scenario.sensors.enabled
    flight = scenario.flight
    defaults = nav.FlightParams()
    flight = dataclasses.replace(
        flight,
        **{key: getattr(defaults, key) for key in KINEMATIC_IGNORES_FLIGHT},
        metres_per_unit=flight.metres_per_unit if sensors else None,
    )
    unscaled_wind = scenario.environment.has_wind and not scenario.flight.metres_per_unit
    reduced = dataclasses.replace(
        scenario,
        flight=flight,
        environment=EnvironmentParams(),
        seed=scenario.seed if sensors and scenario.sensors.seed is None else None,
        description="",
        source="",
        text="",
    )
    return f"{reduced!r} unscaled_wind={unscaled_wind}"


def kinematic_ignores(spec: BatchSpec, cases: Sequence[Case]) -> list[str]:
    """The swept keys (with more than one value) along which the kinematic model's runs are
    shared: changing only that key never changes which kinematic run a case uses."""
    ignored = []
    for key in spec.sweep:
        if len(spec.sweep[key]) < 2:
            continue
        groups: dict[tuple, set[str]] = {}
        for case in cases:
            if case.error is not None:
                continue
            rest = tuple(value_text(v) for k, v in case.params.items() if k != key)
            groups.setdefault((case.scenario_index, rest), set()).add(case.kinematic)
        if all(len(owners) == 1 for owners in groups.values()):
            ignored.append(key)
    return ignored


def case_profile(spec: BatchSpec, model: str, case: Case) -> AircraftProfile:
    """The aircraft profile ``model`` flies on ``case`` (its ``aircraft.*`` keys applied)."""
    profile = spec.profiles[model]
    changes = profile_overrides(case.params)
    return profile.with_overrides(changes, where=f"{spec.path}: {case.id}") if changes else profile
