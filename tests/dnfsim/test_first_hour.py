"""What a new user meets in the first hour: overrides, output folders, progress, figures,
help, warnings before a run, outcomes that say what happened, and no traceback ever."""

import fcntl
import math
import os
import pty
import select
import struct
import subprocess
import sys
import termios
import time
import tomllib
from pathlib import Path

import orjson
import pytest
import tomli_w
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import nav
from dnfsim.cli import build_parser, main
from fdm_bridge import ProfileError, load_profile
from tests.conftest import ROOT, SCENARIOS

pytestmark = pytest.mark.jsbsim  # flies JSBSim (`make test-fast` leaves it out)


def dnfsim(*args, cwd=ROOT, timeout=600):
    return subprocess.run([sys.executable, "-m", "dnfsim.cli", *map(str, args)], cwd=cwd,
                          capture_output=True, text=True, timeout=timeout)  # fmt: skip


# --- overrides --------------------------------------------------------------------------


def test_set_reaches_arrays_of_tables_and_replaces_either_spelling(tmp_path):
    p = dnfsim("kinematic", SCENARIOS / "paper.toml", "--out", tmp_path, "--no-log",
               "--set", "obstacles.0.radius=20", "--set", "start.attitude_deg=[0,0,90]",
               "--set", "target.azimuth_deg=45", "--set", "control.k_u=1e6",
               "--set", "simulation.duration=2")  # fmt: skip
    assert p.returncode == 0, p.stderr
    s = orjson.loads((tmp_path / "summary.json").read_bytes())["kinematic"]
    assert s["control"]["k_u"] == 1e6 and s["t_end"] == 2.0
    for args, message in (
        (["--set", "obstacles.5.radius=20"], "--set obstacles.5.radius=20: obstacles.5.radius: "
                                             "index 5 out of range (3 obstacles"),
        (["--set", "navigation.k=-4"],
         "--set navigation.k=-4: navigation.k: must be in (0, 50], got -4"),
        (["--set", "navigation.kk=3"], "--set navigation.kk=3: navigation.kk: unknown key"),
        (["--set", "nonsense"], "--set nonsense: expected TABLE.KEY=VALUE"),
    ):  # fmt: skip
        p = dnfsim("kinematic", SCENARIOS / "paper.toml", "--no-log", "--out", tmp_path, *args)
        lines = p.stderr.strip().splitlines()
        assert p.returncode == 2 and len(lines) == 1 and message in lines[0], p.stderr


# --- output folders -----------------------------------------------------------------------


def test_a_run_replaces_its_own_outputs_and_refuses_foreign_folders(tmp_path):
    """The runs are 5 s long (the twin's too): what is checked is which files they leave."""
    out = tmp_path / "out"
    short = ["--set", "flight.duration=5", "--set", "simulation.duration=5", "--quiet"]
    assert dnfsim("run", SCENARIOS / "paper.toml", "--out", out, *short).returncode == 0
    assert (out / "compare_trajectory.png").exists()
    p = dnfsim("kinematic", SCENARIOS / "paper.toml", "--out", out, *short)
    assert p.returncode == 0, p.stderr
    assert not (out / "compare_trajectory.png").exists()  # the old run's outputs are gone
    assert (out / "fig6_rates.png").exists()
    mine = out / "notes.txt"
    mine.write_text("my notes")
    p = dnfsim("kinematic", SCENARIOS / "paper.toml", "--out", out, *short[:-1])
    assert p.returncode == 2 and "holds files dnfsim did not write (notes.txt)" in p.stderr
    p = dnfsim("kinematic", SCENARIOS / "paper.toml", "--out", out, "--force", *short)
    assert p.returncode == 0 and mine.read_text() == "my notes"  # --force keeps it


