"""Shared fixtures: the repository's scenarios."""

import os
import signal
import subprocess
import time
from pathlib import Path

import numpy as np
import pytest
from hypothesis import settings

import nav
from dnfsim.log.reader import LogError, load_channels

# property tests draw the same examples on every run (CI included): a failure reproduces;
# no deadline: hypothesis's per-example deadline is a wall-clock assertion, and this shared
# machine's load made test_frechet_bounds_are_consistent miss its 200 ms once
settings.register_profile("dnfsim", derandomize=True, print_blob=True, deadline=None)
settings.load_profile("dnfsim")

ROOT = Path(__file__).resolve().parents[1]
SCENARIOS = ROOT / "scenarios"


def shared(fixture_name: str, config: pytest.Config) -> str:
    """The scope of a fixture that computes something: shared by the session, except while
    mutmut traces which tests reach which function (``make mutate``): a cached fixture
    would credit its calls to the first test using it only, and every other test using it
    would not be run against the mutants of the functions it reaches."""
    return "function" if os.environ.get("MUTANT_UNDER_TEST") == "stats" else "session"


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
