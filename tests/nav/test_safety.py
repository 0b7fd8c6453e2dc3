"""The backup-set safety layer (nav/safety.py): closed forms, the wind loiter's radius against
a sampled circle, invariance flown on random fields, and the override's hysteresis."""

from __future__ import annotations

import dataclasses
import math
import random
from pathlib import Path

import pytest

import nav
from nav.backup import Loiter
from nav.control import Command
from nav.law import VehicleLimits, make_law
from nav.safe_law import SafeLaw, loiter_offset, one_step_loss, safe_law
from nav.safety import BackupFilter
from nav.simulate import segment_clearances

ROOT = Path(__file__).resolve().parents[2]
# the c172p at 36 m per unit (fdm_bridge.flight.vehicle_limits of the shipped profile)
C172P = VehicleLimits(1.0703, 1.5278, 0.17453, 8.7535, 0.07640, 0.12217)
PERIOD = 0.05  # s, the aircraft loop's 20 Hz
G_UNITS = 9.80665 / 36.0  # gravity, units/s^2
K_PHI = (1.0, 1.0, 1.0)
NAN = math.nan


def command(chi_d: float, gamma_d: float = 0.0, n=None) -> Command:
    """A law's command to fly course ``chi_d`` at flight-path angle ``gamma_d``."""
    w3 = 0.0 if n is None else math.remainder(chi_d - n[5], math.tau)
    w2 = 0.0 if n is None else gamma_d - n[4]
    return Command(C172P.cruise_speed, 0.0, w2, w3, 0.0, gamma_d, chi_d,
                   NAN, NAN, NAN, NAN, NAN, C172P.cruise_speed, 0.0)  # fmt: skip


def straight_filter(obstacles, **kw) -> BackupFilter:
    centers = [c for c, _ in obstacles]
    radii = [r for _, r in obstacles]
    return BackupFilter(centers, radii, 1000.0, C172P, 1.0, PERIOD, K_PHI, **kw)


def fly_straight(filt: BackupFilter, n, chi_d: float, steps: int):
    """Fly the law ``course chi_d`` under ``filt`` by its own prediction (the envelope model
    exactly): the states, override flags and the side of each loiter entered."""
    states, flags, sides = [], [], []
    for _ in range(steps):
        cmd, over = filt(n, command(chi_d, 0.0, n))
        if over and not (flags and flags[-1]):
            sides.append(filt.loiter.side)
        states.append(n)
        flags.append(over)
        n = filt.predict(n, cmd)
    return states, flags, sides


def test_overrides_one_sample_before_the_loiter_touches_the_inflated_sphere():
    # north along y = 0 at an obstacle ahead: the right loiter (centre (x, R)) comes within
    # the step bound b of the sphere inflated by the margin at x* = D - sqrt((R + rr)^2 -
    # R^2), rr = radius + margin + b
    d, radius = 100.0, 10.0
    filt = straight_filter([((d, 0.0, 0.0), radius)])
    r, rr = filt.radius, radius + 1.0 + filt.step_bound(0.0)
    x_star = d - math.sqrt((r + rr) ** 2 - r * r)
    states, flags, _ = fly_straight(filt, (0.0, 0.0, 0.0, 0.0, 0.0, 0.0), 0.0, 2000)
    k = flags.index(True)
    step = C172P.cruise_speed * PERIOD
    assert x_star - step <= states[k][0] < x_star  # the next state would be outside S
    assert filt.set_clearance(states[k]) >= 0.0  # and the current one is inside
    # the loiter then flown never comes closer than the margin
    assert min(math.dist(s[:3], (d, 0.0, 0.0)) - radius for s in states[k:]) > 1.0 - 0.05


@pytest.mark.parametrize("offset, side", [(-2.0, 1.0), (2.0, -1.0)])
def test_the_loiter_turns_away_from_an_obstacle_off_the_track(offset, side):
    filt = straight_filter([((100.0, offset, 0.0), 10.0)])
    _, _, sides = fly_straight(filt, (0.0, 0.0, 0.0, 0.0, 0.0, 0.0), 0.0, 2000)
    assert sides[0] == side


