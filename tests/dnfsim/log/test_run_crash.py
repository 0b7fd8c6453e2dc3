"""Crash safety of ``dnfsim run`` itself (the log written by a forked child): SIGKILL of the
run leaves a readable log; Ctrl-C (SIGINT to the whole process group) finishes it."""

import os
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pytest

from dnfsim.log.reader import load_run
from fdm_bridge import build
from tests.conftest import ROOT, SCENARIOS, wait_for_logged_time

pytestmark = pytest.mark.jsbsim  # flies JSBSim (`make test-fast` leaves it out)

# the c172p flying the paper's scenario for a long time (tens of wall seconds)
LONG_FLIGHT = (
    SCENARIOS / "paper.toml"
).read_text() + "\n[flight]\nduration = 30000.0\ncapture_radius = 0.001\n"


def start_run(tmp_path) -> subprocess.Popen:
    scenario = tmp_path.parent / f"{tmp_path.name}-long.toml"  # not in the output folder
    scenario.write_text(LONG_FLIGHT)
    cmd = [sys.executable, "-m", "dnfsim.cli", "run", str(scenario), "--out", str(tmp_path)]
    return subprocess.Popen(cmd, cwd=ROOT, start_new_session=True,
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)  # fmt: skip


def test_sigkilled_run_leaves_a_readable_log(tmp_path):
    proc = start_run(tmp_path)
    try:
        seen = wait_for_logged_time(proc, tmp_path / "run.mcap", "/jsbsim/state", 60.0)
        name = f"{build.PREFIX}c172p@{build.host_name()}-{proc.pid}-*"
        built = list(Path(tempfile.gettempdir()).glob(name))  # its aircraft's, while it flies
    finally:
        os.kill(proc.pid, signal.SIGKILL)  # the run only: its log writer must cope
        proc.wait(timeout=60)
    time.sleep(0.5)  # the writer drains what it was sent
    # the folder outlives the run until a build removes it (another test's build may have
    # come first)
    build.remove_orphans()
    assert built and not any(path.exists() for path in built)
    run = load_run(tmp_path / "run.mcap")
    assert not run.complete
    flight = run.results["jsbsim"]
    assert flight.status == "incomplete" and flight.t[-1] >= seen
    assert run.results["kinematic"].status == "arrived"  # the 0.001-unit sphere: aligned
    p = subprocess.run([sys.executable, "-m", "dnfsim.cli", "plot", str(tmp_path / "run.mcap"),
                        "--out", str(tmp_path / "fig")], cwd=ROOT, capture_output=True,
                       text=True, timeout=300)  # fmt: skip
    assert p.returncode == 0, p.stderr
    assert (tmp_path / "fig" / "flight_tracking.png").exists()


@pytest.mark.serial  # a Ctrl-C test (make test runs them alone)
def test_ctrl_c_finishes_the_run_log(tmp_path):
    proc = start_run(tmp_path)
    try:
        wait_for_logged_time(proc, tmp_path / "run.mcap", "/jsbsim/state", 30.0)
        os.killpg(proc.pid, signal.SIGINT)  # as a terminal's Ctrl-C: the whole group
        assert proc.wait(timeout=120) == 130
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
    assert "Traceback" not in proc.communicate(timeout=60)[1].decode()
    run = load_run(tmp_path / "run.mcap")
    assert run.complete
    assert run.results["jsbsim"].status == "interrupted"
    assert run.summary["jsbsim"]["status"] == "interrupted"
