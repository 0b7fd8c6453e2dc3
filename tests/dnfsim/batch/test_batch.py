"""dnfsim batch: batch files, seeded generation, local and Dask execution, crashes, resume."""

from __future__ import annotations

import csv
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest

import nav
from dnfsim.batch import WORKER_PID, generator, run_batch
from dnfsim.batch import rows as batch_rows
from dnfsim.batch.cases import prepare_cases
from dnfsim.batch.file import BatchError, load_batch
from dnfsim.jsonio import read_json

pytestmark = pytest.mark.jsbsim  # flies JSBSim (`make test-fast` leaves it out)

ROOT = Path(__file__).resolve().parents[3]
BASE = ROOT / "scenarios" / "batch" / "base.toml"
BASE_C172P = ROOT / "scenarios" / "batch" / "base-c172p.toml"
PYTHON = sys.executable

FAMILY = f"""
name = "family"
seed = 11
models = ["kinematic"]

[generator]
count = 4
base = "{BASE}"
obstacles = [2, 4]
obstacle_radius = [5.0, 15.0]
min_gap = 5.0
start_min_distance = 40.0
start_region = {{ x = [-120.0, 60.0], y = [-100.0, 100.0], z = [-60.0, 60.0] }}
attitude_deg = {{ elevation = [-20.0, 20.0], azimuth = [-180.0, 180.0] }}

[sweep]
"navigation.k" = [4, 5]
"simulation.duration" = [20.0]
"""


# moderate turbulence, a steady wind and noisy, late position fixes, on two fields
TURBULENT = f"""
name = "turbulent"
seed = 21
models = ["kinematic", "jsbsim:c172p"]

[generator]
count = 2
base = "{BASE_C172P}"
obstacles = [2, 3]
obstacle_radius = [5.0, 10.0]
min_gap = 10.0
start_min_distance = 80.0
start_region = {{ x = [-140.0, -60.0], y = [-60.0, 60.0], z = [-5.0, 5.0] }}
obstacle_region = {{ x = [-120.0, 0.0], y = [-100.0, 100.0], z = [-30.0, 30.0] }}
attitude_deg = {{ bank = 0.0, elevation = 0.0, azimuth = [-30.0, 30.0] }}
target = {{ position = [0.0, 0.0, 0.0], azimuth_deg = 0.0 }}

[sweep]
"environment.turbulence" = ["moderate"]
"environment.wind_ned_mps" = [[-5.0, 0.0, 0.0]]
"sensors.position_sigma_m" = [5.0]
"sensors.latency_s" = [0.1]
"flight.duration" = [30.0]
"simulation.duration" = [30.0]
"""


def write(folder: Path, name: str, text: str) -> Path:
    path = folder / name
    path.write_text(textwrap.dedent(text))
    return path


def scenario_file(folder: Path, name: str, **tables: dict) -> Path:
    """A copy of the paper scenario with some table keys replaced."""
    scenario = nav.load_scenario(ROOT / "scenarios" / "paper.toml").with_overrides(**tables)
    return nav.dump_scenario(scenario, folder / name)


def statuses(out: Path) -> dict[tuple[str, str], str]:
    _, rows = batch_rows.load_rows(out)
    return {(r["case"], r["model"]): r["status"] for r in rows}


