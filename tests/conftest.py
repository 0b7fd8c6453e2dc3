"""Shared fixtures (the repository's scenarios) and how ``make test`` spreads the tests over
pytest-xdist's workers (docs/testing.md, "Two workers")."""

import os
import shutil
import signal
import subprocess
import tempfile
import time
from pathlib import Path

import numpy as np
import pytest
from hypothesis import settings

import nav
from dnfsim.ladder.identify import CACHE_ENV
from dnfsim.log.reader import LogError, load_channels

# property tests draw the same examples on every run (CI included): a failure reproduces;
# no deadline: hypothesis's per-example deadline is a wall-clock assertion, and this shared
# machine's load made test_frechet_bounds_are_consistent miss its 200 ms once
settings.register_profile("dnfsim", derandomize=True, print_blob=True, deadline=None)
settings.load_profile("dnfsim")

# a shell's background job starts with SIGINT ignored, and every process it starts (the
# xdist workers, the runs they start) inherits that: the runs the Ctrl-C and live-view tests
# stop with a SIGINT, as a terminal's Ctrl-C, would ignore it and hang
if signal.getsignal(signal.SIGINT) == signal.SIG_IGN:
    signal.signal(signal.SIGINT, signal.default_int_handler)

ROOT = Path(__file__).resolve().parents[1]
SCENARIOS = ROOT / "scenarios"


_SESSION_CACHE = pytest.StashKey[str]()  # the folder, kept by the controller


def pytest_configure(config: pytest.Config) -> None:
    """The session's own cache of identified aircraft (``DNFSIM_CACHE_DIR``), empty at the
    start: every profile a test flies on the reduced rung is identified afresh, once per
    session, by the first test (on any worker) that needs it -- the others, the runs they
    start included, wait for it and read it (:func:`dnfsim.ladder.identify.identify`) --
    and the user's own cache is neither read nor written. Made by the controller, before
    the xdist workers start (they inherit the environment)."""
    if hasattr(config, "workerinput"):
        return
    folder = tempfile.mkdtemp(prefix="dnfsim-tests-identified-")
    config.stash[_SESSION_CACHE] = folder
    os.environ[CACHE_ENV] = folder


def pytest_unconfigure(config: pytest.Config) -> None:
    folder = config.stash.get(_SESSION_CACHE, None)
    if folder is not None:
        shutil.rmtree(folder, ignore_errors=True)


def shared(fixture_name: str, config: pytest.Config) -> str:
    """The scope of a fixture that computes something: shared by the session, except while
    mutmut traces which tests reach which function (``make mutate``): a cached fixture
    would credit its calls to the first test using it only, and every other test using it
    would not be run against the mutants of the functions it reaches."""
    return "function" if os.environ.get("MUTANT_UNDER_TEST") == "stats" else "session"


# tests of folders other engineers own that must not share a core (the `serial` marker):
# marked here until their modules carry the mark themselves
SERIAL_ELSEWHERE = (
    "tests/dnfsim/suite/test_suite.py::test_small_suite_same_locally_and_on_dask_and_resumes",
)


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    """Keep a module's tests on one xdist worker when they share a fixture the module (or a
    conftest) computes once: a module- or session-scoped fixture of the tests' own, such as
    a flight. Split across the two workers, each worker would compute it again. The other
    tests go to whichever worker is free (``--dist loadgroup``: an ``xdist_group`` mark
    keeps its tests together, the rest are spread one by one). A session fixture used by
    several modules is computed at most once per worker. The ``serial`` tests form one
    group: where they run beside the others (``make test-fast``), one at a time."""
    for item in items:
        if item.nodeid in SERIAL_ELSEWHERE:
            item.add_marker(pytest.mark.serial)
        # pytest has no public accessor for the fixtures an item resolved (their scopes)
        defs = item._fixtureinfo.name2fixturedefs.values()  # type: ignore[attr-defined]
        if item.get_closest_marker("serial"):
            item.add_marker(pytest.mark.xdist_group("serial"))
        elif any(d[-1].baseid and d[-1].scope in ("module", "session") for d in defs):
            item.add_marker(pytest.mark.xdist_group(item.nodeid.split("::")[0]))


@pytest.fixture(scope="session")
def dask_cluster():
    """One Dask cluster of two worker processes for the session's Dask tests (the batch's
    and the suite's, all ``serial``: one process runs them): a start and a stop cost
    seconds; each test's runs are its own on it."""
    from dask.distributed import LocalCluster

    with LocalCluster(n_workers=2, processes=True, threads_per_worker=1,
                      dashboard_address=None) as cluster:  # fmt: skip
        yield cluster


@pytest.fixture(scope=shared)
def paper() -> nav.Scenario:
    return nav.load_scenario(SCENARIOS / "paper.toml")


@pytest.fixture(scope=shared)
def paper_result(paper) -> nav.KinematicResult:
    return nav.simulate(paper)


def wait_for_logged_time(
    proc: subprocess.Popen, path: Path, topic: str, seconds: float, timeout: float = 120.0
) -> float:
    """Poll a growing run.mcap until ``topic`` holds ``seconds`` of simulated time.

    Fails if the process exits first, or after ``timeout`` s of wall time; then the
    process is killed (its whole process group if it leads one) and left for the caller
    to reap.
    """
    deadline = time.monotonic() + timeout
    while proc.poll() is None:
        try:
            t = load_channels(path)[topic]["t"]
        except (LogError, KeyError, OSError):
            t = np.empty(0)
        if t.size and t[-1] >= seconds:
            return float(t[-1])
        if time.monotonic() > deadline:
            _kill(proc)
            raise AssertionError(
                f"{path}: {topic} did not reach {seconds} s of simulated time in {timeout} s"
            )
        time.sleep(0.05)
    raise AssertionError(f"the run exited early with code {proc.returncode}")


def _kill(proc: subprocess.Popen) -> None:
    """SIGKILL a test's process, with its process group if it leads one (not reaped)."""
    try:
        if os.getpgid(proc.pid) == proc.pid:  # started with start_new_session=True
            os.killpg(proc.pid, signal.SIGKILL)
        else:
            proc.send_signal(signal.SIGKILL)
    except ProcessLookupError:  # already gone
        pass