@pytest.mark.parametrize("mirror", [1.0, -1.0])
def test_in_a_corridor_it_turns_to_the_only_clear_side(mirror):
    # an obstacle ahead slightly to the clear side (the side a nearest-turn rule would
    # avoid) and a wall of obstacles along the other side: only one loiter is clear
    wall = [((x, -mirror * 14.0, 0.0), 5.0) for x in (20.0, 35.0, 50.0, 65.0)]
    filt = straight_filter([((90.0, mirror * 1.0, 0.0), 8.0), *wall])
    right, left = filt.loiters((40.0, 0.0, 0.0, 0.0, 0.0, 0.0))
    clear, blocked = (right, left) if mirror > 0 else (left, right)
    assert filt.clearance(clear) > 0.0 > filt.clearance(blocked)
    states, _, sides = fly_straight(filt, (0.0, 0.0, 0.0, 0.0, 0.0, 0.0), 0.0, 3000)
    assert sides[0] == mirror
    centers = [(90.0, mirror * 1.0, 0.0)] + [c for c, _ in wall]
    radii = [8.0] + [5.0] * 4
    assert all(min(segment_clearances(s, s, centers, radii)) > 0.9 for s in states)


def test_loiter_clearance_closed_form_in_3d_and_the_floor():
    filt = straight_filter([((0.0, 30.0, -8.0), 5.0)], floor_down=20.0)
    loiter = Loiter(0.0, 0.0, 20.0, 1.0, -2.0, 3.0, 3.0)
    # the sphere's centre is 10 beyond the circle and 6 above the band
    assert filt.clearance(loiter) == pytest.approx(math.hypot(10.0, 6.0) - 6.0)
    low = loiter._replace(z_lo=15.0, z_hi=19.5)
    assert filt.clearance(low) == pytest.approx(20.0 - 1.0 - 19.5)  # the floor binds


def test_a_climb_levels_off_inside_the_band():
    filt = straight_filter([])
    right, _ = filt.loiters((0.0, 0.0, 0.0, 0.0, C172P.max_climb, 0.0))
    assert right.z_lo == right.z_hold < right.z_hi == 0.0  # up is -z
    n = (0.0, 0.0, 0.0, 0.0, C172P.max_climb, 0.0)
    filt.loiter = right
    top = 0.0
    for _ in range(2000):
        n = filt.predict(n, filt.backup(n, command(0.0)))
        top = min(top, n[2])
    assert right.z_lo - 0.05 <= top  # the level-off stays within its bound


def test_an_air_relative_turn_in_wind_drifts_off_every_circle():
    # why the loiter is a circle over ground: the trochoid of a constant-rate air turn moves
    # w T downwind every turn, so no trochoid stays clear for all time
    v, cap, wind = C172P.cruise_speed, C172P.max_turn_rate, (0.28, 0.0)
    dt, psi, p = 0.01, 0.0, [0.0, 0.0]
    period = math.tau / cap
    for _ in range(round(period / dt)):
        p[0] += dt * (v * math.cos(psi + 0.5 * cap * dt) + wind[0])
        p[1] += dt * (v * math.sin(psi + 0.5 * cap * dt) + wind[1])
        psi += cap * dt
    assert math.dist(p, (0.0, 0.0)) == pytest.approx(wind[0] * period, rel=1e-3)


