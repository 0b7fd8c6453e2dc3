"""JSBSim's step is set before the model loads (fdm_bridge.build.load_fdm): the inner loop's
control components take it when they are built, so a flight at 240 Hz flies the same
inner loop as at 120 Hz (set after the load, its rate limits ran twice as fast)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from fdm_bridge import load_profile
from fdm_bridge.aircraft import Aircraft
from fdm_bridge.frames import GeoReference
from fdm_bridge.trim import InitialCondition

pytestmark = pytest.mark.jsbsim


def _bank_step(rate_hz: float) -> np.ndarray:
    """The bank (deg) at 20 Hz over 4 s of a 30 deg bank reference from a trimmed start."""
    profile = load_profile("c172p")
    with Aircraft(profile, dt_s=1.0 / rate_hz) as aircraft:
        s0 = aircraft.start(InitialCondition(ref=GeoReference(h_m=profile.trim.altitude_m)))
        steps = round(rate_hz / 20.0)
        bank = []
        for _ in range(80):
            bank.append(math.degrees(aircraft.state().euler_rad[0]))
            aircraft.set_references(s0.course_rad, 0.0, math.radians(30.0), s0.airspeed_mps,
                                    False)  # fmt: skip
            aircraft.run(steps)
    return np.array(bank)


def test_the_inner_loop_is_the_same_at_twice_the_rate():
    at_120, at_240 = _bank_step(120.0), _bank_step(240.0)
    assert at_120[-1] == pytest.approx(30.0, abs=5.0)  # rolled in (4 s, overshooting)
    # the same inner loop: the roll-ins agree (0.009 deg; 12.3 deg with the step set after)
    assert np.max(np.abs(at_240 - at_120)) < 1.0
