"""dnf-fixedwing's two modes (nav.fixedwing, docs/dnf-fixedwing.md choices 8 and 9): the
helix -- where no path through the gate closes the altitude error at the flight-path limit,
the law climbs or descends on a circle whose column is clear, with hysteresis between
entering and leaving -- and the turn side: the long way round where the short way's turn
circle is not clear and the long way's is; and the capture sphere's guard (choices 10 and
11: its hysteresis, its bounded reach)."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

import nav
from dnfsim.models.envelope import fly_envelope
from fdm_bridge import load_profile
from fdm_bridge.setup import Setup, vehicle_limits
from nav.fixedwing import (
    ALTITUDE_BUDGET,
    GUARD_ENTRY,
    GUARD_EXIT,
    GUARD_REACH,
    HELIX_ENTRY,
    HELIX_RADIUS,
    TURN_CHECK,
    FixedWingLaw,
    unit_field,
)
from nav.law import make_law
from tests.conftest import SCENARIOS


def _limits():
    profile = load_profile("c172p")
    return vehicle_limits(profile, profile.metres_per_unit)


def _scenario(obstacles: list[tuple[tuple[float, float, float], float]]) -> nav.Scenario:
    data = nav.load_scenario(SCENARIOS / "paper.toml").to_dict()
    data["obstacles"] = [{"center": list(c), "radius": r} for c, r in obstacles]
    return nav.scenario_from_dict(data)


def _law(obstacles=()) -> FixedWingLaw:
    law = make_law("dnf-fixedwing", _scenario(list(obstacles)), _limits())
    assert isinstance(law, FixedWingLaw)
    return law


def _need(law: FixedWingLaw, n) -> float:
    """The altitude error's share of the limit over the path left through the gate."""
    x, y, z = n[:3]
    budget = law._altitude_budget(x, y, z, True)  # the target is at the origin
    return abs(budget) / law.params.max_gamma


def _at_need(law: FixedWingLaw, share: float, course: float = 0.0) -> tuple:
    """A state 60 units behind the target, heading ``course``, whose altitude error needs
    ``share`` of the flight-path limit (below the target)."""
    d = law.params.gate_distance
    left = (60.0 - d) + d
    z = left * math.tan(share * law.params.max_gamma)
    return (-60.0, 0.0, z, 0.0, 0.0, course)


def test_enters_above_the_entry_threshold_and_leaves_at_the_budget():
    law = _law()
    assert _need(law, _at_need(law, 0.99)) == pytest.approx(0.99)
    law(_at_need(law, 0.99))
    assert law.helix is None  # the budget can still close it
    law(_at_need(law, 1.2))
    assert law.helix is not None
    cx, cy, side = law.helix
    radius = HELIX_RADIUS * law.params.turn_radius
    assert math.hypot(cx + 60.0, cy) == pytest.approx(radius)  # tangent to the course
    law(_at_need(law, 0.9))  # between the thresholds: the helix is kept (hysteresis)
    assert law.helix == (cx, cy, side)
    law(_at_need(law, ALTITUDE_BUDGET))
    assert law.helix is None
    assert HELIX_ENTRY > ALTITUDE_BUDGET


def test_the_helix_commands_the_limit_and_the_circle():
    law = _law()
    n = _at_need(law, 1.5)
    cmd = law(n)
    prm = law.params
    assert cmd.phi2_d == pytest.approx(prm.max_gamma)  # below the target: climb
    cx, cy, side = law.helix
    radius = HELIX_RADIUS * prm.turn_radius
    # on the circle: the course is its tangent, the rate fed forward V / R
    assert math.cos(cmd.phi3_d - n[5]) == pytest.approx(1.0)
    assert abs(cmd.omega3) == pytest.approx(prm.speed / radius, rel=1e-9)
    assert math.copysign(1.0, cmd.omega3) == side
    above = (-60.0, 0.0, -n[2], 0.0, 0.0, 0.0)  # as far above: descend
    law.helix = None
    assert law(above).phi2_d == pytest.approx(-prm.max_gamma)