class PointMass:
    """A constant-airspeed point mass (the envelope model): heading rate capped at
    ``max_turn_rate`` through the air, flight-path angle within the climb limits, drifting
    with a steady wind; it flies a command's course rate ``omega3`` (converted to a heading
    rate, reached after a first-order ``lag``, its bank the coordinated one) and
    flight-path rate ``omega2`` over the period, in ``substeps``."""

    def __init__(self, n, lim: VehicleLimits, wind=(0.0, 0.0), lag: float = 0.0):
        self.lim, self.wind, self.lag, self.rate = lim, wind, lag, 0.0
        self.p = list(n[:3])
        self.gamma = n[4]
        self.psi = n[5]  # heading = course at the start: the start is crabbed below
        self.psi = self._heading_for(n[5])

    def _heading_for(self, chi: float) -> float:
        wx, wy = self.wind
        v = self.lim.cruise_speed * math.cos(self.gamma)
        cross = -wx * math.sin(chi) + wy * math.cos(chi)
        return chi - math.asin(cross / v)

    def velocity(self):
        v, wx, wy = self.lim.cruise_speed, *self.wind
        vh = v * math.cos(self.gamma)
        return vh * math.cos(self.psi) + wx, vh * math.sin(self.psi) + wy, -v * math.sin(self.gamma)

    def state(self):
        vx, vy, vz = self.velocity()
        vgh = math.hypot(vx, vy)
        bank = math.atan(self.lim.cruise_speed * self.rate / G_UNITS)
        return (*self.p, bank, math.atan2(-vz, vgh), math.atan2(vy, vx))

    def step(self, cmd: Command, period: float, substeps: int = 4):
        lim, dt = self.lim, period / substeps
        for _ in range(substeps):
            vx, vy, vz = self.velocity()
            vgh = math.hypot(vx, vy)
            chi = math.atan2(vy, vx)
            v_cos_crab = lim.cruise_speed * math.cos(self.gamma) * math.cos(chi - self.psi)
            psi_dot = cmd.omega3 * vgh / v_cos_crab
            psi_dot = max(-lim.max_turn_rate, min(lim.max_turn_rate, psi_dot))
            self.rate = psi_dot if self.lag == 0.0 else self.rate + dt / self.lag * (
                psi_dot - self.rate)  # fmt: skip
            self.p = [self.p[0] + dt * vx, self.p[1] + dt * vy, self.p[2] + dt * vz]
            self.psi += dt * self.rate
            g = self.gamma + dt * cmd.omega2
            self.gamma = max(-lim.max_descent, min(lim.max_climb, g))


def random_field(seed: int, paper: nav.Scenario, floor: float):
    """A scenario with obstacles strewn along the line from its start to its target."""
    rng = random.Random(seed)
    while True:
        target = (rng.uniform(-50, 50), rng.uniform(-50, 50), rng.uniform(-25, floor + 15))
        az = rng.uniform(-math.pi, math.pi)
        dist = rng.uniform(90, 120)
        start = (target[0] - dist * math.cos(az), target[1] - dist * math.sin(az),
                 rng.uniform(-25, floor - 10))  # fmt: skip
        if math.dist(start, (0, 0, 0)) < 115:
            break
    obstacles: list[nav.Obstacle] = []
    while len(obstacles) < 5:
        f = rng.uniform(0.25, 0.8)
        c = tuple(s + f * (t - s) + rng.gauss(0, 6) for s, t in zip(start, target, strict=True))
        r = rng.uniform(6, 16)
        ok = math.dist(c, (0, 0, 0)) + r < 140 and all(
            math.dist(c, o.center_ned) > r + o.radius + 4 for o in obstacles
        )
        if ok and math.dist(c, start) > r + 30 and math.dist(c, target) > r + 5:
            obstacles.append(nav.Obstacle(c, r))
    return dataclasses.replace(
        paper,
        workspace=nav.Workspace(150.0, 1.0, tuple(obstacles)),
        start_ned=start,
        start_attitude=(0.0, 0.0, az + rng.uniform(-0.5, 0.5)),
        target_ned=target,
        target_azimuth=az,
    )


def fly_field(scenario, law, wind, floor, duration=150.0, lag=0.0):
    """Fly ``law`` on :class:`PointMass` from the scenario's start: (outcome, override
    flags, smallest clearance to an obstacle, the boundary or the floor)."""
    centers, radii_sum, r_bound = scenario.workspace.chord_geometry()
    vehicle = PointMass(scenario.start_state, C172P, wind, lag)
    flags, least = [], math.inf
    for _ in range(round(duration / PERIOD)):
        n = vehicle.state()
        if math.dist(n[:3], scenario.target_ned) < 3.0:
            return "arrived", flags, least
        cmd = law(n)
        flags.append(bool(getattr(law, "last_overridden", False)))
        vehicle.step(cmd, PERIOD)
        m = vehicle.state()
        clear = (*segment_clearances(n, m, centers, radii_sum), floor - m[2],
                 r_bound - math.dist(m[:3], (0.0, 0.0, 0.0)))  # fmt: skip
        least = min(least, *clear)
        if least <= 0.0:
            outcome = "floor" if clear[-2] <= 0 else "boundary" if clear[-1] <= 0 else "collision"
            return outcome, flags, least
    return "timeout", flags, least


