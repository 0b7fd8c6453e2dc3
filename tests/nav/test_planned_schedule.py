"""The planner's schedule of inflations (:func:`nav.peers.planned.plan`, docs/peers.md): the
budget of each try, the message of an empty schedule, and OMPL's log quieted while it plans
and given back after. ``plan`` is memoised (``functools.lru_cache``), and mutmut does not
mutate a decorated function: these tests were checked against mutants made by hand
(docs/testing.md, the 2026-12-24 sample)."""

from __future__ import annotations

import pytest
from ompl import util as ou

import nav
from nav.law import LawError
from nav.peers.common import flight_of
from nav.peers.planned import PlannerParams, plan
from tests.conftest import SCENARIOS


@pytest.fixture(scope="module")
def blocked() -> nav.Scenario:
    """c172p-approach with one obstacle across the obstacle-free optimum, the start 6 up (as
    test_peers.py's planner tests)."""
    return nav.load_scenario(SCENARIOS / "c172p-approach.toml").with_overrides(
        obstacles=[{"center": [-75.0, 20.0, 0.0], "radius": 8.0}],
        start={"position": [-120.0, 40.0, -6.0]},
    )


@pytest.fixture
def log_level():
    """OMPL's log level as it was before the test, put back after it."""
    level = ou.getLogLevel()
    yield level
    ou.setLogLevel(level)


def test_a_try_before_the_last_runs_the_first_budget(blocked):
    """The thickest inflation has a path: kept at the first try, with ``iterations`` (not
    ``last_iterations``, the last try's budget)."""
    fl = flight_of(None)
    params = PlannerParams(inflation_turn_radii=(1.25, 0.25), iterations=300, last_iterations=150)
    p = plan(blocked, fl, params)
    assert (p.tries, p.iterations) == (1, 300)
    assert p.inflation == pytest.approx(1.25 * fl.turn_radius)


def test_an_empty_schedule_is_a_law_error_that_says_so(blocked):
    message = r"^law planned: no inflation to try \(PlannerParams\.inflation_turn_radii\)$"
    with pytest.raises(LawError, match=message):
        plan(blocked, flight_of(None), PlannerParams(inflation_turn_radii=()))


@pytest.mark.parametrize("schedule", [(1.25,), (8.0, 6.0)], ids=["a path", "no path"])
def test_ompl_is_quiet_while_planning_and_its_log_level_is_given_back(
    blocked, log_level, capfd, schedule
):
    """At OMPL's info level a plan would print RRT*'s progress and its warning on the
    asymmetric distance (on stderr, from C++): the plan prints nothing, and the level is the
    caller's again after it, whether a path was found or not (8 and 6 turn radii leave the
    start inside the obstacle)."""
    ou.setLogLevel(ou.LogLevel.LOG_INFO)
    params = PlannerParams(inflation_turn_radii=schedule, last_iterations=150, seed=27)
    try:
        plan(blocked, flight_of(None), params)
    except LawError:
        assert schedule == (8.0, 6.0)
    assert ou.getLogLevel() == ou.LogLevel.LOG_INFO
    out, err = capfd.readouterr()
    assert (out, err) == ("", "")
