"""End-to-end CLI runs and every class of bad input: one line, exit 2, no traceback."""

import subprocess
import sys

import orjson
import pytest

from dnfsim.cli import main
from tests.conftest import ROOT, SCENARIOS

pytestmark = pytest.mark.jsbsim  # flies JSBSim (`make test-fast` leaves it out)


def dnfsim(*args, cwd=ROOT):
    return subprocess.run([sys.executable, "-m", "dnfsim.cli", *map(str, args)], cwd=cwd,
                          capture_output=True, text=True, timeout=600)  # fmt: skip


def test_kinematic_cli_writes_summary_figures_and_log(tmp_path, paper_result):
    p = dnfsim("kinematic", SCENARIOS / "paper.toml", "--out", tmp_path)
    assert p.returncode == 0, p.stderr
    # the time the simulator reports (its own value is checked against an independent
    # prototype in test_simulate.py), printed to the hundredth
    converged = f"converged (paper's six states) at t = {paper_result.converged['t']:.2f} s"
    assert "captured" in p.stdout and converged in p.stdout
    s = orjson.loads((tmp_path / "summary.json").read_bytes())
    assert set(s) == {"scenario", "kinematic", "warnings"}  # the shape of every command
    s = s["kinematic"]
    keys = ("scenario", "model", "status", "t_end", "capture", "gate", "closest_approach",
            "converged", "final_position_error", "final_attitude_error_deg", "min_clearance",
            "v_metrics", "max_abs_body_yaw_rate", "time_reversing")  # fmt: skip
    for key in keys:
        assert key in s
    assert s["model"] == "kinematic" and s["status"] == "captured"
    for name in ("fig3-5_trajectory.png", "fig6_rates.png", "run.mcap"):
        assert (tmp_path / name).stat().st_size > 0
    info = dnfsim("info", tmp_path / "run.mcap")
    assert info.returncode == 0 and "/kinematic/state" in info.stdout


def test_run_cli_flies_the_c172p(tmp_path):
    p = dnfsim("run", SCENARIOS / "c172p-approach.toml", "--aircraft", "c172p", "--out", tmp_path)
    assert p.returncode == 0, p.stderr
    s = orjson.loads((tmp_path / "summary.json").read_bytes())
    assert set(s) >= {"kinematic", "jsbsim", "comparison"}
    assert s["jsbsim"]["status"] == "arrived"
    anchor = s["jsbsim"]["optimality"]  # docs/results.md: 120 behind, 40 east, level
    assert anchor["case"] == "low" and anchor["flown_to"] == "capture"
    assert 1.0 < anchor["flown_over_dubins"] < 1.3, anchor
    assert (tmp_path / "flight_tracking.png").stat().st_size > 0


BAD_SCENARIOS = {
    "malformed TOML": ("name = ", "malformed TOML"),
    "unknown key": ("name='x'\nspeed=3\n", "speed: unknown key"),
    "missing table key": (
        "name='x'\n[workspace]\nradius=10.0\n",
        "workspace.vehicle_radius: missing",
    ),
    "wrong type": (
        "name='x'\n[workspace]\nradius='big'\nvehicle_radius=1.0\n",
        'workspace.radius: expected a number, got "big"',
    ),
    "obstacle outside world": (
        "name='x'\n[workspace]\nradius=10.0\nvehicle_radius=1.0\n"
        "[[obstacles]]\ncenter=[9.0,0.0,0.0]\nradius=3.0\n[start]\nposition=[1.0,0.0,0.0]\n",
        "does not lie inside the world",
    ),
    "overlapping obstacles": (
        "name='x'\n[workspace]\nradius=100.0\nvehicle_radius=1.0\n"
        "[[obstacles]]\ncenter=[9.0,0.0,0.0]\nradius=3.0\n"
        "[[obstacles]]\ncenter=[11.0,0.0,0.0]\nradius=3.0\n[start]\nposition=[1.0,0.0,0.0]\n",
        "obstacles.1: overlaps obstacles.0",
    ),
    "start not free": (
        "name='x'\n[workspace]\nradius=100.0\nvehicle_radius=1.0\n"
        "[[obstacles]]\ncenter=[-50.0,0.0,0.0]\nradius=5.0\n"
        "[start]\nposition=[-50.0,1.0,0.0]\n[control]\nk_u=1.0\n",
        "start.position",
    ),
    "bad choice": (
        "name='x'\n[workspace]\nradius=100.0\nvehicle_radius=1.0\n"
        "[start]\nposition=[-50.0,1.0,0.0]\n[control]\nk_u=1.0\nbank_law='wild'\n",
        "control.bank_law: must be one of",
    ),
    "both k_u forms": (
        "name='x'\n[workspace]\nradius=100.0\nvehicle_radius=1.0\n"
        "[start]\nposition=[-50.0,1.0,0.0]\n[control]\nk_u=1.0\nk_u_speed_one_unit_behind=1.0\n",
        "control.k_u: give k_u or k_u_speed_one_unit_behind, not both",
    ),
}  # fmt: skip


@pytest.mark.parametrize("case", sorted(BAD_SCENARIOS))
def test_bad_scenarios_give_one_line_errors(tmp_path, case, capsys):
    """Through :func:`main`, which the console script runs (its exit status is main's), in
    this process: a traceback would be an exception here. The one subprocess run below
    checks the console script itself on a bad file."""
    text, expected = BAD_SCENARIOS[case]
    path = tmp_path / "bad.toml"
    path.write_text(text)
    assert main(["kinematic", str(path), "--out", str(tmp_path / "out")]) == 2
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1 and str(path) in lines[0] and expected in lines[0], lines
    assert not (tmp_path / "out").exists()


def test_a_bad_scenario_through_the_console_script(tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text(BAD_SCENARIOS["unknown key"][0])
    p = dnfsim("kinematic", path, "--out", tmp_path / "out")
    assert p.returncode == 2 and "Traceback" not in p.stderr
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"dnfsim: error: {path}: speed: unknown key")


def test_unknown_aircraft_and_missing_files(tmp_path):
    p = dnfsim("run", SCENARIOS / "paper.toml", "--aircraft", "concorde", "--out", tmp_path)
    assert p.returncode == 2 and "Traceback" not in p.stderr and "concorde" in p.stderr
    assert len(p.stderr.strip().splitlines()) == 1
    p = dnfsim("kinematic", tmp_path / "nope.toml")
    assert p.returncode == 2 and "cannot read" in p.stderr


def test_set_overrides_a_scenario_key(tmp_path):
    p = dnfsim("kinematic", SCENARIOS / "paper.toml", "--set", "simulation.duration=5",
               "--set", "control.bank_law=paper", "--out", tmp_path, "--no-log")  # fmt: skip
    assert p.returncode == 0, p.stderr
    s = orjson.loads((tmp_path / "summary.json").read_bytes())["kinematic"]
    assert s["status"] == "timeout" and s["t_end"] == 5.0
    assert s["control"]["bank_law"] == "paper"
    p = dnfsim("kinematic", SCENARIOS / "paper.toml", "--set", "navigation.k=60")
    assert p.returncode == 2 and "navigation.k" in p.stderr and "Traceback" not in p.stderr


def test_a_run_too_long_to_hold_in_memory_is_refused():
    p = dnfsim("kinematic", SCENARIOS / "paper.toml", "--set", "simulation.duration=90000")
    assert p.returncode == 2 and "simulation.duration" in p.stderr and "samples" in p.stderr