def segments(flags, value=True):
    """Lengths of the runs of ``value`` in ``flags`` (a run cut by the end excluded)."""
    out, run = [], 0
    for f in flags:
        if f == value:
            run += 1
        elif run:
            out.append(run)
            run = 0
    return out


def fixed_course(chi: float, gamma: float):
    """A law flying course ``chi`` at flight-path angle ``gamma``, blind to everything."""
    return lambda n: command(chi, gamma, n)


@pytest.fixture(scope="module")
def paper() -> nav.Scenario:
    return nav.load_scenario(ROOT / "scenarios" / "paper.toml")


@pytest.mark.parametrize(
    "wind, lag",
    [((0.0, 0.0), 0.0), ((-0.2, 0.2), 0.0), ((0.0, 0.0), 2.0)],  # 10 m/s at 36 m/unit
)
def test_random_fields_are_flown_without_a_collision_under_the_filter(paper, wind, lag):
    floor, seeds, hits = 30.0, range(12), 0
    for seed in seeds:
        field = random_field(seed, paper, floor)
        hits += fly_field(field, make_law("pure-pursuit", field, C172P), wind, floor,
                          lag=lag)[0] in ("collision", "floor", "boundary")  # fmt: skip
        law = safe_law(make_law("pure-pursuit", field, C172P), field, C172P, 1.0,
                       period=PERIOD, floor_down=floor, wind_units=(*wind, 0.0),
                       g_units=G_UNITS, turn_lag=lag)  # fmt: skip
        assert law.filter.set_clearance(field.start_state) >= 0.0
        outcome, flags, least = fly_field(field, law, wind, floor, lag=lag)
        assert outcome in ("arrived", "timeout") and least > 0.5, (seed, outcome, least)
        assert law.overrides == sum(flags) > 0 and law.samples == len(flags)
        # hysteresis: the backup flies its dwell at least, the law 5 samples between (with a
        # turn lag the bank the law rolls into moves the loiters)
        assert min(segments(flags), default=20) >= 20  # the dwell, 1 s
        assert min(segments(flags, False)[1:], default=5) >= 5
    assert hits >= 10  # the law alone collides on most of these fields


def test_the_floor_and_the_boundary_hold_a_blind_law():
    # no obstacle: a descent at the floor, then a level course out of the world
    for law, start in ((fixed_course(0.0, -C172P.max_descent), (0.0, 0.0, 0.0)),
                       (fixed_course(0.5, 0.0), (60.0, 0.0, 0.0))):  # fmt: skip
        filt = BackupFilter([], [], 100.0, C172P, 1.0, PERIOD, K_PHI, floor_down=20.0)
        vehicle = PointMass((*start, 0.0, 0.0, 0.0), C172P)
        deepest = farthest = 0.0
        overrides = 0
        for _ in range(4000):
            n = vehicle.state()
            cmd, overridden = filt(n, law(n))
            overrides += overridden
            vehicle.step(cmd, PERIOD)
            deepest, farthest = max(deepest, n[2]), max(farthest, math.dist(n[:3], (0, 0, 0)))
        assert overrides > 1000
        assert deepest < 20.0 - 0.5 and farthest < 100.0 - 0.5


def test_safe_law_through_the_law_interface_on_the_kinematic_model(paper):
    # nav.simulate flies the command's rates as they are (pure pursuit's course rate is not
    # capped: more agile than the envelope model, the filter's predictions are conservative)
    for seed in range(3):
        field = random_field(100 + seed, paper, 30.0)
        field = dataclasses.replace(field, simulation=dataclasses.replace(
            field.simulation, duration=120.0))  # fmt: skip
        bare = nav.simulate(field, law=make_law("pure-pursuit", field, C172P))
        law = safe_law(make_law("pure-pursuit", field, C172P), field, C172P, 0.5,
                       period=1.0 / field.control.rate_hz)  # fmt: skip
        result = nav.simulate(field, law=law)
        assert bare.status == "collision" and result.status != "collision"
        assert result.law_name == "pure-pursuit+backup" and 0 < law.overrides < law.samples
        assert min(result.clearance_obstacles.min(), result.clearance_boundary.min()) > 0.0