# --- batch files --------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("text", "message"),
    [
        (
            'name = "x"\nseed = 1\nmodels = ["kinematic"]\nscenarios = ["*.toml"]\nmodles = 1\n',
            "modles: unknown key; did you mean models? (allowed: name, description, seed",
        ),
        (
            f'name = "x"\nmodels = ["kinematic"]\n[generator]\ncount = 2\nbase = "{BASE}"\n'
            f"obstacles = 3\nobstacle_radius = [1, 2]\n",
            "seed: missing (a [generator] draws",
        ),
        (
            'name = "x"\nseed = 1.5\nmodels = ["kinematic"]\nscenarios = ["a.toml"]\n',
            "seed: expected an integer, got 1.5",
        ),
        (
            'name = "x"\nseed = 1\nmodels = ["kinetic"]\nscenarios = ["a.toml"]\n',
            'models.0: expected "kinematic" or "KIND:AIRCRAFT" (jsbsim:c172p), got "kinetic"',
        ),
        (
            'name = "x"\nseed = 1\nmodels = ["kinematic"]\nscenarios = ["nothing*.toml"]\n',
            'scenarios.0: "nothing*.toml" matches no file',
        ),
        ('name = "x"\nseed = 1\nmodels = ["kinematic"]\n', "give exactly one of scenarios"),
        (
            'name = "x"\nseed = 1\nmodels = ["kinematic"]\nscenarios = ["a.toml"]\n'
            '[sweep]\n"foo.k" = [1]\n',
            "sweep.'foo.k': expected a scenario key",
        ),
        (
            'name = "x"\nseed = 1\nmodels = ["kinematic"]\nscenarios = ["a.toml"]\n'
            '[sweep]\n"navigation.k" = []\n',
            "expected a non-empty array",
        ),
        (
            f'name = "x"\nseed = 1\nmodels = ["kinematic"]\n[generator]\ncount = 2\n'
            f'base = "{BASE}"\nobstacles = [5, 3]\nobstacle_radius = [1, 2]\n',
            "generator.obstacles: expected [min, max] with 0 <= min <= max, got [5, 3]",
        ),
        (
            f'name = "x"\nseed = 1\nmodels = ["kinematic"]\n[generator]\ncount = 2\n'
            f'base = "{BASE}"\nobstacles = 3\nobstacle_radius = [1, 2]\ncolour = 1\n',
            "generator.colour: unknown key (allowed: count, base,",
        ),
        (
            f'name = "x"\nseed = 1\nmodels = ["kinematic"]\n[generator]\ncount = 2\n'
            f'base = "{BASE}"\nobstacles = 3\nobstacle_radius = [1, 2]\n'
            f'[sweep]\n"navigation.kk" = [1]\n',
            "navigation.kk: unknown key",
        ),
        ('name = "x"\nseed = [1\n', "malformed TOML"),
    ],
)
def test_malformed_batch_files(tmp_path, text, message):
    write(tmp_path, "a.toml", "")
    path = write(tmp_path, "batch.toml", text)
    with pytest.raises(BatchError, match=r"batch\.toml: .*") as err:
        prepare_cases(load_batch(path))
    assert message in str(err.value)
    assert "\n" not in str(err.value)


def test_impossible_generator_is_a_batch_error(tmp_path):
    path = write(
        tmp_path,
        "b.toml",
        FAMILY.replace("obstacle_radius = [5.0, 15.0]", "obstacle_radius = [90.0, 95.0]"),
    )
    with pytest.raises(BatchError, match="generator.obstacles: cannot place"):
        run_batch(path, tmp_path / "out", progress=False)


# --- generation ---------------------------------------------------------------------------


def test_generated_scenario_depends_only_on_seed_and_index(tmp_path):
    spec = load_batch(write(tmp_path, "b.toml", FAMILY)).generator
    many = generator.generate(spec, 11, "f", "b")
    few = generator.generate(type(spec)(**{**spec.__dict__, "count": 2}), 11, "f", "b")
    assert [s.to_dict() for s in few] == [s.to_dict() for s in many[:2]]
    for s in many:
        ws = s.workspace
        centres, radii = ws.centers_ned, ws.radii
        assert spec.obstacles[0] <= len(radii) <= spec.obstacles[1]
        for i in range(len(radii)):
            gaps = np.linalg.norm(centres - centres[i], axis=1) - radii - radii[i]
            assert np.all(np.delete(gaps, i) >= spec.min_gap)
            for p in (s.start_ned, s.target_ned):
                assert np.linalg.norm(centres[i] - p) - radii[i] - ws.vehicle_radius >= 5.0


# --- execution ----------------------------------------------------------------------------


@pytest.fixture(scope="module")
def family_run(tmp_path_factory) -> Path:
    """The FAMILY batch run once on one local worker (its results.csv, .parquet, report),
    for the tests that only read its output folder."""
    folder = tmp_path_factory.mktemp("family")
    run_batch(write(folder, "b.toml", FAMILY), folder / "out", workers=1, progress=False)
    return folder / "out"


@pytest.mark.serial  # a Dask cluster of two worker processes and two local workers
def test_same_results_for_1_and_2_workers_and_dask(tmp_path, dask_cluster):
    path = write(tmp_path, "b.toml", FAMILY)
    one = run_batch(path, tmp_path / "w1", workers=1, progress=False)
    run_batch(path, tmp_path / "w2", workers=2, progress=False)
    run_batch(path, tmp_path / "dask", scheduler=dask_cluster.scheduler_address, progress=False,
              report=False)  # fmt: skip
    batch_rows.write_results(tmp_path / "dask")
    reference = (tmp_path / "w1" / "results.csv").read_bytes()
    assert one.total == one.ran == 8 and one.failed == 0
    assert (tmp_path / "w2" / "results.csv").read_bytes() == reference
    assert (tmp_path / "dask" / "results.csv").read_bytes() == reference
    assert (tmp_path / "w1" / "report.md").read_text().count("| kinematic |") >= 3
    # every case reruns from its scenario file alone
    case = next((tmp_path / "w1" / "cases").iterdir())
    rerun = nav.simulate(nav.load_scenario(case / "scenario.toml")).summary()
    stored = read_json(case / "kinematic" / "summary.json")
    assert read_json(case / "kinematic" / "result.json")["summary"] == stored
    assert {k: v for k, v in stored.items() if k != "warnings"} == {
        "scenario": rerun["scenario"],
        "kinematic": rerun | {"optimality": None},  # the runner's, beside the model's own
    }


