"""``[control] safety = "backup"`` on the aircraft models (docs/safety.md, "Wiring"): the
law is flown under :func:`nav.safe_law.safe_law`, the flag column ``safety_override`` is the
layer's per-sample override and each aircraft section's ``safety`` summary its share."""

from __future__ import annotations

import numpy as np
import pytest

import nav
from dnfsim.log.reader import load_channels
from dnfsim.models.envelope import fly_envelope
from dnfsim.runner import run_case
from fdm_bridge import load_profile
from fdm_bridge.errors import ProfileError
from fdm_bridge.flight import fly
from fdm_bridge.flight_result import FLIGHT_FLAGS
from fdm_bridge.guidance import G0_MPS2
from fdm_bridge.setup import Setup
from nav.safe_law import SafeLaw, loiter_offset
from tests.conftest import SCENARIOS

pytestmark = pytest.mark.jsbsim  # the last test flies JSBSim (`make test-fast` leaves it out)

BACKUP = ["control.safety=backup"]


@pytest.fixture(scope="module")
def paper():
    return nav.load_scenario(SCENARIOS / "paper.toml")


def test_blind_pure_pursuit_collides_without_the_layer_and_not_with_it(paper, tmp_path):
    """paper.toml on the c172p's envelope rung: pure pursuit ignores the obstacles."""
    off = run_case(paper, "envelope:c172p", tmp_path / "off", log=False, law="pure-pursuit")
    on = run_case(nav.with_settings(paper, BACKUP), "envelope:c172p", tmp_path / "on",
                  log=False, law="pure-pursuit")  # fmt: skip
    assert off["envelope"]["status"] == "collision" and off["envelope"]["safety"] is None
    assert off["envelope"]["law"] == "pure-pursuit"
    env = on["envelope"]
    assert env["status"] != "collision" and env["law"] == "pure-pursuit+backup"
    assert min(env["min_clearance"]["obstacles"]) > 0 and env["min_clearance"]["boundary"] > 0
    safety = env["safety"]
    assert safety["mode"] == "backup" and safety["margin"] == pytest.approx(30.0 / 36.0)  # c172p
    assert 0 < safety["override_share"] < 1 and safety["override_time_s"] > 0
    assert on["kinematic"].get("safety") is None  # the kinematic law has no vehicle


def test_the_flag_column_is_the_layers_per_sample_override(paper):
    s = nav.with_settings(paper, BACKUP)
    setup = Setup.of(s, load_profile("c172p"))
    made = setup.make_law("pure-pursuit", "envelope")
    assert isinstance(made, SafeLaw)
    flown: list[bool] = []

    class Recording(SafeLaw):  # the layer's own decisions, as it makes them
        def __call__(self, n):
            cmd = super().__call__(n)
            flown.append(self.last_overridden)
            return cmd

    law = Recording(made.law, made.filter, made.name)
    flight = fly_envelope(setup, law)
    flag = flight.flags[:, FLIGHT_FLAGS.index("safety_override")]
    assert flag.tolist() == flown and flag.sum() == law.overrides > 0
    assert len(flag) == law.samples
    # the summary's take-overs: the runs of overridden samples
    runs = sum(f and (i == 0 or not flown[i - 1]) for i, f in enumerate(flown))
    assert flight.safety_summary(0.0)["takeovers"] == runs >= 1


def test_without_the_layer_the_law_is_not_wrapped_and_the_flag_is_zero(paper):
    setup = Setup.of(paper, load_profile("c172p"))
    law = setup.make_law("pure-pursuit")
    assert not isinstance(law, SafeLaw)
    flight = fly_envelope(setup, law)
    assert not flight.flags[:, FLIGHT_FLAGS.index("safety_override")].any()