def test_the_turn_lag_thickens_the_loiter_the_vehicle_does_not_turn_yet():
    # banked into a right turn at the right loiter's own rate: its centre stays; the left
    # loiter's centre may move by V_g,max lag |1 - (-1)| while the roll reverses
    kw = {"g_units": G_UNITS, "turn_lag": 2.0}
    filt = straight_filter([], **kw)
    v = C172P.cruise_speed
    bank = math.atan(v * (v / filt.radius) / G_UNITS)
    right, left = filt.loiters((0.0, 0.0, 0.0, bank, 0.0, 0.0))
    assert right.drift == pytest.approx(0.0, abs=1e-12)
    assert left.drift == pytest.approx(2.0 * v * 2.0)
    assert straight_filter([]).loiters((0.0, 0.0, 0.0, bank, 0.0, 0.0))[1].drift == 0.0
    with pytest.raises(ValueError, match="g_units"):
        straight_filter([], turn_lag=1.0)
    # the loiter offset of a point within the drift of the circle is 0
    assert loiter_offset(left, (left.cx + left.radius + 3.0, left.cy, 0.0)) == 0.0


def test_one_step_loss_is_zero_on_the_model_and_grows_with_the_error():
    filt = straight_filter([])
    n = (0.0, 0.0, 0.0, 0.0, 0.02, 0.3)
    cmd = command(0.8, 0.0, n)
    ahead = filt.predict(n, cmd)
    assert one_step_loss(filt, n, cmd, ahead) == 0.0
    off = (ahead[0] + 0.3, ahead[1], ahead[2], ahead[3], ahead[4], ahead[5] + 0.01)
    assert one_step_loss(filt, n, cmd, off) == pytest.approx(0.3 + filt.radius * 0.01)


