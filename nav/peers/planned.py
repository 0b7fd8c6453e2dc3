r"""``planned``: a sampling-based plan over the Dubins-airplane state space around the
obstacles, made once at the start, flown by the ``l1`` follower (docs/peers.md).

The plan: OMPL's (Sucan, Moll & Kavraki 2012) RRT* (Karaman & Frazzoli 2011) on
``OwenStateSpace`` (Owen, Beard & McLain 2015: the Dubins airplane, turns of a radius and a
climb-angle limit), from the start pose to a gate on the target's approach line, in a
world where every obstacle is inflated by the vehicle's minimum turn radius and a margin
(the boundary shrunk alike); where that world has no path within the iteration budget (an
obstacle across the target's approach line leaves no room to line up), the next, thinner
inflation of :attr:`PlannerParams.inflation_turn_radii` is tried, and the plan records the
inflation it kept. The path then goes straight through the target, a line past it and a
loiter circle (:func:`nav.peers.path.clearer_loiter`).

* **frames** -- OMPL's position is ``(x, y, -z)`` of NED (altitude up) and its yaw is the
  course: its Dubins curves have ``dp/ds = (cos yaw, sin yaw)``, the same as NED's
  ``(cos chi, sin chi)`` (the mirror that turns OMPL's right-handed frame into NED's
  left-handed x-y-up maps Dubins paths onto Dubins paths of the same length, left and right
  turns swapped with the frame).
* **determinism** -- a fixed iteration budget (not seconds) and OMPL's seed from the
  scenario's (:func:`nav.environment.derive_seed`, stream ``"planner"``): the same plan on
  every machine and run.
* **optimality** -- RRT* assumes a symmetric distance and the Dubins airplane's is not
  (OMPL warns so): its path is valid and its cost a true length, but its asymptotic
  optimality does not hold here. No planner of the OMPL 2.0.1 wheel is documented for
  non-symmetric spaces (its informed planners, BIT*, AORRTC, Informed RRT*, reject this
  space).
* **no re-planning** -- the plan is made once, in :func:`planned_law`; a deviation is the
  follower's to correct.

OMPL is optional (``pip install dnfsim[planner]``); without it the law is a one-line
:class:`nav.law.LawError`.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import time
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from nav.control import wrap_angle
from nav.environment import derive_seed
from nav.peers.common import Finisher, Flight, flight_of
from nav.peers.follow import EXTENSION_TURN_RADII, PATH_TURN_RADII, L1Law, default_l1
from nav.peers.path import Path, clearer_loiter, path_from_poses
from nav.workspace import Workspace

if TYPE_CHECKING:
    from nav.law import VehicleLimits
    from nav.scenario import Scenario

INSTALL = "pip install 'dnfsim[planner]'"


@dataclass(frozen=True)
class PlannerParams:
    """The planner's parameters.

    Attributes
    ----------
    iterations : RRT*'s iteration budget per inflation but the last (the plan's only
        termination: no wall clock).
    inflation_turn_radii : the inflations tried in turn, thickest first, minimum turn
        radii (added to the vehicle radius): the first whose world is clear at the start and
        the target and has an exact path within its budget is the plan's.
    last_iterations : RRT*'s budget at the thinnest inflation (its passages are the
        narrowest: on the suite's clutter, 1000 iterations found paths 300 did not).
    gate_turn_radii : the goal pose's distance behind the target, planning turn radii
        (shortened while it, or the line from it to the target, is not clear).
    range_turn_radii : RRT*'s longest extension, planning turn radii; ``None``: the
        space's extent (a sample is joined straight to its nearest vertex where that path
        is clear: on the shipped scenarios, shorter paths in less time than 4 radii, and
        climbs that need the Owen paths' helices, which a short range never joins).
    shortcuts : attempts of OMPL's ``reduceVertices`` shortcutting on RRT*'s path (each
        tries a direct Dubins-airplane connection between two of its vertices, in order).
    seed : OMPL's seed; ``None``: from the scenario's seed.
    """

    iterations: int = 300
    inflation_turn_radii: tuple[float, ...] = (1.25, 1.0, 0.75, 0.5, 0.25)
    last_iterations: int = 1000
    gate_turn_radii: float = 4.0
    range_turn_radii: float | None = None
    shortcuts: int = 200
    seed: int | None = None


@dataclass(frozen=True)
class Plan:
    """A plan and how it was made: ``poses`` (N, 4) NED x, y, z and course, from the start
    to the target; ``raw_length`` of RRT*'s path, ``length`` after the shortcuts (start to
    gate) and the Dubins-airplane
    ``optimum`` between the same poses without obstacles (units); ``inflation`` (units) the
    clearance every checked state keeps (the first of the schedule that had a path);
    ``iterations`` RRT*'s budget at the inflation kept, ``tries`` the inflations tried (the last
    one kept); ``seconds`` the wall-clock planning time over every try (for reports only)."""

    poses: np.ndarray
    raw_length: float
    length: float
    optimum: float
    inflation: float
    turn_radius: float
    iterations: int
    tries: int
    seed: int
    seconds: float


class Clearance:
    """The inflated world of a scenario: ``clear(x, y, z)`` (NED units) is True where every
    obstacle surface and the boundary are at least ``inflation`` away (vehicle radius
    included)."""

    def __init__(self, scenario: Scenario, inflation: float):
        ws = scenario.workspace
        self.inflation = inflation
        self.spheres = tuple(
            (*(float(c) for c in o.center_ned), (o.radius + ws.vehicle_radius + inflation) ** 2)
            for o in ws.obstacles
        )
        self.bound2 = max(ws.radius - ws.vehicle_radius - inflation, 0.0) ** 2

    def clear(self, x: float, y: float, z: float) -> bool:
        if x * x + y * y + z * z > self.bound2:
            return False
        return all((x - cx) ** 2 + (y - cy) ** 2 + (z - cz) ** 2 >= r2
                   for cx, cy, cz, r2 in self.spheres)  # fmt: skip


def _gate(scenario: Scenario, world: Clearance, preferred: float, step: float) -> float:
    """The longest distance ``<= preferred`` behind the target whose line to the target is
    clear (0 when none: the goal is the target itself)."""
    tx, ty, tz = scenario.target_ned
    jx, jy = math.cos(scenario.target_azimuth), math.sin(scenario.target_azimuth)
    d = preferred
    while d > 0.0:
        samples = np.linspace(0.0, d, max(2, math.ceil(d / step) + 1))
        if all(world.clear(tx - s * jx, ty - s * jy, tz) for s in samples):
            return d
        d -= 0.25 * preferred
    return 0.0


#: The validity-checking resolution along every motion, minimum turn radii.
CHECK_STEP_TURN_RADII = 0.125


@functools.lru_cache(maxsize=32)
def plan(scenario: Scenario, fl: Flight, params: PlannerParams = PlannerParams()) -> Plan:
    """Plan from the scenario's start pose to its gate (see the module docstring), with the
    thickest inflation of ``params.inflation_turn_radii`` that has a path.

    Memoised per process (the plan is a pure function of its arguments, seeded): a run
    makes the law for its pre-flight check, the twin and the flight, which would plan the
    same path three times (about 0.45 s each on the c172p approach).

    Raises
    ------
    LawError
        OMPL is not installed, or no inflation of the schedule has an exact path within
        the iteration budget (the message gives the thinnest one's reason).
    """
    from nav.law import LawError

    try:
        from ompl import util as ou
    except ImportError:
        raise LawError(f"law planned: needs OMPL, which is not installed: {INSTALL}") from None
    seed = params.seed if params.seed is not None else derive_seed(scenario.seed, "planner")
    level = ou.getLogLevel()
    ou.setLogLevel(ou.LogLevel.LOG_NONE)  # OMPL's info and RRT*'s symmetry warning
    seconds, reason = 0.0, "no inflation to try (PlannerParams.inflation_turn_radii)"
    try:
        schedule = params.inflation_turn_radii
        for tries, thickness in enumerate(schedule, start=1):
            world = Clearance(scenario, thickness * fl.turn_radius)
            budget = params.last_iterations if tries == len(schedule) else params.iterations
            t0 = time.perf_counter()
            made = _plan_in(scenario, fl, params, world, seed, budget)
            seconds += time.perf_counter() - t0
            if isinstance(made, str):
                reason = made
                continue
            return dataclasses.replace(made, tries=tries, seconds=seconds)
    finally:
        ou.setLogLevel(level)
    raise LawError(f"law planned: {reason}")


def _plan_in(
    scenario: Scenario,
    fl: Flight,
    params: PlannerParams,
    world: Clearance,
    seed: int,
    iterations: int,
) -> Plan | str:
    """One RRT* plan in ``world`` within ``iterations`` (OMPL's log already quieted), or why
    there is none."""
    from ompl import base as ob
    from ompl import geometric as og
    from ompl import util as ou

    radius = PATH_TURN_RADII * fl.turn_radius
    step = CHECK_STEP_TURN_RADII * fl.turn_radius
    tx, ty, tz = scenario.target_ned
    azimuth = scenario.target_azimuth
    sx, sy, sz = scenario.start_ned
    if not world.clear(sx, sy, sz):
        return (f"the start is within {world.inflation:.3g} units (the thinnest inflation) "
                "of an obstacle or the boundary")  # fmt: skip
    gate = _gate(scenario, world, params.gate_turn_radii * radius, step)
    gx, gy = tx - gate * math.cos(azimuth), ty - gate * math.sin(azimuth)
    if not world.clear(gx, gy, tz):
        return (f"the target is within {world.inflation:.3g} units (the thinnest inflation) "
                "of an obstacle or the boundary")  # fmt: skip
    ou.RNG.setSeed(seed)
    space = ob.OwenStateSpace(radius, min(fl.max_climb, fl.max_descent))
    bounds = ob.RealVectorBounds(3)
    r_ws = scenario.workspace.radius
    bounds.setLow(-r_ws)
    bounds.setHigh(r_ws)
    bounds.setLow(2, min(-sz, -tz) - 2.0 * radius)
    bounds.setHigh(2, max(-sz, -tz) + 2.0 * radius)
    space.setBounds(bounds)
    setup = og.SimpleSetup(space)
    setup.setStateValidityChecker(lambda s: world.clear(s[0], s[1], -s[2]))
    info = setup.getSpaceInformation()
    info.setStateValidityCheckingResolution(step / space.getMaximumExtent())
    start, goal = space.allocState(), space.allocState()
    for state, (x, y, z), course in ((start, (sx, sy, sz), scenario.start_attitude[2]),
                                     (goal, (gx, gy, tz), azimuth)):  # fmt: skip
        state[0], state[1], state[2] = x, y, -z
        state.setYaw(wrap_angle(course))  # OMPL's yaw bounds: (-pi, pi]
    setup.setStartAndGoalStates(start, goal)
    planner = og.RRTstar(info)
    reach = params.range_turn_radii
    planner.setRange(space.getMaximumExtent() if reach is None else reach * radius)
    setup.setPlanner(planner)
    count = [0]

    def done() -> bool:
        count[0] += 1
        return count[0] > iterations

    setup.solve(ob.PlannerTerminationCondition(done))
    if not setup.haveExactSolutionPath():
        return (f"no path to the target within {iterations} iterations at the thinnest "
                f"inflation, {world.inflation:.3g} units (PlannerParams)")  # fmt: skip
    solution = setup.getSolutionPath()
    raw_length = solution.length()
    og.PathSimplifier(info).reduceVertices(solution, params.shortcuts, params.shortcuts)
    length = solution.length()
    solution.interpolate(max(2, math.ceil(length / (radius / 8.0)) + 1))
    states = [solution.getState(i) for i in range(solution.getStateCount())]
    poses = [(st[0], st[1], -st[2], st.getYaw()) for st in states]
    if gate > 0.0:
        poses.append((tx, ty, tz, azimuth))
    return Plan(np.array(poses, dtype=float), raw_length, length, space.distance(start, goal),
                world.inflation, radius, iterations, 1, seed, 0.0)  # fmt: skip


def plan_path(p: Plan, workspace: Workspace) -> Path:
    """The path flown: the plan's poses, then the line past the target and the loiter on
    its clearer side."""
    return clearer_loiter(path_from_poses(p.poses), EXTENSION_TURN_RADII * p.turn_radius,
                          p.turn_radius, workspace)  # fmt: skip


def planned_law(
    scenario: Scenario, vehicle: VehicleLimits | None = None, *, params: PlannerParams | None = None
) -> L1Law:
    """``planned`` for ``scenario`` and ``vehicle``: plans (:func:`plan`) and returns the
    ``l1`` follower of the plan's path; the plan is the law's ``plan`` attribute."""
    fl = flight_of(vehicle)
    made = plan(scenario, fl, params or PlannerParams())
    law = L1Law(plan_path(made, scenario.workspace), fl, Finisher(scenario, fl), default_l1(fl))
    law.plan = made  # type: ignore[attr-defined]
    return law
