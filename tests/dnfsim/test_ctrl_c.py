"""Ctrl-C at any moment of a real ``dnfsim run`` (subprocess, SIGINT to its process group as
a terminal sends it): while dnfsim loads its libraries, while the log writer starts, during
the twin and the flight, the figures, and a live view's tail. Each run must exit (no hang)
with 130, or 0 when it had finished, without a traceback, and leave a ``run.mcap`` the
reader opens; a run cut during its flight also writes ``summary.json`` as the log has it,
``--live`` or not.

The moments count from the first line of Python code the process runs (:data:`LAUNCH`,
``python -m dnfsim.cli`` with a mark on stderr first): CPython's own initialisation before
it (20-150 ms here, with the load) is no program's to handle; a SIGINT there ends any
Python program with a traceback from ``site`` or the signal's default action. Likewise the
runs use bytecode compiled once beforehand (:func:`compiled_env`), as after ``pip install``:
a run compiling ``dnfsim.cli`` would spend tens of milliseconds in the compiler before its
first line (``PYTHONDONTWRITEBYTECODE`` makes every run compile everything)."""

from __future__ import annotations

import collections
import os
import signal
import subprocess
import sys
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np
import orjson
import pytest

from dnfsim.log.reader import LogError, load_channels, load_run
from tests.conftest import ROOT, SCENARIOS

# flies JSBSim (`make test-fast` leaves it out); its moments need a core of their own (serial)
pytestmark = [pytest.mark.jsbsim, pytest.mark.serial]

SEED = 20261223
MOMENTS = 16
HANG_S = 90.0  # a run that has not exited this long after its SIGINT hangs
# short: the flight and its figures take seconds, so the moments reach every phase
SHORT = ["--set", "flight.duration=20", "--set", "simulation.duration=40"]
# phases a loaded machine may not reach within 4 s: Ctrl-C a seeded 0-0.3 s after the file
# that starts them appears (the log writer's start, the figures, a live view's tail)
EVENTS = [("run.mcap", False), ("run.mcap", True), ("*.png", False), ("*.png", True),
          (".dnfsim-outputs.json", True)]  # fmt: skip


def moments() -> list[float]:
    """16 seeded moments from 0.05 s to 4 s after the start (both ends included)."""
    rng = np.random.default_rng(SEED)
    return [0.05, *np.round(np.sort(rng.uniform(0.05, 4.0, MOMENTS - 2)), 3), 4.0]


def cases() -> list[tuple[str | None, float, bool]]:
    """``(file awaited or None, delay s, --live)``: the 16 moments (every other one
    ``--live``), then the :data:`EVENTS`."""
    rng = np.random.default_rng(SEED + 1)
    timed = [(None, t, i % 2 == 1) for i, t in enumerate(moments())]
    return timed + [(f, round(float(rng.uniform(0.0, 0.3)), 3), lv) for f, lv in EVENTS]


# python -m dnfsim.cli ARGS, marking on stderr the moment Python runs its first line
LAUNCH = (
    "import os, runpy, sys; os.write(2, b'python ready\\n'); "
    "runpy.run_module('dnfsim.cli', run_name='__main__', alter_sys=True)"
)


def compiled_env(cache: Path) -> dict[str, str]:
    """The environment of the runs: bytecode cached in ``cache``, written by one import of
    ``dnfsim.cli`` here."""
    env = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}
    env["PYTHONPYCACHEPREFIX"] = str(cache)
    subprocess.run([sys.executable, "-c", "import dnfsim.cli"], cwd=ROOT, env=env, check=True,
                   timeout=HANG_S)  # fmt: skip
    return env


def interrupted_run(out: Path, awaited: str | None, delay: float, live: bool, env: dict):
    """Start ``dnfsim run`` (with ``--live`` at 40x if ``live``), SIGINT its group
    ``delay`` s after Python is up (or after ``awaited`` appears in ``out``); its exit code
    (``None``: it hung) and stderr."""
    cmd = [sys.executable, "-c", LAUNCH, "run", str(SCENARIOS / "paper.toml"),
           "--aircraft", "c172p", "--out", str(out), "--quiet", *SHORT]  # fmt: skip
    if live:
        cmd += ["--live", "--port", "0", "--speed", "40"]
    proc = subprocess.Popen(
        cmd,
        cwd=ROOT,
        env=env,
        start_new_session=True,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
    )
    assert proc.stderr is not None and proc.stderr.readline() == "python ready\n"
    deadline = time.monotonic() + HANG_S
    while awaited and proc.poll() is None and not list(out.glob(awaited)):
        assert time.monotonic() < deadline, f"{awaited} never appeared"
        time.sleep(0.005)
    try:
        proc.communicate(timeout=delay)  # it may end first: then SIGINT goes nowhere
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGINT)
    try:
        _, err = proc.communicate(timeout=HANG_S)
        return proc.returncode, err
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        return None, proc.communicate()[1]


def judged(out: Path, what: str, code: int | None, err: str) -> tuple[str, list[str]]:
    """The phase an interrupted run ended in (``no log yet``, ``flight cut``, ``log
    finished``) and what went wrong with it (``what`` names the run in each line)."""
    if code is None:
        return "hung", [f"{what}: hung"]
    problems = []
    if code not in (0, 130) or "Traceback" in err:
        problems.append(f"{what}: exit {code}: {err[-800:]}")
    log = out / "run.mcap"
    if not log.exists():
        if code == 0:
            problems.append(f"{what}: exit 0 without run.mcap")
        return "no log yet", problems
    try:
        load_channels(log)
        run = load_run(log)
    except LogError as e:
        return "unreadable log", [*problems, f"{what}: unreadable log: {e}"]
    if "interrupted" not in {r.status for r in run.results.values()}:
        return "log finished", problems
    summary = out / "summary.json"
    if not summary.exists() or "interrupted" not in str(orjson.loads(summary.read_bytes())):
        problems.append(f"{what}: no summary.json saying interrupted")
    return "flight cut", problems


def test_ctrl_c_at_16_seeded_moments_and_at_each_phase(tmp_path):
    runs, env = cases(), compiled_env(tmp_path / "pycache")
    with ThreadPoolExecutor(max_workers=4) as pool:
        ran = list(pool.map(lambda c: interrupted_run(tmp_path / f"{c[0]:02d}", *c[1], env),
                            enumerate(runs)))  # fmt: skip
    problems, phases = [], collections.Counter()
    for i, ((awaited, delay, live), (code, err)) in enumerate(zip(runs, ran, strict=True)):
        after = f"{awaited} + " if awaited else ""
        what = f"#{i} at {after}{delay} s{' --live' if live else ''}"
        phase, wrong = judged(tmp_path / f"{i:02d}", what, code, err)
        phases[phase] += 1
        problems += wrong
    assert not problems, "\n".join(problems)
    print(dict(phases))  # where the moments landed (pytest -s)