def test_progress_on_a_terminal_only(tmp_path):
    args = [sys.executable, "-m", "dnfsim.cli", "run", str(SCENARIOS / "paper.toml"), "--out",
            str(tmp_path / "a"), "--set", "flight.duration=30", "--no-log"]  # fmt: skip
    quiet = subprocess.run(args, cwd=ROOT, capture_output=True, text=True, timeout=600)
    assert quiet.returncode == 0 and "simulated" not in quiet.stderr  # not a terminal
    leader, follower = pty.openpty()
    fcntl.ioctl(follower, termios.TIOCSWINSZ, struct.pack("HHHH", 24, 100, 0, 0))  # a terminal
    proc = subprocess.Popen(args[:-4] + [str(tmp_path / "b"), *args[-3:]], cwd=ROOT,
                            stdout=subprocess.DEVNULL, stderr=follower)  # fmt: skip
    os.close(follower)
    seen = b""
    deadline = time.monotonic() + 600.0
    try:
        while (left := deadline - time.monotonic()) > 0:
            if not select.select([leader], [], [], left)[0]:
                continue  # the deadline passed
            try:
                chunk = os.read(leader, 4096)
            except OSError:
                break
            if not chunk:
                break
            seen += chunk
        assert left > 0, "the run printed nothing for 600 s"
        assert proc.wait(timeout=600) == 0
    finally:
        if proc.poll() is None:
            proc.kill()
    os.close(leader)
    assert b"jsbsim: " in seen and b"s simulated" in seen


# --- figures and info ---------------------------------------------------------------------


@pytest.fixture(scope="module")
def demo_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("demo")
    p = dnfsim("run", SCENARIOS / "paper.toml", "--out", out, "--quiet")
    assert p.returncode == 0, p.stderr
    return out, p


def test_plot_formats_window_and_default_folder(demo_run, tmp_path):
    out, _ = demo_run
    p = dnfsim("plot", out / "run.mcap", "--out", tmp_path, "--format", "svg", "--t0", "100",
               "--t1", "150")  # fmt: skip
    assert p.returncode == 0, p.stderr
    svg = (tmp_path / "flight_tracking.svg").read_text()
    assert svg.startswith("<?xml") and "100" in svg
    p = dnfsim("plot", out / "run.mcap", "--format", "pdf", "--dpi", "50")
    assert p.returncode == 0 and (out / "flight_tracking.pdf").read_bytes()[:4] == b"%PDF"
    p = dnfsim("plot", out / "run.mcap", "--out", tmp_path, "--t0", "9000")
    assert p.returncode == 2 and "no sample in that window" in p.stderr


def test_info_prints_text_and_summaries_have_no_float_noise(demo_run):
    out, _ = demo_run
    p = dnfsim("info", out / "run.mcap")
    assert p.returncode == 0 and "{" not in p.stdout and "kinematic: captured" in p.stdout
    s = orjson.loads((out / "summary.json").read_bytes())
    finish = s["jsbsim"]["finish_line"]
    assert finish["heading_tolerance_deg"] == 15.0
    assert repr(s["jsbsim"]["t_end"]) == repr(round(s["jsbsim"]["t_end"], 6))
    assert repr(s["kinematic"]["capture"]["t"]) == "43.04"


def test_the_demo_flies_the_numbers_of_the_readme(demo_run):
    """`make demo` as the README tells it: the twin captured at 43.04 s, the c172p at
    386.55 s and 136.5 deg off (a change of the loop's arithmetic would move them)."""
    out, _ = demo_run
    s = orjson.loads((out / "summary.json").read_bytes())
    assert (s["kinematic"]["status"], s["jsbsim"]["status"]) == ("captured", "captured")
    capture = s["jsbsim"]["capture"]
    assert repr(capture["t"]) == "386.55"
    assert f"{abs(capture['heading_error_deg']):.1f}" == "136.5"


def test_the_flight_reports_throttle_saturation(demo_run):
    out, _ = demo_run
    s = orjson.loads((out / "summary.json").read_bytes())
    times = s["jsbsim"]["translation_time"]
    assert set(times) >= {"throttle_saturated", "surface_saturated"}
    # the paper's start climbs at full throttle for a few seconds, not the whole flight
    assert 0.0 < times["throttle_saturated"] < 0.1 * s["jsbsim"]["t_end"]


# --- help ---------------------------------------------------------------------------------