@pytest.mark.serial  # a Dask cluster of two worker processes and two local workers
def test_turbulent_batch_with_sensor_errors_same_on_1_and_2_workers_and_dask(
    tmp_path, dask_cluster
):
    """TURBULENT's two fields, each flown three times (1 and 2 local workers, Dask): the
    same bytes. 15 s of flight (TURBULENT's 30 s halved): the claim is the equality, which
    a shorter flight tests as well; the air and the sensors are still far above the
    bounds below (measured at 15 s: turbulence RMS 3.0 and 1.2 m/s north, position errors
    10.4 and 9.8 m RMS; at 30 s 3.1 and 1.4, 10.2 and 10.0)."""
    path = write(tmp_path, "t.toml", TURBULENT.replace("= [30.0]", "= [15.0]"))
    one = run_batch(path, tmp_path / "w1", workers=1, progress=False, logs=False)
    run_batch(path, tmp_path / "w2", workers=2, progress=False, logs=False, report=False)
    run_batch(path, tmp_path / "dask", scheduler=dask_cluster.scheduler_address, progress=False,
              logs=False, report=False)  # fmt: skip
    for folder in ("w2", "dask"):
        batch_rows.write_results(tmp_path / folder)
    reference = (tmp_path / "w1" / "results.csv").read_bytes()
    assert one.total == one.ran == 4 and one.errors == 0
    assert (tmp_path / "w2" / "results.csv").read_bytes() == reference
    assert (tmp_path / "dask" / "results.csv").read_bytes() == reference
    _, rows = batch_rows.load_rows(tmp_path / "w1")
    flights = [r for r in rows if r["model"] == "jsbsim:c172p"]
    kinematic = [r for r in rows if r["model"] == "kinematic"]
    # the air and the sensors were really on, and each field flew its own turbulence
    assert all(r["environment.turbulence_rms_mps.north"] > 0.1 for r in flights)
    assert all(r["sensors.rms_error.position_m"] > 1.0 for r in flights)
    assert (
        flights[0]["environment.turbulence_rms_mps.north"]
        != (flights[1]["environment.turbulence_rms_mps.north"])
    )
    assert len(kinematic) == 2 and all(r["status"] != "error" for r in kinematic)


def test_results_parquet_holds_the_csv_rows(family_run):
    pq = pytest.importorskip("pyarrow.parquet")  # the optional [parquet] extra
    with (family_run / "results.csv").open(newline="") as f:
        header, *rows = list(csv.reader(f))
    table = pq.read_table(family_run / "results.parquet")
    assert table.column_names == header and table.num_rows == len(rows) == 8
    cells = [["" if v is None else str(v) for v in row.values()] for row in table.to_pylist()]
    assert cells == rows


def test_failing_cases_are_errors_and_the_rest_completes(tmp_path):
    # a-good runs on both models; b-bad fails validation in its case (both models)
    scenario_file(tmp_path, "a-good.toml", simulation={"duration": 5.0}, flight={"duration": 5.0})
    paper = (ROOT / "scenarios" / "paper.toml").read_text()
    write(tmp_path, "b-bad.toml", paper.replace("radius = 150.0", "radius = -1.0"))
    path = write(
        tmp_path,
        "b.toml",
        """
        name = "errors"
        seed = 1
        models = ["kinematic", "jsbsim:c172p"]
        scenarios = ["*-*.toml"]
    """,
    )
    summary = run_batch(path, tmp_path / "out", workers=2, progress=False)
    got = statuses(tmp_path / "out")
    assert got == {
        ("0000-a-good", "kinematic"): "timeout",
        ("0000-a-good", "jsbsim:c172p"): "timeout",
        ("0001-b-bad", "kinematic"): "error",
        ("0001-b-bad", "jsbsim:c172p"): "error",
    }
    assert summary.failed == 2
    _, rows = batch_rows.load_rows(tmp_path / "out")
    assert "radius: must be > 0" in rows[2]["error"] and "b-bad.toml" in rows[2]["error"]
    assert "error" in (tmp_path / "out" / "report.md").read_text()
    # errors are finished runs: skipped on rerun unless retried
    assert run_batch(path, tmp_path / "out", progress=False, report=False).ran == 0
    again = run_batch(path, tmp_path / "out", progress=False, report=False, retry_errors=True)
    assert again.ran == 2


