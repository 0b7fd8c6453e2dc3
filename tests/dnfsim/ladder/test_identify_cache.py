"""The identification cache (dnfsim.ladder.identify): processes that need the same aircraft
at once fly and fit it once -- the others wait for its entry and read it -- and a damaged
entry is identified again. The manoeuvres and the fit are stood in for by a slow fit that
counts its calls (a real identification takes about 25 s); the cache, its lock and the
JSBSim probe of the autopilot are the real ones."""

import threading
import time

import pytest

from dnfsim.ladder import identify as ident
from fdm_bridge import load_profile
from tests.dnfsim.models.test_energy import PARAMS


@pytest.fixture
def fits(monkeypatch, tmp_path):
    """``identify`` on a fresh cache with the flying and the fit stood in for: the calls
    of the fit so far (one thread id each)."""
    monkeypatch.setenv(ident.CACHE_ENV, str(tmp_path))
    calls: list[int] = []

    def fit(responses, trims, profile, autopilot):
        calls.append(threading.get_ident())
        time.sleep(0.5)  # long enough for the other callers to arrive while it runs
        return PARAMS, {"turn": {"course_deg": 0.0}}

    monkeypatch.setattr(ident, "fly_step_responses", lambda profile, autopilot: {})
    monkeypatch.setattr(ident, "trim_grid", lambda profile, autopilot: None)
    monkeypatch.setattr(ident, "fit", fit)
    return calls


def test_callers_at_once_identify_once_and_read_the_same_entry(fits):
    profile = load_profile("c172p")
    results: list = [None] * 3

    def call(i: int) -> None:
        results[i] = ident.identify(profile)

    threads = [threading.Thread(target=call, args=(i,)) for i in range(3)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert len(fits) == 1
    flew = [flown is not None for _, flown in results]
    assert flew.count(True) == 1  # the one that identified; the others read its entry
    assert all(r == results[0][0] for r, _ in results)
    assert ident.identify(profile)[1] is None and len(fits) == 1  # cached from now on


def test_a_damaged_entry_is_identified_again_and_use_cache_false_always_is(fits):
    profile = load_profile("c172p")
    first, _ = ident.identify(profile)
    entry = next(ident.cache_dir().glob("c172p-*.json"))
    entry.write_text("{not json")
    again, flown = ident.identify(profile)
    assert flown is not None and again == first and len(fits) == 2
    assert ident.identify(profile, use_cache=False)[1] is not None and len(fits) == 3
