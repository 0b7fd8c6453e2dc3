"""The safety layer with sensor errors (docs/safety.md, A8): the step bound grows by the
difference of two sensed states' noises and a held fix's jump, every obstacle, the boundary
and the floor are inflated by how far the truth may be from the sensed position, and a
backup's demanded course is low-passed; with perfect sensors nothing changes."""

from __future__ import annotations

import math

import numpy as np
import pytest

from nav.backup import step_bound
from nav.safe_law import SafeLaw
from nav.safety import SENSED_COURSE_TAU_S, BackupFilter
from nav.sensors import PERFECT, ErrorBound
from tests.nav.test_safety import C172P, K_PHI, PERIOD, command, fly_straight, straight_filter

STILL = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)

SENSED = ErrorBound(position_noise=0.7, course_noise=math.radians(5.0), position_bias=0.3,
                    latency_s=0.2, hold_s=0.25)  # fmt: skip


@pytest.mark.parametrize("lever", [0.0, 10.5, 33.2])
def test_the_step_bound_grows_by_the_noises_difference_and_a_fixs_jump(lever):
    airspeed, wind = 1.6, 0.2
    args = (C172P, lever, airspeed, wind, PERIOD, 1.0)
    grown = step_bound(*args, SENSED) - step_bound(*args)
    noise = math.sqrt(2.0) * (SENSED.position_noise + lever * SENSED.course_noise)
    assert grown == pytest.approx(noise + (airspeed + wind) * SENSED.hold_s, rel=1e-12)
    assert step_bound(*args, PERFECT) == step_bound(*args)


def test_the_filter_inflates_by_the_sensed_positions_bound():
    obstacles = [((50.0, 0.0, 0.0), 5.0), ((0.0, 60.0, -3.0), 8.0)]
    plain = BackupFilter([c for c, _ in obstacles], [r for _, r in obstacles], 1000.0, C172P,
                         1.0, PERIOD, K_PHI, floor_down=40.0)  # fmt: skip
    sensed = BackupFilter([c for c, _ in obstacles], [r for _, r in obstacles], 1000.0, C172P,
                          1.0, PERIOD, K_PHI, floor_down=40.0, sensing=SENSED)  # fmt: skip
    v_max = C172P.cruise_speed  # calm, no true airspeed aloft: V_g,max is the cruise
    e_s = SENSED.position_noise + SENSED.position_bias + v_max * (0.2 + 0.25)
    assert sensed.sensing_inflation == pytest.approx(e_s, rel=1e-12)
    assert plain.sensing_inflation == 0.0
    for (*_, r_plain), (*_, r_sensed) in zip(plain.obstacles, sensed.obstacles, strict=True):
        assert r_sensed - r_plain == pytest.approx(e_s, rel=1e-12)
    assert plain.boundary - sensed.boundary == pytest.approx(e_s, rel=1e-12)
    assert plain.floor - sensed.floor == pytest.approx(e_s, rel=1e-12)
    n = (0.0, 0.0, 0.0, 0.0, 0.0, 0.3)
    lead = sensed.leads[-1]
    assert sensed.step_bound(0.0, lead) - plain.step_bound(0.0, lead) == pytest.approx(
        math.sqrt(2.0) * (0.7 + sensed.radius * math.hypot(lead, 1.0) * SENSED.course_noise)
        + v_max * 0.25, rel=1e-12)  # fmt: skip
    assert sensed.set_clearance(n) < plain.set_clearance(n) - e_s + 1e-12


def test_the_override_comes_earlier_by_the_inflation_and_the_noise():
    """North along y = 0 at an obstacle ahead: the first override one sample before the right
    loiter comes within its step bound of the sphere inflated by the margin and ``e_s``."""
    d, radius = 100.0, 10.0
    filt = straight_filter([((d, 0.0, 0.0), radius)], sensing=SENSED)
    r, rr = filt.radius, radius + 1.0 + filt.sensing_inflation + filt.step_bound(0.0)
    x_star = d - math.sqrt((r + rr) ** 2 - r * r)
    states, flags, _ = fly_straight(filt, (0.0, 0.0, 0.0, 0.0, 0.0, 0.0), 0.0, 2000)
    k = flags.index(True)
    assert x_star - C172P.cruise_speed * PERIOD <= states[k][0] < x_star