@pytest.mark.parametrize("side", [1.0, -1.0])
def test_a_blocked_column_is_not_flown(side):
    """An obstacle on one side's circle: the other side; on both: no helix (the budget)."""
    probe = _law()
    n = _at_need(probe, 1.5)
    radius = HELIX_RADIUS * probe.params.turn_radius
    on_side = ((-60.0, 2 * side * radius, n[2] / 2), 3.0)  # on that side's circle, mid climb
    law = _law([on_side])
    law(n)
    assert law.helix is not None and law.helix[2] == -side
    both = _law([on_side, ((-60.0, -2 * side * radius, n[2] / 2), 3.0)])
    cmd = both(n)
    assert both.helix is None and cmd.phi2_d == pytest.approx(both.params.max_gamma)


def test_paper_on_the_envelope_rung_climbs_on_the_helix_and_arrives():
    """paper.toml (30 units below the target, ~143 units of plan view where a climb at the
    c172p's limit needs ~350): the budget alone hit obstacle 2's underside; with the helix
    the c172p circles up on a clear column (from 1.25 s to 179.8 s), leaves it and arrives."""
    scenario = nav.load_scenario(SCENARIOS / "paper.toml")
    setup = Setup.of(scenario, load_profile("c172p"), "dnf-fixedwing")
    law = setup.make_law("dnf-fixedwing", "envelope")
    flown: list[bool] = []

    def recorded(n):
        cmd = law(n)
        flown.append(law.helix is not None)
        return cmd

    flight = fly_envelope(setup, recorded)
    assert flight.status == "arrived"
    assert min(flight.clearance_obstacles.min(axis=0)) > 0
    helix = np.asarray(flown[: len(flight.t)])
    entries = np.flatnonzero(np.diff(helix.astype(int)))
    assert len(entries) == 2  # entered once, left once: no chattering at the switch
    assert flight.t[entries[0]] < 10.0 and not helix[-1]  # from the start, left before the end
    assert 0.3 < helix.mean() < 0.8


def test_turns_the_long_way_where_the_short_way_leaves_the_world():
    """130 units out on the -x axis of a 150-unit world (vehicle radius 2), heading +y: a
    right turn (course increasing) circles out to 130 + 2 R_min > 146 (the boundary less the
    vehicle radius and GATE_CLEARANCE), a left one stays within 130."""
    law = _law()
    r = law.params.turn_radius
    assert 130.0 + 2 * r > 146.0
    east = math.pi / 2
    law._turn_side(-130.0, 0.0, 0.0, east, math.radians(150.0))  # the short way: right
    assert law.turn == -1.0
    law._turn_side(-130.0, 0.0, 0.0, east, math.radians(-150.0))  # held, whatever it asks
    assert law.turn == -1.0
    law._turn_side(-130.0, 0.0, 0.0, east, TURN_CHECK)  # within TURN_CHECK: released
    assert law.turn is None
    law._turn_side(-130.0, 0.0, 0.0, east, math.radians(-150.0))  # the short way is clear
    assert law.turn is None
    law._turn_side(-130.0, 0.0, 0.0, east, math.radians(80.0))  # a small turn: not checked
    assert law.turn is None


def test_the_long_way_is_flown_at_the_turn_check_angle():
    """Holding the long way, the course demand is TURN_CHECK to that side of the course
    (the adapter turns the short way to a demand), the kinematic rate at the cap."""
    law = _law()
    n = (-130.0, 0.0, 0.0, 0.0, 0.0, math.pi)  # heading out: the field asks a reversal
    law.turn = -1.0
    cmd = law(n)
    assert law.turn == -1.0
    assert math.remainder(cmd.phi3_d - n[5], math.tau) == pytest.approx(-TURN_CHECK)
    assert cmd.omega3 == pytest.approx(-law.params.max_turn_rate)


def test_paper_t6texan2_turns_away_from_the_boundary_and_arrives():
    """paper.toml on the t6texan2 (R_min 12.3 units): the start heads east 17 units inside
    the boundary and the field asks for a 129 deg right turn, whose circle leaves the world
    (the earlier cut left it at 21.1 s on every rung); the law turns left and arrives."""
    scenario = nav.load_scenario(SCENARIOS / "paper.toml")
    setup = Setup.of(scenario, load_profile("t6texan2"), "dnf-fixedwing")
    law = setup.make_law("dnf-fixedwing", "envelope")
    turns: list[float | None] = []

    def recorded(n):
        cmd = law(n)
        turns.append(law.turn)
        return cmd

    flight = fly_envelope(setup, recorded)
    assert turns[0] == -1.0  # the long way (left) from the first sample
    assert flight.status == "arrived" and flight.clearance_boundary.min() > 0


