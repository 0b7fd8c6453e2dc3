"""The safety layer's premise as each flight measures it (:meth:`nav.safe_law.SafeLaw.measured`,
docs/safety.md "Wiring"): its terms against the filter's own functions, the proposition's
condition, and the record in ``summary.json`` and in the log (read back from ``run.mcap``)."""

from __future__ import annotations

import pytest

import nav
from dnfsim.log.reader import load_run
from dnfsim.models.envelope import fly_envelope
from dnfsim.runner import run_case
from fdm_bridge import load_profile
from fdm_bridge.setup import Setup
from nav.safe_law import SafeLaw, loiter_offset, measured_premise, one_step_loss
from tests.conftest import SCENARIOS

BACKUP = ["control.safety=backup"]


@pytest.fixture(scope="module")
def paper():
    return nav.load_scenario(SCENARIOS / "paper.toml")


class Recording(SafeLaw):
    """The layer, keeping every state it was called with and the loiter it then held."""

    def __init__(self, made: SafeLaw):
        super().__init__(made.law, made.filter, made.name)
        self.calls: list[tuple] = []

    def __call__(self, n):
        cmd = super().__call__(n)
        self.calls.append((tuple(n), cmd, self.filter.loiter))
        return cmd


def test_the_measured_terms_are_the_largest_per_sample_values(paper):
    """Blind pure pursuit on the c172p's envelope rung (the layer flies its backup): each term
    is recomputed from the recorded calls with the filter's own functions."""
    setup = Setup.of(nav.with_settings(paper, BACKUP), load_profile("c172p"))
    law = Recording(setup.make_law("pure-pursuit", "envelope"))
    flight = fly_envelope(setup, law)
    m = law.measured()
    # the flight measures delta_L on its true states: the states the law saw here
    assert flight.safety_measured == m == law.measured(flight.n)
    assert m["sensing_error"] == m["sensing_inflation"] == 0.0
    f = law.filter
    step = excess = loiter = 0.0
    for (n0, cmd, held), (n1, _, _) in zip(law.calls, law.calls[1:], strict=False):
        if held is None:
            loss = one_step_loss(f, n0, cmd, n1)
            step, excess = max(step, loss), max(excess, loss - f.step_bound(n1[2]))
        else:
            loiter = max(loiter, loiter_offset(held, n1))
    assert law.overrides > 0 and loiter > 0  # the backup flew
    assert m["delta_step"] == pytest.approx(step, rel=1e-12)
    assert m["delta_step_excess"] == pytest.approx(excess, rel=1e-12, abs=1e-15)
    assert m["delta_loiter"] == pytest.approx(loiter, rel=1e-12)
    v_max = max(f.speeds_at(c[0][2])[1] for c in law.calls)
    assert m["sample_gap"] == pytest.approx(v_max * f.period / 2.0, rel=1e-12)
    spent = m["delta_step_excess"] + m["delta_loiter"] + m["sample_gap"]
    assert m["premise_held"] is (f.margin > spent)
    # on the envelope rung the prediction is what is flown: no excess (docs/safety.md)
    assert m["delta_step_excess"] == 0.0 and m["premise_held"]


def test_the_premise_fails_when_the_margin_is_smaller_than_what_tracking_spends(paper):
    """A margin of 0.01 units cannot cover the sample gap (``V_g,max h / 2`` = 0.04 units
    on the c172p at 20 Hz): the check says so."""
    s = nav.with_settings(paper, [*BACKUP, "control.safety_margin=0.01"])
    setup = Setup.of(s, load_profile("c172p"))
    law = setup.make_law("pure-pursuit", "envelope")
    fly_envelope(setup, law)
    m = law.measured()
    assert m["sample_gap"] > 0.01 and m["premise_held"] is False


def test_a_law_without_the_layer_measures_nothing(paper):
    setup = Setup.of(paper, load_profile("c172p"))
    law = setup.make_law("dnf")
    assert measured_premise(law) is None
    assert fly_envelope(setup, law).safety_measured is None


def test_summary_and_log_carry_the_measured_premise(paper, tmp_path):
    """A short envelope-rung run under the layer: ``summary.json``'s ``safety`` holds the
    terms, and the result read back from ``run.mcap`` holds the same."""
    s = nav.with_settings(paper, [*BACKUP, "flight.duration=60"])
    summary = run_case(s, "envelope:c172p", tmp_path, law="pure-pursuit")
    safety = summary["envelope"]["safety"]
    for key in ("delta_step", "delta_step_excess", "delta_loiter", "sample_gap"):
        assert safety[key] >= 0.0
    assert safety["premise_held"] is True
    back = load_run(tmp_path / "run.mcap").results["envelope"]
    assert back.safety_measured == {k: safety[k] for k in back.safety_measured}
    assert back.summary()["safety"] == safety
