"""A suite law ``LAW+backup``: ``LAW`` flown under the runtime safety layer on the same cases
(docs/suite.md), paired with ``LAW``, with the layer's override share and measured premise in
the scoreboard."""

from __future__ import annotations

import tomllib

import pytest

from dnfsim.batch.file import BatchError
from dnfsim.batch.rows import load_rows
from dnfsim.jsonio import read_json
from dnfsim.suite.run import law_spec, run_suite, split_layer

LAWS = ["pure-pursuit", "pure-pursuit+backup"]


def test_law_names_with_the_layer():
    assert split_layer("dnf-fixedwing+backup") == ("dnf-fixedwing", True)
    assert split_layer("dnf-fixedwing") == ("dnf-fixedwing", False)
    assert law_spec("l1+backup") == "l1+backup"
    with pytest.raises(Exception, match="unknown law 'nope'"):
        law_spec("nope+backup")
    with pytest.raises(BatchError, match="no such file"):
        law_spec("missing.py:make+backup")


def test_the_layered_law_flies_the_same_cases_under_the_layer(families, tmp_path):
    """Blind pure pursuit on one clutter case per level (envelope rung): the same case ids and
    scenarios but for ``control.safety``, the summaries' law ``pure-pursuit+backup``, its
    premise measured, and no collision under the layer."""
    out = tmp_path / "suite"
    done = run_suite(LAWS, out, rungs=["envelope"], quick=True, workers=2, progress=False,
                     folder=families)  # fmt: skip
    assert done.errors == 0
    suite = read_json(out / "suite.json")
    runs = {(b["family"], b["law"]): out / b["dir"] for b in suite["batches"]}
    for family in ("behind", "clutter:2-3", "clutter:4-6", "clutter:7-10"):
        plain, layered = runs[(family, LAWS[0])], runs[(family, LAWS[1])]
        rows_plain, rows_layered = load_rows(plain)[1], load_rows(layered)[1]
        assert [r["case"] for r in rows_plain] == [r["case"] for r in rows_layered]
        for a, b in zip(rows_plain, rows_layered, strict=True):
            assert a.get("safety.mode") is None and b["safety.mode"] == "backup"
            assert b["law"] == "pure-pursuit+backup" and b["safety.premise_held"] is True
            assert b["status"] != "collision"
            scen_a = tomllib.loads((plain / "cases" / a["case"] / "scenario.toml").read_text())
            scen_b = tomllib.loads((layered / "cases" / b["case"] / "scenario.toml").read_text())
            assert scen_b["control"].pop("safety") == "backup"
            scen_a["control"].pop("safety", None)
            scen_a.pop("description"), scen_b.pop("description")  # they name their batch file
            assert scen_a == scen_b
    board = read_json(out / "scoreboard.json")
    cells = {(c["law"], c["family"]): c for c in board["cells"]}
    assert cells[(LAWS[0], "clutter:7-10")]["layered_runs"] == 0
    layered = cells[(LAWS[1], "clutter:7-10")]
    assert layered["layered_runs"] == layered["premise_held"] == 1
    assert 0 < layered["override_share_median"] < 1
    assert {(p["law_a"], p["law_b"]) for p in board["paired"]} == {tuple(LAWS)}
    assert "premise held" in (out / "scoreboard.md").read_text()