def test_a_short_jsbsim_flight_under_the_layer_logs_the_flag(paper, tmp_path):
    """40 s: past where the unfiltered flight hits obstacle 0 (33 s), so the layer has flown."""
    s = nav.with_settings(paper, [*BACKUP, "flight.duration=40"])
    summary = run_case(s, "jsbsim:c172p", tmp_path, law="pure-pursuit")
    assert summary["jsbsim"]["law"] == "pure-pursuit+backup"
    assert summary["jsbsim"]["safety"]["mode"] == "backup"
    logged = np.asarray(
        load_channels(tmp_path / "run.mcap")["/jsbsim/reference"]["safety_override"]
    )
    assert logged.size > 0 and set(np.unique(logged)) <= {0, 1}
    share = summary["jsbsim"]["safety"]["override_share"]
    assert share > 0 and logged.mean() == pytest.approx(share, abs=1e-9)


def test_a_jsbsim_flight_with_sensor_errors_measures_its_premise_on_the_truth(paper):
    """40 s of blind pursuit under the layer, the suite's sensor errors: the flight measures
    ``delta_L`` on its true states against the backups flown, and ``e`` from the truth and
    what the law saw; the filter was inflated by the sensors' bound."""
    sensors = ["sensors.position_sigma_m=5.0", "sensors.course_sigma_deg=1.0",
               "sensors.latency_s=0.2"]  # fmt: skip
    s = nav.with_settings(paper, [*BACKUP, "flight.duration=40", *sensors])
    setup = Setup.of(s, load_profile("c172p"))
    law = setup.make_law("pure-pursuit", "jsbsim")
    flight = fly(s, setup.profile, law=law)
    m = flight.safety_measured
    assert law.flown and m["sensing_inflation"] == law.filter.sensing_inflation > 0.5
    truth = max(loiter_offset(b, flight.n[k + 1]) for k, b in law.flown if k + 1 < len(flight.n))
    assert m["delta_loiter"] == pytest.approx(truth, rel=1e-12)
    error = np.linalg.norm(flight.n[:, :3] - flight.sensed[:, :3], axis=1).max()
    assert m["sensing_error"] == pytest.approx(error, rel=1e-12) and error > 0.3


def test_the_profiles_safety_table_is_the_default_a_scenario_key_overrides(paper):
    profile = load_profile("c172p").with_overrides({"safety.margin_m": 90.0,
                                                    "safety.turn_lag_s": 3.0})  # fmt: skip
    setup = Setup.of(nav.with_settings(paper, BACKUP), profile)
    assert setup.safety_margin == pytest.approx(90.0 / 36.0)
    assert setup.safety_turn_lag_s == 3.0
    reduced = setup.make_law("pure-pursuit", "reduced")
    envelope = setup.make_law("pure-pursuit", "envelope")
    assert isinstance(reduced, SafeLaw) and isinstance(envelope, SafeLaw)
    assert reduced.filter.turn_lag == 3.0 and envelope.filter.turn_lag == 0.0  # turns at once
    keyed = nav.with_settings(paper, [*BACKUP, "control.safety_margin=1.5"])
    assert Setup.of(keyed, profile).safety_margin == 1.5


def test_the_layer_turns_at_the_aircrafts_own_turn(paper):
    """The layer's turn rate of a bank (its ``g_units``) is the profile's turn efficiency
    times gravity: the f16 slips in its turns (0.78), the c172p does not (1)."""
    for name, eta in (("f16", 0.78), ("c172p", 1.0)):
        setup = Setup.of(nav.with_settings(paper, BACKUP), load_profile(name))
        layer = setup.make_law("pure-pursuit", "reduced")
        assert isinstance(layer, SafeLaw)
        assert layer.filter.g_units == pytest.approx(eta * G0_MPS2 / setup.metres_per_unit)


def test_a_bad_profile_safety_key_is_one_line():
    with pytest.raises(ProfileError) as err:
        load_profile("c172p").with_overrides({"safety.margin_m": 0.0})
    assert str(err.value).endswith("safety.margin_m: must be > 0, got 0")
