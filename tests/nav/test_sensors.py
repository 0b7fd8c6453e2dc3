"""The sensors' error bound (:func:`nav.sensors.error_bound`): its closed form, the tail
probability its docstring states, and what the sensors then draw against it. The noise
model itself is tested with the flights in ``tests/fdm_bridge/test_environment.py``."""

from __future__ import annotations

import math

import numpy as np
import pytest

from nav.sensors import BOUND_SIGMAS, PERFECT, SensorParams, Sensors, error_bound

SUITE = SensorParams(position_sigma_m=5.0, attitude_sigma_deg=0.5, course_sigma_deg=1.0,
                     airspeed_sigma_mps=0.5, latency_s=0.2)  # fmt: skip
"""The suite's ``sensors`` family."""


def test_the_bound_is_five_sigmas_the_bias_and_the_staleness():
    b = error_bound(SUITE, 36.0)
    assert b.position_noise == pytest.approx(5.0 * 5.0 / 36.0, rel=1e-15)
    assert b.course_noise == pytest.approx(math.radians(5.0), rel=1e-15)
    assert (b.position_bias, b.latency_s, b.hold_s) == (0.0, 0.2, 0.0)
    biased = SensorParams(position_sigma_m=2.0, position_bias_m=(3.0, 4.0, 12.0),
                          course_bias_deg=7.0, update_rate_hz=4.0)  # fmt: skip
    b = error_bound(biased, 2.0, sigmas=3.0)
    assert b.position_noise == 3.0 and b.position_bias == pytest.approx(6.5, rel=1e-15)
    assert b.course_noise == 0.0  # the course's bias is not in the bound (its docstring)
    assert (b.latency_s, b.hold_s) == (0.0, 0.25)
    assert error_bound(SensorParams(), 36.0) == PERFECT


def test_the_stated_tail_probabilities():
    """``P(chi2_3 > 25)`` in closed form (``erfc(sqrt(x/2)) + sqrt(2x/pi) exp(-x/2)``) and a
    normal's two tails at 5 sigma, as the docstring of ``BOUND_SIGMAS`` states them."""
    x = BOUND_SIGMAS**2
    chi2_3 = math.erfc(math.sqrt(x / 2.0)) + math.sqrt(2.0 * x / math.pi) * math.exp(-x / 2.0)
    assert chi2_3 == pytest.approx(1.5e-5, rel=0.05)
    assert math.erfc(BOUND_SIGMAS / math.sqrt(2.0)) == pytest.approx(5.7e-7, rel=0.01)


def test_drawn_errors_stay_within_the_bound_but_rarely():
    """40 000 samples of the suite's sensors on a still truth: the position's norm within the
    bound but for ``P(chi2_3 > 25) n`` of them (0.6 expected), the course within it always;
    at 3 sigmas the bound is exceeded ~1 000 times."""
    mpu, n = 36.0, 40_000
    sensors = Sensors(SensorParams(position_sigma_m=5.0, course_sigma_deg=1.0), 0.05, mpu, 4)
    truth = (1.0, 2.0, 3.0, 0.1, 0.0, 0.5, 50.0)
    seen = np.array([sensors(0.05 * k, truth) for k in range(n)])
    pos = np.linalg.norm(seen[:, :3] - truth[:3], axis=1)
    course = np.abs(seen[:, 5] - truth[5])
    bound = error_bound(SensorParams(position_sigma_m=5.0, course_sigma_deg=1.0), mpu)
    assert (pos > bound.position_noise).sum() <= 3
    assert (course <= bound.course_noise).all()
    loose = error_bound(SensorParams(position_sigma_m=5.0), mpu, sigmas=3.0)
    assert (pos > loose.position_noise).sum() > 500