def test_help_is_plain_shows_defaults_aircraft_and_valid_examples(capsys, monkeypatch):
    """Each subcommand's help through :func:`main` in this process (80 columns, as a
    subprocess without a terminal prints it), then ``dnfsim run --help`` as a user runs it."""
    monkeypatch.setenv("COLUMNS", "80")
    for command in ("kinematic", "run", "plot", "info", "export", "batch", "report",
                    "identify", "suite", "cards"):  # fmt: skip
        with pytest.raises(SystemExit) as done:
            main([command, "--help"])
        stdout = capsys.readouterr().out
        assert done.value.code == 0 and "``" not in stdout and ":func:" not in stdout
        examples = stdout.split("examples:")[1].strip().splitlines()
        for line in examples:
            argv = line.split()[1:]
            assert argv[0] == command
            build_parser().parse_args(argv)  # each example parses for its subcommand
    run = dnfsim("run", "--help").stdout
    assert "(default: c172p)" in run and "J3Cub, c172p, f16, t6texan2" in run


def test_type_errors_read_as_english():
    p = dnfsim("kinematic", SCENARIOS / "paper.toml", "--log-every", "x")
    assert p.returncode == 2 and "expected a whole number, got 'x'" in p.stderr
    p = dnfsim("kinematic", SCENARIOS / "paper.toml", "--log-every", "0")
    assert "must be 1 or more, got 0" in p.stderr


# --- outcomes and warnings before the run --------------------------------------------------


def test_a_vehicle_that_never_moves_is_warned_about_and_named(tmp_path):
    p = dnfsim("kinematic", SCENARIOS / "paper.toml", "--out", tmp_path, "--no-log",
               "--set", "control.k_u=1e-12", "--set", "control.k_z=0",
               "--set", "simulation.duration=5", "--set", "obstacles=[]")  # fmt: skip
    assert p.returncode == 0, p.stderr
    assert "dnfsim: warning: scenarios/paper.toml: start.position: the law's speed" in (
        p.stderr.replace(str(SCENARIOS.parent) + "/", "")
    )
    s = orjson.loads((tmp_path / "summary.json").read_bytes())["kinematic"]
    assert s["status"] == "timeout" and "the vehicle did not move" in s["detail"]


def test_a_timeout_says_how_far_it_got(tmp_path):
    s = nav.simulate(nav.load_scenario(SCENARIOS / "paper.toml").with_overrides(
        simulation={"duration": 10.0}))  # fmt: skip
    assert s.status == "timeout"
    assert s.detail.startswith("never within the 5-unit capture sphere: closest ")
    assert "not converged at t = 10.0 s: position error" in s.detail


def test_a_path_below_the_terrain_is_warned_about_before_the_flight(tmp_path):
    """At 500 m/unit the f16's start is 6 units above the ground, the first obstacle's
    underside 7: a path under it is underground (docs/results.md, ``warnings``)."""
    p = dnfsim("run", SCENARIOS / "paper.toml", "--aircraft", "f16", "--out", tmp_path,
               "--set", "flight.metres_per_unit=500", "--set", "flight.duration=1",
               "--no-log")  # fmt: skip
    assert p.returncode == 0, p.stderr
    warning = [line for line in p.stderr.splitlines() if "terrain" in line]
    assert len(warning) == 1 and "obstacles.0: at 500 m/unit a path under it" in warning[0]
    assert "lies 0.5 km below the terrain" in warning[0]


# --- never a traceback --------------------------------------------------------------------

SCENARIO = tomllib.loads((SCENARIOS / "paper.toml").read_text())
PROFILE = tomllib.loads((ROOT / "aircraft" / "c172p.toml").read_text())
BATCH = tomllib.loads((SCENARIOS / "batch" / "compare-c172p.toml").read_text())
NASTY = [None, "text", True, [], [1, "a"], {"x": 1}, -1, 0, 1e308, -1e308, math.inf, math.nan,
         10**30, 3]  # fmt: skip


def _paths(data, prefix=()):
    for key, value in data.items():
        yield (*prefix, key)
        if isinstance(value, dict):
            yield from _paths(value, (*prefix, key))
        elif isinstance(value, list) and value and isinstance(value[0], dict):
            for i, item in enumerate(value):
                yield from _paths(item, (*prefix, key, i))