def _start_batch(
    folder: Path, name: str, scenarios: str, workers: int
) -> tuple[Path, subprocess.Popen]:
    """Write the kinematic batch ``name`` of FOLDER's scenario files matching ``scenarios``
    and start it in a child process; its output folder FOLDER/out and the process."""
    batch = write(folder, "b.toml", f"""
        name = "{name}"
        seed = 1
        models = ["kinematic"]
        scenarios = ["{scenarios}"]
    """)  # fmt: skip
    out = folder / "out"
    code = (
        "import sys\nfrom dnfsim.batch import run_batch\ntry:\n"
        f"    run_batch({str(batch)!r}, {str(out)!r}, workers={workers}, progress=False)\n"
        "except KeyboardInterrupt:\n    sys.exit(130)\n"
    )
    return out, subprocess.Popen([PYTHON, "-c", code], cwd=ROOT)


def _wait_for(predicate, what: str, proc: subprocess.Popen, timeout: float = 60.0) -> None:
    """Poll ``predicate`` until true; fail if the batch ends first or after ``timeout`` s
    of wall time (then the batch is killed)."""
    deadline = time.monotonic() + timeout
    while not predicate():
        if proc.poll() is not None:
            raise AssertionError(f"batch ended (code {proc.returncode}) before {what}")
        if time.monotonic() > deadline:
            proc.kill()
            proc.wait(timeout=30)
            raise AssertionError(f"timed out after {timeout} s waiting for {what}")
        time.sleep(0.05)


def test_killed_worker_is_an_error_and_the_rest_completes(tmp_path):
    # about 10 s of simulation: 1e6 controller samples
    scenario_file(tmp_path, "0-long.toml", control={"rate_hz": 10000.0},
                  simulation={"duration": 100.0, "position_tolerance": 1e-12})  # fmt: skip
    for i in range(4):
        scenario_file(tmp_path, f"{i + 1}-short.toml", simulation={"duration": 5.0 + i})
    out, proc = _start_batch(tmp_path, "kill", "?-*.toml", workers=2)
    marker = out / "cases" / "0000-0-long" / "kinematic" / WORKER_PID
    _wait_for(lambda: marker.exists() and marker.read_text(), "the long case to start", proc)
    os.kill(int(marker.read_text()), signal.SIGKILL)
    assert proc.wait(timeout=60) == 0
    got = statuses(out)
    assert got.pop(("0000-0-long", "kinematic")) == "error"
    assert set(got.values()) == {"timeout"} and len(got) == 4
    _, rows = batch_rows.load_rows(out)
    assert "worker process died" in rows[0]["error"] and "SIGKILL" in rows[0]["error"]


@pytest.mark.serial  # a Ctrl-C test (make test runs them alone)
def test_resume_after_ctrl_c_keeps_finished_runs(tmp_path):
    # six cases of about 1 s each on a loaded machine (12500-15000 controller samples, of
    # which a third of a second is the simulation: SIGINT lands while the third one runs)
    for i in range(6):
        scenario_file(tmp_path, f"{i}-case.toml", control={"rate_hz": 500.0},
                      simulation={"duration": 25.0 + i})  # fmt: skip
    out, proc = _start_batch(tmp_path, "resume", "*-case.toml", workers=1)
    results = lambda: sorted(out.glob("cases/*/kinematic/result.json"))  # noqa: E731
    _wait_for(lambda: len(results()) >= 2, "two finished runs", proc)
    proc.send_signal(signal.SIGINT)
    assert proc.wait(timeout=30) == 130
    finished = {p: p.stat().st_mtime_ns for p in results()}
    assert 2 <= len(finished) < 6
    summary = run_batch(tmp_path / "b.toml", out, workers=1, progress=False)
    assert summary.skipped == len(finished) and summary.ran == 6 - len(finished)
    assert {p: p.stat().st_mtime_ns for p in finished} == finished
    assert set(statuses(out).values()) == {"timeout"} and len(statuses(out)) == 6
    assert not list(out.glob(f"cases/*/kinematic/{WORKER_PID}"))


def test_output_folder_of_another_batch_is_refused(tmp_path, family_run):
    other = write(tmp_path, "c.toml", FAMILY.replace("seed = 11", "seed = 12"))
    before = sorted(p.relative_to(family_run) for p in family_run.rglob("*"))
    with pytest.raises(BatchError, match="holds results of another batch"):
        run_batch(other, family_run, progress=False)
    assert sorted(p.relative_to(family_run) for p in family_run.rglob("*")) == before