def test_the_guard_holds_near_the_target_with_hysteresis():
    """V_g with the capture sphere's guard within D + GUARD_ENTRY R_min of the target, the
    plain V_g beyond D + GUARD_EXIT R_min, the last one held between the two."""
    law = _law()
    d, r = law.params.gate_distance, law.params.turn_radius
    in_, out = d + GUARD_ENTRY * r, d + GUARD_EXIT * r
    at = lambda dist: (0.0, dist, 0.0, 0.0, 0.0, 0.0)  # beside the target  # noqa: E731
    law(at(out + 1.0))
    assert not law.guarded
    law(at((in_ + out) / 2))
    assert not law.guarded  # between: as it was
    law(at(in_ - 1.0))
    assert law.guarded
    law(at((in_ + out) / 2))
    assert law.guarded  # between: held
    law(at(out + 1.0))
    assert not law.guarded
    assert law.field_for(np.array(at(in_ - 1.0)[:3])) is law.gate_nf
    assert law.field_for(np.array(at(out + 1.0)[:3])) is law.open_gate_nf
    assert len(law.gate_nf.workspace.obstacles) == len(law.open_gate_nf.workspace.obstacles) + 1


@pytest.mark.parametrize("inside", [0.0, 1e-9], ids=["on the edge", "just within"])
def test_field_for_names_the_field_a_new_law_flies_at_the_guards_entry(inside):
    """The guard holds *within* D + GUARD_ENTRY R_min: on that sphere a law that holds no
    guard yet flies the plain V_g, a hair inside the guarded one, and ``field_for`` names
    the same field as the law flies, on the edge as well."""
    law = _law()
    d, r = law.params.gate_distance, law.params.turn_radius
    n = (0.0, d + GUARD_ENTRY * r - inside, 0.0, 0.0, 0.0, 0.0)  # beside the target
    law(n)
    assert law.guarded is (inside > 0.0)
    flown = law.gate_nf if law.guarded else law.open_gate_nf
    assert law.field_for(np.array(n[:3])) is flown


def test_the_guards_reach_is_bounded_and_its_field_does_not_push_out_at_its_entry():
    """In front of ``paper.toml``'s target, just inside the guard's entry (choice 11): with
    the guard's term of bounded reach the gate's field leads back past the target (course
    within 90 deg of the bearing to the gate); with the paper's unbounded term it led away
    and up, and the c172p circled across the guard's hysteresis for 600 s."""
    law = make_law("dnf-fixedwing", nav.load_scenario(SCENARIOS / "paper.toml"), _limits())
    assert isinstance(law, FixedWingLaw)
    r = law.params.turn_radius
    assert law.gate_nf.obstacle_reach[-1] == pytest.approx(GUARD_REACH * r, rel=1e-15)
    p = (40.0, -35.0, -5.0)  # 53.4 units out, the entry at 57.3
    assert math.dist(p, law._target) < law.params.gate_distance + GUARD_ENTRY * r
    gate = np.asarray(law._target) - law.params.gate_distance * np.asarray((*law._axis, 0.0))
    to_gate = math.atan2(gate[1] - p[1], gate[0] - p[0])
    unbounded = replace(law.gate_nf, reach=(*law.nf.obstacle_reach, None))
    courses = {}
    for name, nf in (("bounded", law.gate_nf), ("unbounded", unbounded)):
        demand = unit_field(nf.scalar_hessian(), *p)
        courses[name] = abs(math.remainder(demand[3] - to_gate, math.tau))
    assert courses["bounded"] < math.pi / 2 < courses["unbounded"]


def test_the_state_of_the_limit_cycle_now_arrives():
    """The state the c172p circled from under the layer on ``paper.toml`` (in front of the
    target, 5 units above it), flown by the law alone on the envelope rung."""
    s = nav.with_settings(nav.load_scenario(SCENARIOS / "paper.toml"),
                          ["start.position=[45.1, -47.7, -5.4]",
                           "start.attitude_deg=[0.0, 0.0, -36.0]"])  # fmt: skip
    setup = Setup.of(s, load_profile("c172p"), law="dnf-fixedwing")
    flight = fly_envelope(setup, setup.make_law(None, "envelope"))
    assert flight.status == "arrived" and flight.t[-1] < 200.0