def _mutate(data, path, value, extra):
    import copy

    data = copy.deepcopy(data)
    node = data
    for key in path[:-1]:
        node = node[key]
    if value is None:
        del node[path[-1]]
    else:
        node[path[-1]] = value
    if extra:
        node["surprise"] = 1
    return data


def _mutated_file(data, path, value, extra, folder: Path) -> Path | None:
    """:func:`_mutate` written as ``folder/mine.toml``; ``None`` if it cannot be written as
    TOML (nan cannot): nothing a user could save."""
    try:
        text = tomli_w.dumps(_mutate(data, path, value, extra))
    except (TypeError, ValueError):
        return None
    file = folder / "mine.toml"
    file.write_text(text)
    return file


def _one_line(err: Exception) -> None:
    text = str(err)
    assert text and "\n" not in text and "Traceback" not in text


@settings(max_examples=120, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.sampled_from(list(_paths(SCENARIO))), st.sampled_from(NASTY), st.booleans())
def test_mutated_scenarios_give_a_result_or_one_line(path, value, extra):
    data = _mutate(SCENARIO, path, value, extra)
    try:
        scenario = nav.scenario_from_dict(data, "fuzz.toml")
        scenario = nav.with_settings(scenario, ["simulation.duration=0.5"])
        nav.simulate(scenario)
    except nav.InputError as err:
        _one_line(err)


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.sampled_from(list(_paths(PROFILE))), st.sampled_from(NASTY), st.booleans())
def test_mutated_profiles_give_a_profile_or_one_line(tmp_path_factory, path, value, extra):
    from fdm_bridge import Aircraft, GeoReference, InitialCondition

    file = _mutated_file(PROFILE, path, value, extra, tmp_path_factory.mktemp("p"))
    if file is None:
        return
    try:
        profile = load_profile(file)
        with Aircraft(profile) as aircraft:
            aircraft.start(InitialCondition(ref=GeoReference(h_m=profile.trim.altitude_m)))
    except nav.InputError as err:
        _one_line(err)


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.sampled_from(list(_paths(BATCH))), st.sampled_from(NASTY), st.booleans())
def test_mutated_batch_files_give_cases_or_one_line(tmp_path_factory, path, value, extra):
    from dnfsim.batch.file import load_batch
    from dnfsim.batch.run import prepare_cases

    folder = tmp_path_factory.mktemp("b")
    file = _mutated_file(BATCH, path, value, extra, folder)
    if file is None:
        return
    (folder / "base.toml").write_text((SCENARIOS / "batch" / "base.toml").read_text())
    try:
        prepare_cases(load_batch(file))
    except nav.InputError as err:
        _one_line(err)


@settings(max_examples=150, deadline=None)
@given(st.lists(st.sampled_from(["navigation.k", "obstacles.0.radius", "obstacles.9.center",
                                 "start.attitude_deg", "target.azimuth", "flight.bank",
                                 "environment.wind_speed_mps", "sensors.latency_s", "seed",
                                 "nonsense", "control.law", "start"]), min_size=1, max_size=3),
       st.lists(st.sampled_from(["3", "-1", "1e400", "nan", "inf", "[0,0,90]", "paper", "[",
                                 "{a=1}", "true", ""]), min_size=3, max_size=3))  # fmt: skip
def test_set_arguments_give_a_scenario_or_one_line(keys, values):
    base = nav.load_scenario(SCENARIOS / "paper.toml")
    items = [f"{k}={v}" for k, v in zip(keys, values, strict=False)]
    try:
        nav.with_settings(base, items)
    except nav.InputError as err:
        _one_line(err)


def test_main_turns_every_input_error_into_exit_2(capsys, tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("name = 'x'\n[workspace]\nradius = 'big'\n")
    assert main(["kinematic", str(bad), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith(f"dnfsim: error: {bad}: workspace.radius")
    with pytest.raises(ProfileError):
        load_profile(tmp_path / "none.toml")
