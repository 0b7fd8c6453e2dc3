"""Crash safety of a run's log with real subprocesses: SIGKILL of the writing process
leaves a readable log, Ctrl-C finishes the file, and a log left open does not hang the
interpreter's exit."""

from __future__ import annotations

import signal
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest
from mcap.reader import make_reader

import nav
from dnfsim.log.reader import load_run
from tests.conftest import wait_for_logged_time
from tests.dnfsim.log.test_mcap_log import assert_same_arrays

REPO = Path(__file__).resolve().parents[3]
PAPER = REPO / "scenarios" / "paper.toml"
SLOW = {"control": {"k_u_speed_one_unit_behind": 1e-6}, "simulation": {"duration": 10000.0}}


# --- crash safety with real subprocesses ------------------------------------------------

WRITER_SCRIPT = textwrap.dedent(
    """
    import sys
    import nav
    from dnfsim.log.writer import RunLog

    scenario = nav.load_scenario(sys.argv[1]).with_overrides(**{overrides!r})
    log = RunLog(sys.argv[2], scenario)
    try:
        result = nav.simulate(scenario, observer=log.kinematic_observer())
    except KeyboardInterrupt:
        log.close(status="interrupted")
        sys.exit(130)
    log.end("kinematic", result.status, result.detail)
    log.finish(result.summary())
    """
)


def start_writer(path: Path) -> subprocess.Popen:
    script = WRITER_SCRIPT.format(overrides=SLOW)
    return subprocess.Popen([sys.executable, "-c", script, str(PAPER), str(path)], cwd=REPO)


def test_sigkill_leaves_a_readable_log(tmp_path):
    path = tmp_path / "run.mcap"
    proc = start_writer(path)
    try:
        seen = wait_for_logged_time(proc, path, "/kinematic/state", 2.0)
    finally:
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=60)
    run = load_run(path)
    assert not run.complete
    rebuilt = run.results["kinematic"]
    assert rebuilt.status == "incomplete"
    assert run.summary is not None and run.summary["kinematic"]["status"] == "incomplete"
    assert rebuilt.t[-1] >= seen
    scenario = nav.load_scenario(PAPER).with_overrides(**SLOW)
    prefix = nav.simulate(scenario.with_overrides(simulation={"duration": float(rebuilt.t[-1])}))
    assert_same_arrays(rebuilt, prefix, rows=rebuilt.t.size)
    assert prefix.t.size == rebuilt.t.size


@pytest.mark.serial  # a Ctrl-C test (make test runs them alone)
def test_ctrl_c_finishes_the_file(tmp_path):
    path = tmp_path / "run.mcap"
    proc = start_writer(path)
    try:
        wait_for_logged_time(proc, path, "/kinematic/state", 1.0)
        proc.send_signal(signal.SIGINT)
        assert proc.wait(timeout=60) == 130
    finally:
        if proc.poll() is None:
            proc.kill()
    run = load_run(path)
    assert run.complete
    assert run.results["kinematic"].status == "interrupted"
    assert run.summary["kinematic"]["status"] == "interrupted"
    assert run.summary["kinematic"]["samples"] == run.results["kinematic"].t.size
    with path.open("rb") as f:  # the official reader accepts it too (footer, summary)
        assert make_reader(f).get_summary() is not None


ABANDONED_SCRIPT = textwrap.dedent(
    """
    import sys
    from dnfsim.log.proc import open_log
    import nav

    scenario = nav.load_scenario(sys.argv[1])
    log = open_log(sys.argv[2], scenario)  # as a Ctrl-C between its start and the with block
    command = [0.0] * len(nav.Command._fields)
    log.kinematic_observer()(0.0, scenario.start_state, command, [1.0] * 3, 1.0)
    sys.exit(3)  # never closed
    """
)


def test_a_log_left_open_does_not_hang_the_exit(tmp_path):
    """A background log its run never closes (a Ctrl-C right after the writer started):
    the process still exits (multiprocessing joins the writer at exit, which ends once the
    pipe closes) and the file is readable."""
    path = tmp_path / "run.mcap"
    p = subprocess.run([sys.executable, "-c", ABANDONED_SCRIPT, str(PAPER), str(path)],
                       cwd=REPO, capture_output=True, text=True, timeout=120)  # fmt: skip
    assert p.returncode == 3, p.stderr
    assert "Traceback" not in p.stderr
    run = load_run(path)
    assert not run.complete and run.scenario.name == "paper"
    assert run.results["kinematic"].t.tolist() == [0.0]  # what it was sent is kept
