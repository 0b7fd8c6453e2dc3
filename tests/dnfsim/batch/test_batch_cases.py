"""The kinematic model runs once per distinct kinematic scenario: the rule
(:func:`dnfsim.batch.cases.kinematic_key`) checked against real runs, and counted in a batch."""

from __future__ import annotations

from pathlib import Path

import pytest

import nav
from dnfsim.batch import run_batch
from dnfsim.batch.cases import kinematic_key
from dnfsim.batch.rows import load_rows
from dnfsim.jsonio import read_json
from dnfsim.runner import run_case
from tests.dnfsim.batch.batch_folder import batch_folder, short_paper

pytestmark = pytest.mark.jsbsim  # flies JSBSim (`make test-fast` leaves it out)

ROOT = Path(__file__).resolve().parents[3]


@pytest.fixture(scope="module")
def base() -> nav.Scenario:
    return nav.load_scenario(ROOT / "scenarios" / "paper.toml").with_overrides(
        simulation={"duration": 20.0}, flight={"metres_per_unit": 36.0}
    )


def _kinematic(scenario: nav.Scenario, folder: Path) -> dict:
    return run_case(scenario, "kinematic", folder, log=False)


IGNORED = [
    {"flight": {"bank": "paper"}},
    {"flight": {"duration": 33.0}},
    {"flight": {"guidance_rate_hz": 10.0}},
    {"flight": {"twin_start": "flown"}},
    {"flight": {"lateral": "plain"}},
    {"flight": {"metres_per_unit": 50.0}},  # no sensor errors: nothing is in metres
    {"environment": {"wind_speed_mps": 10.0, "wind_from_deg": 90.0}},
    {"environment": {"turbulence": "moderate", "turbulence_seed": 5}},
    {"environment": {"gusts": [{"start_s": 1.0, "ramp_s": 1.0, "decay_s": 1.0,
                                "magnitude_mps": 5.0, "direction": [0, 1, 0]}]}},
    {"": {"seed": 99, "description": "another"}},
]  # fmt: skip
RELEVANT = [
    {"flight": {"capture_radius": 3.0}},
    {"flight": {"heading_tolerance_deg": 40.0}},
    {"flight": {"gamma_tolerance_deg": 20.0}},
    {"flight": {"gate_radius": 8.0}},
    {"flight": {"fly_past_s": 10.0}},
    {"navigation": {"k": 5.0}},
    {"control": {"law": "pure-pursuit"}},
    {"sensors": {"position_sigma_m": 20.0}},
]


@pytest.mark.parametrize("change", IGNORED, ids=lambda c: str(c)[:60])
def test_keys_the_kinematic_model_ignores_change_nothing(base, tmp_path, change):
    other = base.with_overrides(**change)
    assert kinematic_key(other) == kinematic_key(base)
    assert _kinematic(other, tmp_path / "b") == _kinematic(base, tmp_path / "a")


@pytest.mark.parametrize("change", RELEVANT, ids=lambda c: str(c)[:60])
def test_keys_the_kinematic_model_reads_are_in_its_key(base, tmp_path, change):
    other = base.with_overrides(**change)
    assert kinematic_key(other) != kinematic_key(base)
    assert _kinematic(other, tmp_path / "b") != _kinematic(base, tmp_path / "a")


def test_with_sensor_errors_scale_and_seed_count(base, tmp_path):
    noisy = base.with_overrides(sensors={"position_sigma_m": 20.0})
    for change in ({"flight": {"metres_per_unit": 50.0}}, {"": {"seed": 99}}):
        other = noisy.with_overrides(**change)
        assert kinematic_key(other) != kinematic_key(noisy)
        assert _kinematic(other, tmp_path / "b") != _kinematic(noisy, tmp_path / "a")


def test_wind_without_a_scale_is_not_shared_with_calm(tmp_path):
    # the kinematic model flies still air, but without flight.metres_per_unit a windy
    # scenario is an error for it: it must not borrow the calm case's run
    calm = nav.load_scenario(ROOT / "scenarios" / "paper.toml")
    assert calm.flight.metres_per_unit is None
    windy = calm.with_overrides(environment={"wind_speed_mps": 5.0, "wind_from_deg": 0.0})
    assert kinematic_key(windy) != kinematic_key(calm)
    with pytest.raises(nav.InputError, match="metres_per_unit"):
        _kinematic(windy, tmp_path)


def test_a_batch_runs_and_lists_each_kinematic_run_once(tmp_path):
    batch = batch_folder(
        tmp_path,
        'name = "dedupe"\nmodels = ["kinematic", "jsbsim:c172p"]\nscenarios = ["paper.toml"]\n'
        '[sweep]\n"navigation.k" = [4, 5]\n"flight.bank" = ["coordinated", "paper"]\n'
        '"aircraft.gains.bank_kp" = [1.2, 1.5]\n',
        {"paper.toml": short_paper(5.0)},
    )
    out = tmp_path / "out"
    summary = run_batch(batch, out, workers=2, progress=False, logs=False)
    # 8 cases: 8 flights, and one kinematic run per value of k
    assert summary.total == summary.ran == 10 and summary.errors == 0
    ran = sorted(p.parent.parent.name for p in out.glob("cases/*/kinematic/result.json"))
    assert ran == ["0000-paper-k4-bank_coordinated-bank_kp1.2",
                   "0000-paper-k5-bank_coordinated-bank_kp1.2"]  # fmt: skip
    manifest = read_json(out / "batch.json")
    assert manifest["kinematic_ignores"] == ["flight.bank", "aircraft.gains.bank_kp"]
    owners = {c["id"]: c["kinematic"] for c in manifest["cases"]}
    assert len(set(owners.values())) == 2
    assert all(owner.split("-")[2] == case.split("-")[2] for case, owner in owners.items())
    _, rows = load_rows(out)
    kinematic = [r for r in rows if r["model"] == "kinematic"]
    assert len(kinematic) == 2 and [r["navigation.k"] for r in kinematic] == [4, 5]
    assert all(r["flight.bank"] is None and r["aircraft.gains.bank_kp"] is None
               for r in kinematic)  # fmt: skip
    assert [r["shared_by_cases"] for r in kinematic] == [4, 4]
    flights = [r for r in rows if r["model"] == "jsbsim:c172p"]
    assert len(flights) == 8 and {r["kinematic_case"] for r in flights} == set(ran)
    assert sum(summary.counts["kinematic"].values()) == 2  # counted once too
