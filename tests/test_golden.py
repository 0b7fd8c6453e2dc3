"""Golden masters: the demo, one short flight per bundled profile and a ladder run in wind,
each flown again and compared with its stored record (``tests/golden/NAME.json``) at the
tolerances of :data:`tests.golden.TOLERANCES` (docs/testing.md, "Golden masters").

A change meant to move them: ``make golden``, then review ``git diff tests/golden``."""

import orjson
import pytest

from tests.golden import CASES, differences, path

pytestmark = pytest.mark.jsbsim  # flies JSBSim (`make test-fast` leaves it out)


@pytest.mark.parametrize("name", list(CASES))
def test_the_run_matches_its_golden_record(name, tmp_path):
    golden = orjson.loads(path(name).read_bytes())
    # the session's cache: empty at its start (tests/conftest.py), so identified afresh
    moved = differences(golden, CASES[name].run(tmp_path, fresh_cache=False))
    assert not moved, f"{name} moved (`make golden` if meant):\n" + "\n".join(moved)


def test_the_comparison_catches_a_move_just_beyond_each_tolerance():
    """The comparison itself: every kept number and path point nudged by 1.5 times its
    tolerance is reported, and by half of it is not."""
    from tests.golden import TOLERANCES, Tolerance, kind_of

    golden = orjson.loads(path("ladder-wind").read_bytes())

    def nudged(factor: float) -> dict:
        def move(value, tol: Tolerance):
            if isinstance(value, list):
                return [move(v, tol) for v in value]
            if isinstance(value, float):
                return value + factor * (tol.abs + tol.rel * abs(value))
            return value

        numbers = {k: move(v, TOLERANCES[kind_of(k)]) for k, v in golden["numbers"].items()}
        tracks = {m: move(p, TOLERANCES["track"]) for m, p in golden["tracks"].items()}
        return {"numbers": numbers, "tracks": tracks}

    assert not differences(golden, nudged(0.5))
    moved = differences(golden, nudged(1.5))
    floats = [k for k, v in golden["numbers"].items()
              if isinstance(v, float) or (isinstance(v, list) and v)]  # fmt: skip
    assert {m.split(": ")[0] for m in moved} >= set(floats)
    assert sum(m.startswith("track ") for m in moved) == len(golden["tracks"])
    status = dict(golden, numbers=golden["numbers"] | {"jsbsim/status": "timeout"})
    assert differences(golden, status) == ["jsbsim/status: 'timeout', golden 'arrived'"]
