"""The examples run as they are shipped: the notebook-style batch study as a plain script,
the sharper-field and bounded-reach laws through ``--law FILE.py:OBJECT``'s loader."""

import dataclasses
import math
import os
import runpy
import subprocess
import sys

import pytest

from dnfsim.log.reader import load_channels
from fdm_bridge import load_profile
from fdm_bridge.setup import vehicle_limits
from nav.fixedwing import GUARD_REACH, fixedwing_law
from nav.law import make_law
from tests.conftest import ROOT

STUDY = ROOT / "examples" / "batch_study.py"
SHARPER = ROOT / "examples" / "sharper_field.py"
REACH = ROOT / "examples" / "bounded_reach.py"


@pytest.mark.slow
def test_the_batch_study_runs_as_a_script_in_an_empty_folder(tmp_path):
    env = os.environ | {"MPLBACKEND": "Agg"}
    p = subprocess.run([sys.executable, STUDY], cwd=tmp_path, env=env, capture_output=True,
                       text=True, timeout=600)  # fmt: skip
    assert p.returncode == 0, p.stderr[-4000:]
    out = tmp_path / "out" / "batch-study"
    # the run it opens ends by the one stop rule (the fly-past after its capture), not at its
    # 300 s duration: 5035 samples at 20 Hz, one command and one state each
    assert "16 runs;" in p.stdout and "/kinematic/command: 5035 messages" in p.stdout
    assert "/kinematic/state: 5035 messages" in p.stdout
    for name in ("study_outcomes.png", "study_V.png", "results.csv", "report.md"):
        assert (out / name).stat().st_size > 0, name
    # the log it plots is a real one: the kinematic run's V decreases (eq. 3's invariant)
    (log,) = sorted(out.glob("cases/*/kinematic/run.mcap"))[:1]
    v = load_channels(log)["/kinematic/command"]["V"]
    assert v[-1] < v[0]
    # a second run reuses the batch's runs (it resumes) and draws the same figures
    again = subprocess.run([sys.executable, STUDY], cwd=tmp_path, env=env,
                           capture_output=True, text=True, timeout=600)  # fmt: skip
    assert again.returncode == 0 and "16 already done" in again.stdout


def test_the_study_is_a_percent_format_notebook():
    text = STUDY.read_text()
    assert "format_name: percent" in text
    cells = [line for line in text.splitlines() if line.startswith("# %%")]
    assert len(cells) >= 6 and sum("[markdown]" in c for c in cells) >= 3


def test_the_sharper_field_flies_its_own_obstacles_field_inside_an_inflation(paper):
    """``k12`` is dnf-fixedwing on V with k = 12; ``k12_inflated`` flies the field of the
    obstacles inflated by half a turn radius, and inside an inflation (where that field has
    no direction) the field of the scenario's own obstacles."""
    profile = load_profile("c172p")
    vehicle = vehicle_limits(profile, profile.metres_per_unit)
    sharp = dataclasses.replace(paper, navigation=dataclasses.replace(paper.navigation, k=12.0))
    ob, ws = paper.workspace.obstacles[0], paper.workspace
    extra = 0.5 * vehicle.min_turn_radius
    inflated = dataclasses.replace(
        sharp, workspace=dataclasses.replace(ws, vehicle_radius=ws.vehicle_radius + extra)
    )
    # beside obstacle 0, a quarter of a turn radius outside its clearance: inside the inflation
    d = ob.radius + ws.vehicle_radius + 0.5 * extra
    near = (ob.center_ned[0], ob.center_ned[1] + d, ob.center_ned[2], 0.0, 0.0, 0.0)
    assert math.dist(near[:3], ob.center_ned) - ob.radius - ws.vehicle_radius > 0.0
    free = (*paper.start_ned, *paper.start_attitude)
    k12 = make_law(f"{SHARPER}:k12", paper, vehicle)
    assert k12(free) == fixedwing_law(sharp, vehicle)(free)
    law = make_law(f"{SHARPER}:k12_inflated", paper, vehicle)
    assert law(near) == fixedwing_law(sharp, vehicle)(near)
    assert law(near) != fixedwing_law(inflated, vehicle)(near)
    law = make_law(f"{SHARPER}:k12_inflated", paper, vehicle)
    assert law(free) == fixedwing_law(inflated, vehicle)(free)


def test_the_bounded_reach_laws_bound_the_obstacles_the_guard_keeps_its_own(paper):
    """``reach1`` / ``reach2`` fly dnf-fixedwing on V with every obstacle's reach one / two
    turn radii; the capture sphere's guard (the gate field's last obstacle) keeps the law's
    ``GUARD_REACH`` turn radii. ``reach1_ahead`` sees the state half a turn radius ahead
    along its velocity, but within four turn radii of the target."""
    profile = load_profile("c172p")
    vehicle = vehicle_limits(profile, profile.metres_per_unit)
    turn = vehicle.min_turn_radius
    module = runpy.run_path(str(REACH))
    for name, reach in (("reach1", turn), ("reach2", 2.0 * turn)):
        law = module[name](paper, vehicle)
        assert law.nf.reach == reach
        guard = GUARD_REACH * turn
        assert law.gate_nf.reach == (reach,) * len(paper.workspace.obstacles) + (guard,)
    start = (*paper.start_ned, *paper.start_attitude)
    bounded = make_law(f"{REACH}:reach1", paper, vehicle)
    assert bounded(start) != fixedwing_law(paper, vehicle)(start)  # another field
    x, y, z, bank, gamma, course = -60.0, 20.0, -5.0, 0.1, 0.05, 0.3
    shifted = (x + 0.5 * turn * math.cos(gamma) * math.cos(course),
               y + 0.5 * turn * math.cos(gamma) * math.sin(course),
               z - 0.5 * turn * math.sin(gamma), bank, gamma, course)  # fmt: skip
    target = paper.target_ned
    assert math.dist((x, y, z), target) > 4.0 * turn
    ahead = make_law(f"{REACH}:reach1_ahead", paper, vehicle)
    assert ahead((x, y, z, bank, gamma, course)) == bounded(shifted)
    near = (target[0] - 2.0 * turn, target[1], target[2], 0.0, 0.0, paper.target_azimuth)
    fresh = make_law(f"{REACH}:reach1", paper, vehicle)
    assert make_law(f"{REACH}:reach1_ahead", paper, vehicle)(near) == fresh(near)


def test_a_command_is_taken_as_it_is_its_diagnostics_may_be_nan():
    """A file law's :class:`nav.control.Command` passes unchanged, NaN diagnostics (V, its
    gradient) included; a non-finite speed, rate or attitude is the law's error."""
    from nav.control import Command
    from nav.law import LawError, checked_law

    good = Command(1.0, 0.1, 0.0, -0.1, 0.0, 0.05, 1.2, *[math.nan] * 4, 3.0, 1.0, 0.0)
    law = checked_law(lambda n: good, "mine.py:make", (1.0, 1.0, 1.0), (0.0, 0.0, 0.0), 0.0)
    assert law((0.0,) * 6) is good
    for i in range(7):
        bad = good._replace(**{good._fields[i]: math.inf})
        law = checked_law(lambda n, c=bad: c, "mine.py:make", (1.0,) * 3, (0.0,) * 3, 0.0)
        with pytest.raises(LawError, match="non-finite command"):
            law((0.0,) * 6)