def test_the_backups_demanded_course_is_low_passed_only_with_sensing_errors():
    """A sensed position that jumps 0.5 units off the circle moves a backup's demanded course
    by the low-pass's share of the jump (period / (tau + period)), at once without sensor
    errors; a new backup starts from its own unfiltered demand."""
    share = PERIOD / (SENSED_COURSE_TAU_S + PERIOD)
    n0 = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    n1 = (0.0, -0.5, 0.0, 0.0, 0.0, 0.0)  # off the right loiter, outwards
    moved = {}
    for name, sensing in (("plain", PERFECT), ("sensed", SENSED)):
        filt = straight_filter([], sensing=sensing)
        filt.loiter = filt.loiters(n0)[0]
        first = filt.backup(n0, command(0.0)).phi3_d
        moved[name] = filt.backup(n1, command(0.0)).phi3_d - first
        assert first == pytest.approx(0.0, abs=1e-12)  # on the circle, along its tangent
    assert moved["plain"] > 0.02
    assert moved["sensed"] == pytest.approx(share * moved["plain"], rel=1e-9)


def test_a_new_backup_starts_from_its_own_demand_not_the_last_backups():
    """The low-pass is reset when the filter takes over again: the first demanded course of
    a new backup is that backup's own."""
    filt = straight_filter([((60.0, 0.0, 0.0), 10.0)], sensing=SENSED)
    filt.loiter = filt.loiters(STILL)[0]
    filt.backup(STILL, command(0.0))
    filt.backup((0.0, -3.0, 0.0, 0.0, 0.0, 0.0), command(0.0))  # the low-pass moves off 0
    filt.loiter = None
    n = (40.0, 0.0, 0.0, 0.0, 0.0, 0.0)  # heading at the obstacle: the filter takes over
    cmd, over = filt(n, command(0.0, 0.0, n))
    fresh = straight_filter([((60.0, 0.0, 0.0), 10.0)], sensing=SENSED)
    assert over and fresh(n, command(0.0, 0.0, n)) == (cmd, True)


def test_the_premise_fails_where_the_truth_strays_beyond_the_inflation():
    """No backup flown, a truth 5 units from what was seen: ``e`` exceeds ``m + e_s`` (1 +
    1.44 units) and the premise cannot hold, whatever ``delta_L``; 1 unit away it holds."""
    law = SafeLaw(lambda n: command(0.0), straight_filter([], sensing=SENSED), "still")
    law(STILL)
    seen = np.zeros((3, 7))
    for offset, held in ((5.0, False), (1.0, True)):
        truth = seen.copy()
        truth[1, 1] = offset
        m = law.measured(truth, seen)
        assert (m["sensing_error"], m["delta_loiter"], m["premise_held"]) == (offset, 0.0, held)


def test_delta_l_is_the_true_state_after_each_overridden_sample():
    """A backup flown at sample 0 is measured against the truth at sample 1, the state its
    command led to (not the one it was computed at)."""
    filt = straight_filter([], sensing=SENSED)
    law = SafeLaw(lambda n: command(0.0), filt, "still")
    loiter = filt.loiters(STILL)[0]
    law.flown = [(0, loiter)]
    truth = np.zeros((2, 7))
    truth[0, 1] = 4.0  # 4 units off the circle's tangent point: not counted
    truth[1, 1] = -2.0  # 2 units outside the right circle (centre (0, R))
    m = law.measured(truth, truth)
    assert m["delta_loiter"] == pytest.approx(2.0, rel=1e-12)


def test_the_truths_path_meanwhile_is_at_the_obstacles_own_altitude():
    """With the true airspeed growing aloft, an obstacle high up is inflated by the faster
    path of its altitude (at its top), one low down by the slower, the floor by the
    slowest; ``sensing_inflation`` is the smallest."""
    ratio = lambda down: 1.0 - 0.01 * down  # noqa: E731 (10 % faster 10 units up)
    obstacles = [((50.0, 0.0, -20.0), 5.0), ((0.0, 60.0, 10.0), 5.0)]
    filt = BackupFilter([c for c, _ in obstacles], [r for _, r in obstacles], 1000.0, C172P,
                        1.0, PERIOD, K_PHI, floor_down=40.0, true_per_calibrated=ratio,
                        sensing=SENSED)  # fmt: skip
    position, stale = 0.7 + 0.3, 0.2 + 0.25
    tops = (-20.0 - 5.0 - 1.0 - position, 10.0 - 5.0 - 1.0 - position)
    for (*_, rr), top in zip(filt.obstacles, tops, strict=True):
        expected = 5.0 + 1.0 + position + filt.speeds_at(top)[1] * stale
        assert rr == pytest.approx(expected, rel=1e-12)
    high, low = (rr for *_, rr in filt.obstacles)
    floor = position + filt.speeds_at(40.0)[1] * stale
    assert high > low > 5.0 + 1.0 + floor
    assert filt.sensing_inflation == pytest.approx(floor, rel=1e-12)
    assert filt.floor == pytest.approx(40.0 - 1.0 - floor, rel=1e-12)
