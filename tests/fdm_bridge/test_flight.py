"""The DNF law flown on JSBSim: guidance translations, closed-loop runs, determinism."""

import math

import numpy as np
import pytest

import nav
from dnfsim.compare import compare, distance_to_path
from fdm_bridge import Aircraft, ProfileError, load_profile
from fdm_bridge.flight import fly
from fdm_bridge.flight_result import FLIGHT_STATUSES, takeovers
from fdm_bridge.setup import Setup
from tests.conftest import SCENARIOS

pytestmark = pytest.mark.jsbsim  # flies JSBSim (`make test-fast` leaves it out)


@pytest.fixture(scope="module")
def c172p():
    return load_profile("c172p")


@pytest.fixture(scope="module")
def approach_flight(c172p):
    return fly(nav.load_scenario(SCENARIOS / "c172p-approach.toml"), c172p)


def test_c172p_arrives_aligned_on_the_approach_scenario(approach_flight):
    s = approach_flight.summary()
    assert s["status"] == "arrived", s["detail"]
    assert s["capture"]["aligned"] and abs(s["capture"]["heading_error_deg"]) <= 15.0
    # it flies on past the capture to the true closest approach, through the gate
    assert s["t_end"] > s["closest_approach"]["t"] > s["capture"]["t"]
    assert s["closest_approach"]["distance"] < s["capture"]["position_error"]
    assert s["gate"] is not None and s["gate"]["miss"] <= 5.0
    assert min(s["min_clearance"]["obstacles"]) > 0 and s["min_clearance"]["boundary"] > 0
    assert s["max_load_factor"] < 3.0 and s["max_alpha_deg"] < 15.0


def test_surface_rate_limits_hold_from_the_first_step(approach_flight):
    """The inner loop's actuators start at the trimmed commands: no sample-to-sample change
    of a surface command beyond its rate limit, the first one included."""
    act = approach_flight.profile.actuators
    rates = [act.aileron_rate_per_s, act.elevator_rate_per_s, act.rudder_rate_per_s,
             act.throttle_rate_per_s]  # fmt: skip
    change = np.abs(np.diff(approach_flight.surfaces, axis=0)) / np.diff(approach_flight.t)[:, None]
    kept = 2 * np.finfo(np.float32).eps / 0.05  # the commands are kept in float32
    assert np.all(change <= np.array(rates) * (1 + 1e-9) + kept)
    assert change[0, 0] > 0.1 * act.aileron_rate_per_s  # the first step does move the aileron


def test_comparison_on_the_approach_scenario(approach_flight):
    kin = nav.simulate(approach_flight.scenario)
    c = compare(kin, approach_flight)
    assert c["status"]["jsbsim"] == "arrived"
    # measured: the flown path stays within ~10 units of the kinematic one
    assert 0 < c["cross_track_rms"] < c["cross_track_max"] < 20.0
    assert c["capture_time_ratio"] > 1.0  # an aircraft at ~1.5 units/s is slower here


def test_distance_to_path_closed_form():
    path = np.array([[0.0, 0.0, 0.0], [10.0, 0.0, 0.0], [10.0, 10.0, 0.0]])
    d, i = distance_to_path(np.array([[5.0, 3.0, 0.0], [12.0, 5.0, 4.0], [-3.0, 4.0, 0.0]]), path)
    np.testing.assert_allclose(d, [3.0, math.hypot(2, 4), 5.0])
    np.testing.assert_array_equal(i, [0, 1, 0])


