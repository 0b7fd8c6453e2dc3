"""The law cards of a small real suite (envelope rung): one card per law with the
scoreboard's numbers, the worst cases those with the least clearance, their figures real
PNG files, their replay lines naming real cases; rebuilt the same from the folder alone;
a folder that is no suite's is a one-line error."""

from __future__ import annotations

import math
import re
import shlex
from pathlib import Path

import pytest

from dnfsim.batch.rows import load_rows
from dnfsim.cli import main
from dnfsim.jsonio import read_json
from dnfsim.suite.cards import WORST, case_hash
from dnfsim.suite.run import run_suite
from dnfsim.suite.scoreboard import rate_cell
from tests.dnfsim.suite.conftest import small_families

LAWS = ["pure-pursuit", "dnf-fixedwing"]  # pure pursuit flies into the clutter


@pytest.fixture(scope="module")
def suite(tmp_path_factory) -> Path:
    tmp = tmp_path_factory.mktemp("cards")
    run_suite(LAWS, tmp / "suite", rungs=["envelope"], quick=True, workers=2, progress=False,
              folder=small_families(tmp / "families"))  # fmt: skip
    return tmp / "suite"


def _worst_table(text: str) -> list[list[str]]:
    """The rows of a card's worst-case table (one rung here)."""
    part = text.split("### Worst cases", 1)[1]
    rows = [line.strip("|").split("|") for line in part.splitlines() if line.startswith("| ")]
    return [[c.strip() for c in row] for row in rows[1:]]  # the header left out


def _expected_worst(suite: Path, law: str) -> list[tuple[str, str]]:
    """(family, case) of the law's least-clearance runs, ranked here from the runs' rows:
    ended on a surface first, then the smallest obstacle clearance over the turn radius
    (each case is its own scenario here: no sweep in these families)."""
    runs = []
    for batch in read_json(suite / "suite.json")["batches"]:
        if batch["law"] != law:
            continue
        for row in load_rows(suite / batch["dir"])[1]:
            obstacles = [v for k, v in row.items() if k.startswith("min_clearance_m.obstacles.")]
            clearance = min(obstacles) / row["optimality.turn_radius_m"] if obstacles else math.inf
            surface = row["status"] in ("collision", "boundary", "ground")
            assert row["scenario"].endswith(row["case"])
            runs.append(((not surface, clearance), batch["family"], row["case"]))
    return [(family, case) for _, family, case in sorted(runs)[:WORST]]


def test_every_law_gets_a_card_with_the_scoreboards_numbers(suite):
    board = read_json(suite / "scoreboard.json")
    assert sorted(p.name for p in (suite / "cards").glob("*.md")) == sorted(
        f"{law}.md" for law in LAWS
    )
    for law in LAWS:
        text = (suite / "cards" / f"{law}.md").read_text()
        assert text.startswith(f"# Law card: {law}\n")
        (pooled,) = [c for c in board["pooled"] if c["law"] == law]
        cells = [c for c in board["cells"] if c["law"] == law]
        assert pooled["runs"] == sum(c["runs"] for c in cells) == 4
        assert f"| c172p | envelope | 4 | {rate_cell(pooled['statuses']['arrived'])} |" in text
        for cell in cells:
            assert f"| {cell['family']} | {cell['runs']} | " in text
        html = (suite / "cards" / f"{law}.html").read_text()
        assert html.startswith("<!DOCTYPE html>") and "data:image/png;base64," in html


def test_the_scoreboard_charts_the_pooled_arrival_rates(suite):
    chart = suite / "figures" / "arrived.png"
    assert chart.read_bytes().startswith(b"\x89PNG\r\n\x1a\n") and chart.stat().st_size > 10_000
    assert "![arrived](figures/arrived.png)" in (suite / "scoreboard.md").read_text()


@pytest.mark.parametrize("law", LAWS)
def test_the_worst_cases_have_the_least_clearance(suite, law):
    table = _worst_table((suite / "cards" / f"{law}.md").read_text())
    assert [(row[1], row[3]) for row in table] == _expected_worst(suite, law)
    assert len(table) == WORST


def test_a_collision_comes_first(suite):
    table = _worst_table((suite / "cards" / "pure-pursuit.md").read_text())
    assert table[0][5] == "collision"


@pytest.mark.parametrize("law", LAWS)
def test_figures_are_pngs_and_replay_lines_name_real_cases(suite, law):
    text = (suite / "cards" / f"{law}.md").read_text()
    figures = re.findall(r"!\[[^]]*\]\(([^)]+)\)", text)
    assert len(figures) == WORST
    for rel in figures:
        data = (suite / "cards" / rel).read_bytes()
        assert data.startswith(b"\x89PNG\r\n\x1a\n") and len(data) > 10_000
    lines = re.findall(r"`(dnfsim run [^`]+)`", text)
    assert len(lines) == WORST
    for line, row in zip(lines, _worst_table(text), strict=True):
        args = shlex.split(line)
        scenario = suite / args[2]
        assert scenario.is_file() and scenario.parent.name == row[3]  # the case's folder
        assert case_hash(scenario.read_text()) == row[4]
        assert f"/{row[1].replace(':', '-')}/{law}/cases/" in args[2]
        assert args[args.index("--law") + 1] == law
        assert args[args.index("--aircraft") + 1] == "c172p"
        assert "--ladder" in args  # the envelope rung: flown by the ladder


def test_cards_are_rebuilt_the_same_without_flying(suite, capsys):
    files = sorted(p for p in (suite / "cards").rglob("*") if p.is_file())
    before = {p: p.read_bytes() for p in files}
    results = sorted(suite.rglob("result.json"))
    stamps = [p.stat().st_mtime_ns for p in results]
    assert main(["cards", str(suite)]) == 0
    assert str(suite / "cards" / "pure-pursuit.md") in capsys.readouterr().out
    assert {p: p.read_bytes() for p in files} == before
    assert sorted(p for p in (suite / "cards").rglob("*") if p.is_file()) == files
    assert [p.stat().st_mtime_ns for p in results] == stamps  # nothing flown again


def test_the_case_hash_ignores_the_folder():
    a = 'name = "x"\ndescription = "written in /a"\nseed = 1\n'
    b = 'name = "x"\ndescription = "written in /b"\nseed = 1\n'
    assert case_hash(a) == case_hash(b) != case_hash(a.replace("seed = 1", "seed = 2"))


def test_a_folder_that_is_no_suite_is_one_line(tmp_path, capsys):
    assert main(["cards", str(tmp_path / "missing")]) == 2
    err = capsys.readouterr().err
    missing = tmp_path / "missing"
    assert err == f"dnfsim: error: {missing}: not a suite output folder (no suite.json)\n"
    (tmp_path / "empty").mkdir()
    (tmp_path / "empty" / "suite.json").write_text("{not json")
    assert main(["cards", str(tmp_path / "empty")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("dnfsim: error: ") and err.count("\n") == 1