def test_the_set_clearance_is_the_best_backup_and_the_loiters_alone_without_lead_ins():
    rng = random.Random(7)
    obstacles = [((rng.uniform(-60, 60), rng.uniform(-60, 60), rng.uniform(-20, 20)),
                  rng.uniform(3, 15)) for _ in range(4)]  # fmt: skip
    for kw in ({}, {"wind_units": (0.3, -0.1, 0.0), "g_units": G_UNITS, "turn_lag": 1.5}):
        args = ([c for c, _ in obstacles], [r for _, r in obstacles], 90.0, C172P, 1.0, PERIOD,
                K_PHI)  # fmt: skip
        filt = BackupFilter(*args, floor_down=25.0, **kw)
        alone = BackupFilter(*args, floor_down=25.0, leads=(0.0,), **kw)
        longer = 0
        for _ in range(300):
            n = (rng.uniform(-80, 80), rng.uniform(-80, 80), rng.uniform(-30, 30),
                 rng.uniform(-0.8, 0.8), rng.uniform(-0.2, 0.2), rng.uniform(-4, 4))  # fmt: skip
            backups = filt.backups(n)
            assert [b.lead / b.radius for b in backups] == [0, 0, 1, 1, 2, 2, 3, 3]
            # the one pass over the obstacles is the backups' clearances, one by one
            best = max(filt.clearance(b) for b in backups)
            assert filt.set_clearance(n) == pytest.approx(best, abs=1e-12)
            loiters = max(filt.clearance(lo) for lo in filt.loiters(n))
            assert alone.set_clearance(n) == pytest.approx(loiters, abs=1e-12)
            assert loiters <= best
            longer += best > loiters + 1e-9
            bounds = [filt.step_bound(n[2], lead) for lead in filt.leads]
            assert filt.set_margin(n, n[2]) == pytest.approx(
                max(filt.clearance(b) - bounds[i // 2] for i, b in enumerate(backups)), abs=1e-12
            )
            # tried lead-in by lead-in, stopping at the first enough: the same decision
            for enough in (0.0, 1.0):
                first = filt.set_margin(n, n[2], enough)
                assert (first >= enough) == (filt.set_margin(n, n[2]) >= enough)
        assert longer > 30  # the lead-ins enlarge the set


def test_a_lead_in_is_a_segment_then_the_circle_tangent_at_its_end():
    filt = straight_filter([((30.0, -15.0, 0.0), 4.0)])  # beside the lead-in, right of it
    n = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)  # north along x, course 0
    r = filt.radius
    right, left = filt.loiters(n, 2.0)
    assert right.lead_in() == pytest.approx((0.0, 0.0, 2.0 * r, 0.0))
    assert (right.cx, right.cy, left.cx, left.cy) == pytest.approx((2 * r, r, 2 * r, -r))
    # the left loiter's circle passes beside the obstacle too; the segment is 15 - 5 clear
    ring = math.hypot(math.hypot(30.0 - 2 * r, -15.0 + r) - r, 0.0) - 5.0
    assert filt.clearance(left) == pytest.approx(min(15.0 - 5.0, ring))
    # the lever arm of the backup's course: R hypot(lead, 1)
    cmd = command(0.0, 0.0, n)
    ahead = filt.predict(n, cmd)
    off = (*ahead[:5], ahead[5] + 0.01)
    assert one_step_loss(filt, n, cmd, off, 2.0) == pytest.approx(r * math.sqrt(5.0) * 0.01)
    assert filt.step_bound(0.0, 2.0) - filt.step_bound(0.0) == pytest.approx(
        (math.sqrt(5.0) - 1.0) * r * PERIOD * 2.0 * C172P.max_turn_rate
        * C172P.cruise_speed / C172P.floor_speed / 1.0, rel=0.5)  # fmt: skip
    # the distance from a backup: the segment's or the circle's, whichever is nearer
    assert loiter_offset(left, (r, 0.4, 0.0)) == pytest.approx(0.4)
    assert loiter_offset(left, (2 * r, -2 * r, 0.0)) == pytest.approx(0.0, abs=1e-12)


def test_the_backup_flown_is_the_clearest_and_the_shortest_of_equals():
    # open air over a floor 5 units down: every backup is as clear (the floor binds)
    filt = straight_filter([], floor_down=5.0)
    n = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    assert len({filt.clearance(b) for b in filt.backups(n)}) == 1
    assert filt.best_backup(n).lead == 0.0
    # an obstacle on each loiter from the state, 1.35 units from the loiters one radius on:
    # two and three radii on the floor binds, and the shorter of the two is flown
    r = filt.radius
    walled = straight_filter([((0.0, 2.0 * r, 0.0), 2.0), ((0.0, -2.0 * r, 0.0), 2.0)],
                             floor_down=5.0)  # fmt: skip
    assert max(walled.clearance(lo) for lo in walled.loiters(n)) < 0.0
    assert walled.best_backup(n).lead == pytest.approx(2.0 * r)


def test_a_backup_is_held_for_its_dwell_then_handed_back():
    # in open air every prediction is clear: a stored backup is flown for exactly the dwell
    filt = straight_filter([])
    n = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    filt.loiter, filt._flown = filt.loiters(n)[0], 0
    flags = [filt(n, command(0.0, 0.0, n))[1] for _ in range(filt.dwell + 3)]
    assert flags == [True] * filt.dwell + [False] * 3 and filt.loiter is None


def test_the_backup_hands_back_when_any_backup_clears_the_hysteresis():
    # after its dwell the filter hands back iff the best backup of the law's prediction is
    # clear by the step bound plus the hysteresis, a lead-in's included
    rng = random.Random(11)
    obstacles = [((rng.uniform(-40, 40), rng.uniform(-40, 40), 0.0), rng.uniform(3, 9))
                 for _ in range(6)]  # fmt: skip
    filt = straight_filter(obstacles)
    alone = straight_filter(obstacles, leads=(0.0,))
    by_lead_in = 0
    for _ in range(400):
        n = (rng.uniform(-50, 50), rng.uniform(-50, 50), 0.0, 0.0, 0.0, rng.uniform(-4, 4))
        cmd = command(n[5] + rng.uniform(-0.5, 0.5), 0.0, n)
        ahead = filt.predict(n, cmd)
        release = filt.set_margin(ahead, n[2]) >= filt.hysteresis
        by_lead_in += release and alone.set_margin(ahead, n[2]) < filt.hysteresis
        filt.loiter, filt._flown = filt.loiters(n)[0], filt.dwell
        _, over = filt(n, cmd)
        assert over is not release
    assert by_lead_in > 5


def test_the_measured_excess_is_each_backups_loss_against_its_own_bound():
    # a flown course 0.2 rad beyond the predicted one (beyond the envelope's one-period
    # turn): each backup's loss grows with its lever arm R hypot(lead, 1), its bound less
    law = SafeLaw(fixed_course(0.3, 0.0), straight_filter([]), "fixed+backup")
    f = law.filter
    n0 = (0.0, 0.0, 0.0, 0.0, 0.0, 0.3)
    cmd = law(n0)
    ahead = f.predict(n0, cmd)
    n1 = (*ahead[:5], ahead[5] + 0.2)
    law(n1)
    per_lead = [one_step_loss(f, n0, cmd, n1, lead) - f.step_bound(n1[2], lead)
                for lead in f.leads]  # fmt: skip
    assert law.delta_step_excess == pytest.approx(max(per_lead), rel=1e-12)
    assert max(per_lead) == per_lead[-1] > per_lead[0] > 0.0
    assert law.delta_step == pytest.approx(one_step_loss(f, n0, cmd, n1), rel=1e-12)


@pytest.mark.parametrize("offset", [2.0, -2.0])
def test_off_its_lead_in_the_backup_steers_back_to_the_line(offset):
    filt = straight_filter([])
    r = filt.radius
    filt.loiter = filt.loiters((0.0, 0.0, 0.0, 0.0, 0.0, 0.0), 2.0)[0]  # north, +x
    n = (5.0, offset, 0.0, 0.0, 0.0, 0.0)  # east of it (right) or west, heading north
    cmd = filt.backup(n, command(0.0))
    assert cmd.phi3_d == pytest.approx(-math.atan(2.0 * offset / r))  # back towards it
    assert math.copysign(1.0, cmd.omega3) == -math.copysign(1.0, offset)
    assert filt.loiter.lead == 2.0 * r  # still on the lead-in
    filt.backup((2.0 * r + 0.1, 0.0, 0.0, 0.0, 0.0, 0.0), command(0.0))
    assert filt.loiter.lead == 0.0  # past its end: the circle from here on


@pytest.mark.parametrize("mirror", [1.0, -1.0])
def test_where_no_loiter_fits_the_backup_flies_its_lead_in_then_its_circle(mirror):
    # a corridor of obstacles on both sides, 1.5 loiter radii wide: no loiter from inside
    # it is clear, one past its end is; a blind law turns into a wall
    filt = straight_filter([])
    r = filt.radius
    walls = [((x, mirror * side * 1.6 * r, 0.0), 0.5 * r) for x in (5.0, 12.0)
             for side in (1.0, -1.0)]  # fmt: skip
    filt = straight_filter(walls)
    n = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    assert max(filt.clearance(lo) for lo in filt.loiters(n)) < 0.0 <= filt.set_clearance(n)
    vehicle, flags, least, leads = PointMass(n, C172P), [], math.inf, set()
    centers = [c for c, _ in walls]
    for _ in range(round(60.0 / PERIOD)):
        m = vehicle.state()
        cmd, over = filt(m, command(mirror * 1.2, 0.0, m))  # into the left (right) wall
        flags.append(over)
        if over:
            leads.add(round(filt.loiter.lead / r, 6))
            assert loiter_offset(filt.loiter, m) < 0.3
        vehicle.step(cmd, PERIOD)
        least = min(least, *(math.dist(vehicle.p, c) - rr for c, (_, rr) in
                             zip(centers, walls, strict=True)))  # fmt: skip
    assert least > 1.0 and sum(flags) > 0
    assert 0.0 in leads and max(leads) > 0.0  # a lead-in, then its circle (the lead flown)


def test_a_backwards_command_is_predicted_as_the_motion_it_asks_for():
    # the paper's law on the front side steers the nose along +grad V (phi3_d + pi is the
    # motion): predicted as the guidance adapter flies it, straight on here
    filt = straight_filter([])
    n = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    cmd = command(math.pi, 0.0)._replace(omega3=5.0, backwards=1.0)
    ahead = filt.predict(n, cmd)
    assert ahead[5] == 0.0 and ahead[1] == 0.0
    assert ahead[0] == pytest.approx(C172P.cruise_speed * PERIOD)
