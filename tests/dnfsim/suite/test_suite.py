"""A small suite end to end: the same scoreboard locally and on a Dask LocalCluster (real
Dask), a rerun that continues, the paired comparisons, a user's law, bad input."""

from __future__ import annotations

from pathlib import Path

import pytest

from dnfsim.batch.rows import load_rows
from dnfsim.cli import main
from dnfsim.jsonio import read_json
from dnfsim.suite.run import run_suite

ROOT = Path(__file__).resolve().parents[3]
LAWS = ["dnf-fixedwing", str(ROOT / "examples" / "gate_law.py") + ":make"]


def _rows(out: Path) -> list:
    suite = read_json(out / "suite.json")
    return [load_rows(out / b["dir"])[1] for b in suite["batches"]]


def test_small_suite_same_locally_and_on_dask_and_resumes(families, tmp_path, dask_cluster):
    local = run_suite(LAWS, tmp_path / "local", rungs=["envelope"], quick=True, workers=2,
                      progress=False, folder=families)  # fmt: skip
    assert len(local.batches) == 2 * 4 and local.errors == 0
    assert sum(p.summary.total for p in local.plans) == 8
    run_suite(LAWS, tmp_path / "dask", rungs=["envelope"], quick=True,
              scheduler=dask_cluster.scheduler_address, progress=False,
              folder=families)  # fmt: skip
    board = (tmp_path / "local" / "scoreboard.json").read_text()
    assert (tmp_path / "dask" / "scoreboard.json").read_text() == board
    assert _rows(tmp_path / "dask") == _rows(tmp_path / "local")

    scores = read_json(tmp_path / "local" / "scoreboard.json")
    assert {c["family"] for c in scores["cells"]} == {"behind", "clutter:2-3", "clutter:4-6",
                                                      "clutter:7-10"}  # fmt: skip
    assert {c["law"] for c in scores["cells"]} == set(LAWS)
    cell = next(c for c in scores["cells"] if c["family"] == "clutter:2-3")
    assert cell["runs"] == 1 and cell["min_clearance_p5_m"] is not None
    assert sum(s["count"] for s in cell["statuses"].values()) == 1
    assert cell["bank_travel_deg_median"] > 0 and cell["saturated_share_median"] is not None
    assert cell["throttle_travel_median"] is None  # a point mass has no throttle
    assert len(scores["paired"]) == 4  # one pair of laws on each family
    assert all(p["cases"] == 1 and "p_value" in p["mcnemar"] for p in scores["paired"])
    text = (tmp_path / "local" / "scoreboard.md").read_text()
    assert "gate_law.py:make" in text and "Paired comparisons" in text
    assert (tmp_path / "local" / "scoreboard.html").read_text().startswith("<!DOCTYPE html>")

    # a rerun continues: nothing left, then the one run whose result was lost
    again = run_suite(LAWS, tmp_path / "local", rungs=["envelope"], quick=True, workers=1,
                      progress=False, folder=families)  # fmt: skip
    assert all(p.summary.skipped == p.summary.total for p in again.plans)
    lost = next((tmp_path / "local" / "runs").rglob("result.json"))
    lost.unlink()
    again = run_suite(LAWS, tmp_path / "local", rungs=["envelope"], quick=True, workers=1,
                      progress=False, folder=families)  # fmt: skip
    assert sum(p.summary.ran for p in again.plans) == 1
    assert (tmp_path / "local" / "scoreboard.json").read_text() == board


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["nolaw"], "LAW: unknown law 'nolaw'"),
        (["dnf", "--rungs", "envelope,warp"], "--rungs: unknown rung 'warp'"),
        (["missing.py:make"], "LAW: missing.py:make: no such file missing.py"),
        (["dnf", "--aircraft", "nocraft"], "--aircraft: "),
    ],
)
def test_bad_input_is_one_line(args, message, tmp_path, capsys):
    assert main(["suite", *args, "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"dnfsim: error: {message}") and err.count("\n") == 1
