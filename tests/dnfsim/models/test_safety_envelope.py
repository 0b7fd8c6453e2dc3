"""The proposition of docs/safety.md on the envelope rung itself (``dnfsim.models.envelope``:
the guidance adapter's references flown at once): a law blind to the obstacles, flown
under the layer, never comes closer to an obstacle than the margin less the loiter's
tracking bound and half a period's path, on seeded random fields and on cluttered.toml
(where the layer used to collide: the turn lag's drift, evaluated at a bank the envelope
leaves in one sample, and a prediction of the law's own course rate, which the adapter
does not fly); with sensor errors, the true clearance against what the premise measured on
the truth promises."""

from __future__ import annotations

import numpy as np
import pytest

import nav
from dnfsim.models.envelope import fly_envelope
from fdm_bridge import load_profile
from fdm_bridge.setup import Setup
from nav.safe_law import SafeLaw, loiter_offset
from nav.sensors import PERFECT
from tests.conftest import SCENARIOS
from tests.nav.test_safety import random_field

AIRCRAFT = ("c172p", "J3Cub", "t6texan2", "f16")
SLACK = 0.1  # units: the envelope's loiter bound (<= 0.03 measured) plus half a period's path


def fly(scenario: nav.Scenario, aircraft: str, law: str):
    """``law`` under the layer on the envelope rung of ``aircraft`` (the profile's margin):
    (flight, law, margin)."""
    setup = Setup.of(nav.with_settings(scenario, ["control.safety=backup"]),
                     load_profile(aircraft))  # fmt: skip
    safe = setup.make_law(law, "envelope")
    assert isinstance(safe, SafeLaw) and safe.filter.turn_lag == 0.0
    return fly_envelope(setup, safe), safe, setup.safety_margin


def check(flight, law: SafeLaw, margin: float) -> None:
    """The proposition's conclusion and its premise A6 (the one-step loss within the closed
    form bound the filter holds back)."""
    assert flight.status not in ("collision", "boundary", "ground"), flight.detail
    assert flight.clearance_obstacles.min(initial=margin) > margin - SLACK
    assert flight.clearance_boundary.min() > margin - SLACK
    start_down = flight.p_ned_m[0, 2] / flight.metres_per_unit
    assert law.delta_step <= law.filter.step_bound(start_down) + 0.05
    assert law.delta_loiter < SLACK


@pytest.fixture(scope="module")
def paper() -> nav.Scenario:
    return nav.load_scenario(SCENARIOS / "paper.toml")


@pytest.mark.parametrize("seed", range(8))
def test_blind_pursuit_never_enters_an_inflated_obstacle_on_random_fields(paper, seed):
    """Seeded random fields (five obstacles on the line from the start to the target), each
    on one of the four aircraft in turn; pure pursuit alone hits every one."""
    field = nav.with_settings(random_field(seed, paper, 30.0), ["flight.duration=150"])
    aircraft = AIRCRAFT[seed % len(AIRCRAFT)]
    setup = Setup.of(field, load_profile(aircraft))
    assert fly_envelope(setup, setup.make_law("pure-pursuit", "envelope")).status == "collision"
    flight, law, margin = fly(field, aircraft, "pure-pursuit")
    check(flight, law, margin)
    assert law.overrides > 0


@pytest.mark.parametrize("aircraft", AIRCRAFT)
def test_cluttered_is_flown_without_a_collision_by_every_law(aircraft):
    s = nav.load_scenario(SCENARIOS / "cluttered.toml")
    for law_name in ("pure-pursuit", "dnf", "dnf-fixedwing"):
        flight, law, margin = fly(s, aircraft, law_name)
        check(flight, law, margin)


SENSORS = ["sensors.position_sigma_m=5.0", "sensors.attitude_sigma_deg=0.5",
           "sensors.course_sigma_deg=1.0", "sensors.airspeed_sigma_mps=0.5",
           "sensors.latency_s=0.2"]  # fmt: skip
"""The suite's ``sensors`` family: what the law and the layer see."""


def sensed_field(paper: nav.Scenario, seed: int) -> nav.Scenario:
    return nav.with_settings(random_field(seed, paper, 30.0), ["flight.duration=150", *SENSORS])


@pytest.mark.parametrize("seed", range(4))
def test_with_sensor_errors_the_truth_keeps_the_promised_clearance(paper, seed):
    """The layer reads the sensed state: inflated by the sensors' bound, it keeps the true
    clearance above what the premise measured on the truth promises (docs/safety.md, A8)."""
    flight, law, margin = fly(sensed_field(paper, seed), "c172p", "pure-pursuit")
    m = flight.safety_measured
    assert m["sensing_inflation"] == law.filter.sensing_inflation > 0.5
    error = np.linalg.norm(flight.n[:, :3] - flight.sensed[:, :3], axis=1).max()
    assert m["sensing_error"] == pytest.approx(error, rel=1e-12) and error > 0.3
    truth = max(loiter_offset(b, flight.n[k + 1]) for k, b in law.flown if k + 1 < len(flight.n))
    assert m["delta_loiter"] == pytest.approx(truth, rel=1e-12)  # the truth's, not the sensed
    spent = m["delta_step_excess"] + max(m["delta_loiter"], m["sensing_error"]) + m["sample_gap"]
    assert m["premise_held"] and margin + m["sensing_inflation"] > spent
    assert flight.status not in ("collision", "boundary", "ground"), flight.detail
    assert flight.clearance_obstacles.min() > margin + m["sensing_inflation"] - spent


def test_without_the_sensing_allowance_the_same_field_collides(paper, monkeypatch):
    """The same field and noise with the layer blind to its sensors (the layer of before):
    blind pursuit hits an obstacle, and the premise measured on the truth says it failed."""
    monkeypatch.setattr(Setup, "sensing_bound", property(lambda self: PERFECT))
    flight, _, _ = fly(sensed_field(paper, 0), "c172p", "pure-pursuit")
    assert flight.status == "collision"
    assert flight.safety_measured["premise_held"] is False