@pytest.mark.parametrize("seed", range(6))
def test_distance_to_path_equals_testing_every_segment(seed):
    """The pruned search against the brute force over all segments, on random walks (some
    with the vehicle at rest for half of them) and points near or far from them."""
    rng = np.random.default_rng(seed)
    path = np.cumsum(rng.normal(0.0, rng.uniform(0.05, 5.0), (300, 3)), axis=0)
    if seed % 2:
        path[150:] = path[150]
    points = np.r_[rng.uniform(-100, 100, (200, 3)), path[::3] + rng.normal(0, 0.5, (100, 3))]
    a, ab = path[:-1], path[1:] - path[:-1]
    s = np.einsum("nmj,mj->nm", points[:, None] - a[None], ab)
    s = np.clip(s / np.maximum(np.einsum("ij,ij->i", ab, ab), 1e-300), 0.0, 1.0)
    brute = np.linalg.norm(points[:, None] - (a[None] + s[..., None] * ab[None]), axis=2)
    d, i = distance_to_path(points, path, chunk=64)
    np.testing.assert_allclose(d, brute.min(axis=1), rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(brute[np.arange(len(points)), i], d, rtol=1e-12, atol=1e-12)


def test_flight_is_deterministic(c172p):
    s = nav.load_scenario(SCENARIOS / "c172p-approach.toml").with_overrides(
        flight={"duration": 20.0}
    )
    a, b = fly(s, c172p), fly(s, c172p)
    assert np.array_equal(a.p_ned_m, b.p_ned_m) and np.array_equal(a.law, b.law)
    assert a.summary() == b.summary()
    with Aircraft(c172p) as reused:  # a second flight on one aircraft repeats a fresh one
        fly(s.with_overrides(start={"position": [-60.0, 10.0, 0.0]}), c172p, aircraft=reused)
        c = fly(s, c172p, aircraft=reused)
    assert np.array_equal(a.p_ned_m, c.p_ned_m) and np.array_equal(a.law, c.law)


def test_paper_bank_mode_loses_the_aircraft(c172p):
    """The finding as a closed loop (docs/findings.md, finding 5): phi1_d of
    eq. (4b) banks the aircraft away from the turn the law asks for; measured here: into the
    world boundary within seconds, while the coordinated bank is still flying at 60 s."""
    s = nav.load_scenario(SCENARIOS / "paper.toml")
    coordinated = fly(s.with_overrides(flight={"duration": 60.0}), c172p).summary()
    paper = fly(s.with_overrides(flight={"duration": 60.0, "bank": "paper"}), c172p).summary()
    assert coordinated["status"] == "timeout"
    assert paper["status"] in set(FLIGHT_STATUSES) - {"arrived", "captured", "timeout"}
    assert paper["t_end"] < 30.0


def test_finish_line_comes_from_the_scenario_or_the_profile(c172p, tmp_path):
    import dataclasses

    from fdm_bridge import Capture

    s = nav.load_scenario(SCENARIOS / "c172p-approach.toml")
    f = Setup.of(s, c172p).finish
    assert (f.capture_radius, f.heading_tolerance, f.gamma_tolerance) == pytest.approx(
        (5.0, math.radians(15), math.radians(10))
    )
    wide = dataclasses.replace(c172p, capture=Capture(radius=9.0))
    data = s.to_dict()
    data["flight"] = {}  # the approach scenario sets all three: drop them
    bare = nav.scenario_from_dict(data)
    assert Setup.of(bare, wide).finish.capture_radius == 9.0  # the profile's
    assert Setup.of(bare, wide).finish.gate_radius == 9.0  # the gate defaults to it
    assert Setup.of(s, wide).finish.capture_radius == 5.0  # the scenario's wins
    text = c172p.source.read_text().replace("heading_tolerance_deg = 15.0 ", "colour = 1 ")
    bad = tmp_path / "bad.toml"
    bad.write_text(text)
    with pytest.raises(ProfileError, match=r"capture\.colour: unknown key"):
        load_profile(bad)


def test_a_flight_model_failure_still_hands_every_sample_to_the_observer(c172p):
    """JSBSim failing mid-flight (forced here after 67 guidance steps): the exception comes
    through, and the observer has received every sample taken, in SI blocks."""
    from fdm_bridge import FlightModelError
    from fdm_bridge.flight import SAMPLE_FIELDS

    s = nav.load_scenario(SCENARIOS / "c172p-approach.toml")
    blocks = []
    with Aircraft(c172p) as aircraft:
        calls = 0
        run = aircraft.run

        def failing_run(n_steps):
            nonlocal calls
            calls += 1
            if calls > 67:
                raise FlightModelError("injected")
            run(n_steps)

        aircraft.run = failing_run
        with pytest.raises(FlightModelError, match="injected"):
            fly(s, c172p, observer=blocks.append, aircraft=aircraft)
    samples = np.concatenate(blocks)
    assert samples.shape == (68, len(SAMPLE_FIELDS))
    assert [len(b) for b in blocks] == [20, 20, 20, 8]
    np.testing.assert_allclose(np.diff(samples[:, 0]), 0.05)  # t, s


@pytest.mark.parametrize("cut", ["after the store kept it", "after it was handed on"])
def test_a_ctrl_c_inside_a_block_hand_over_keeps_no_sample_twice(c172p, monkeypatch, cut):
    """A Ctrl-C between the store keeping a block and the flight clearing its pending
    samples (the flight's last ``emit`` then sees them again), or inside the observer: the
    store and the observer (the log) get each sample once, in time order. Seen once in CI: a
    Ctrl-C'd run's log held one second of samples twice and could not be read back."""
    from fdm_bridge.flight import SampleStore

    kept, stores, seen = SampleStore.append, [], []

    def append(self, block):
        out = kept(self, block)
        stores.append(self)
        if len(stores) == 2 and cut == "after the store kept it":
            raise KeyboardInterrupt
        return out

    def observe(block):
        seen.append(block[:, 0].copy())
        if len(seen) == 2 and cut == "after it was handed on":
            raise KeyboardInterrupt

    monkeypatch.setattr(SampleStore, "append", append)
    s = nav.load_scenario(SCENARIOS / "c172p-approach.toml").with_overrides(
        flight={"duration": 4.0}
    )
    with pytest.raises(KeyboardInterrupt):
        fly(s, c172p, observer=observe)
    t_store = stores[0].column(0)
    assert len(t_store) >= 40 and np.all(np.diff(t_store) > 0)
    t_seen = np.concatenate(seen)
    assert np.all(np.diff(t_seen) > 0) and set(t_seen) <= set(t_store)


@pytest.mark.parametrize(
    ("flag", "runs"),
    [([], 0), ([0, 0], 0), ([1], 1), ([1, 1, 0, 1], 2), ([0, 1, 1, 0, 0, 1, 0, 1, 1], 3)],
)
def test_the_safety_layers_take_overs_are_the_runs_of_its_flag(flag, runs):
    assert takeovers(np.array(flag, dtype=bool)) == runs
