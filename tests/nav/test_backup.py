"""The backups' geometry (:mod:`nav.backup`): closed forms of a lead-in, of the segment
distance and of the step bound, and the wind's loiter radius against a sampled circle."""

from __future__ import annotations

import math
import random

import pytest

from nav.backup import MAX_LEVEL_GAMMA, Loiter, loiter_radius, segment_distance, step_bound
from tests.nav.test_safety import C172P, PERIOD


@pytest.mark.parametrize("side", [1.0, -1.0])
@pytest.mark.parametrize("course", [0.0, 0.7, -2.5])
def test_a_lead_in_ends_where_its_circle_is_tangent_to_the_course(side, course):
    r, lead = 5.0, 12.0
    c, s = math.cos(course), math.sin(course)
    x1, y1 = 3.0 + lead * c, -1.0 + lead * s  # from (3, -1) along the course
    loiter = Loiter(x1 - side * r * s, y1 + side * r * c, r, side, 0.0, 0.0, 0.0, 0.0,
                    lead, course)  # fmt: skip
    x0, y0, xe, ye = loiter.lead_in()
    assert (x0, y0) == pytest.approx((3.0, -1.0), abs=1e-12)
    assert (xe, ye) == pytest.approx((x1, y1), abs=1e-12)
    # the end is on the circle, and the radius there is square to the course
    assert math.hypot(xe - loiter.cx, ye - loiter.cy) == pytest.approx(r, abs=1e-12)
    assert (xe - loiter.cx) * c + (ye - loiter.cy) * s == pytest.approx(0.0, abs=1e-12)
    point = loiter._replace(lead=0.0).lead_in()
    assert point == pytest.approx((x1, y1, x1, y1), abs=1e-12)


def test_the_segment_distance_in_its_three_regions_and_on_a_point():
    a, b = (0.0, 0.0), (10.0, 0.0)
    assert segment_distance(4.0, 3.0, *a, *b) == pytest.approx(3.0)  # square to it
    assert segment_distance(4.0, -3.0, *a, *b) == pytest.approx(3.0)
    assert segment_distance(-3.0, 4.0, *a, *b) == pytest.approx(5.0)  # before its start
    assert segment_distance(13.0, -4.0, *a, *b) == pytest.approx(5.0)  # past its end
    assert segment_distance(1.0, 1.0, 2.0, 2.0, 2.0, 2.0) == pytest.approx(math.sqrt(2.0))
    rng = random.Random(3)
    for _ in range(200):  # either way round, and no nearer than any sampled point of it
        p, q, r = ([rng.uniform(-20, 20) for _ in range(2)] for _ in range(3))
        d = segment_distance(*p, *q, *r)
        assert d == pytest.approx(segment_distance(*p, *r, *q), abs=1e-12)
        sampled = min(math.dist(p, (q[0] + t / 500 * (r[0] - q[0]), q[1] + t / 500 * (r[1] - q[1])))
                      for t in range(501))  # fmt: skip
        assert d <= sampled + 1e-12 and sampled - d < 0.1


def test_the_step_bound_is_linear_in_the_lever_arm_with_its_closed_form_terms():
    v_max, h, k = 1.2, PERIOD, 0.8
    calm = [step_bound(C172P, arm, v_max, 0.0, h, k) for arm in (0.0, 10.0, 20.0)]
    v_lo = min(C172P.floor_speed, C172P.cruise_speed)
    omega_hi = C172P.max_turn_rate * C172P.cruise_speed / v_lo
    g = MAX_LEVEL_GAMMA
    tans = math.tan(min(C172P.max_climb, g)) + math.tan(min(C172P.max_descent, g))
    assert calm[0] == pytest.approx(2.0 * v_max * h + v_max * tans / k, rel=1e-12)
    slope = h * (omega_hi + C172P.max_turn_rate)  # calm: the prediction's cap as it is
    assert calm[1] - calm[0] == pytest.approx(10.0 * slope, rel=1e-12)
    assert calm[2] - calm[1] == pytest.approx(10.0 * slope, rel=1e-12)
    # a wind adds to the ground speed and to both course caps, and grows them without bound
    # as it nears the floor speed
    windy = step_bound(C172P, 10.0, v_max, 0.3, h, k)
    assert windy > calm[1]
    assert step_bound(C172P, 10.0, v_max, v_lo, h, k) == math.inf


@pytest.mark.parametrize("wind", [0.0, 0.1, 0.28, 0.6, 1.0])
def test_wind_loiter_radius_against_a_sampled_circle(wind):
    # on a circle over ground the heading rate is V_g^2 / (R V cos(crab)): sampled over the
    # circle (every course relative to the wind) its largest value is the cap over
    # radius_factor
    v, cap = C172P.cruise_speed, C172P.max_turn_rate
    r = loiter_radius(v / cap, v, wind, 1.1)
    worst = 0.0
    for i in range(720):
        chi = i * math.tau / 720  # the course; the wind from the north, w.l.o.g.
        cross, along = wind * math.sin(chi), wind * math.cos(chi)
        air_along = math.sqrt(v * v - cross * cross)
        v_g = air_along + along
        worst = max(worst, v_g * v_g / (r * air_along))  # V cos(crab) = air_along
    assert worst == pytest.approx(cap / 1.1, rel=1e-12)  # downwind, chi = 0
    with pytest.raises(ValueError, match="below the airspeed"):
        loiter_radius(v / cap, v, v, 1.1)
