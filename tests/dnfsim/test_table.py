"""The result table a run prints (:mod:`dnfsim.table`)."""

from __future__ import annotations

import nav
from dnfsim.runner import run_case
from dnfsim.table import flight_rows, result_table
from tests.conftest import SCENARIOS


def test_a_flight_under_the_safety_layer_says_what_the_layer_did(tmp_path):
    paper = nav.load_scenario(SCENARIOS / "paper.toml")
    layered = nav.with_settings(paper, ['control.safety="backup"'])
    summary = run_case(layered, "envelope:c172p", tmp_path / "on", log=False,
                       law="pure-pursuit")  # fmt: skip
    flight, safety = summary["envelope"], summary["envelope"]["safety"]
    rows = dict(flight_rows(flight, summary["comparison"]))
    assert rows["safety layer"] == (
        f"backup, margin 0.833 units: overrode {100 * safety['override_share']:.1f} % of the "
        f"samples ({safety['override_time_s']:.1f} s) in {safety['takeovers']} take-overs; "
        "premise held"
    )
    assert safety["takeovers"] >= 1 and safety["premise_held"] is True
    plain = run_case(paper, "envelope:c172p", tmp_path / "off", log=False)
    assert "safety layer" not in dict(flight_rows(plain["envelope"], plain["comparison"]))
    table = result_table(flight_rows(flight, summary["comparison"]), "title")
    assert table.splitlines()[0] == "title" and "safety layer" in table


def test_under_sensor_errors_the_row_gives_the_sensors_inflation(tmp_path):
    paper = nav.load_scenario(SCENARIOS / "paper.toml")
    sensed = nav.with_settings(paper, ['control.safety="backup"', "sensors.position_sigma_m=5.0",
                                       "sensors.latency_s=0.2"])  # fmt: skip
    summary = run_case(sensed, "envelope:c172p", tmp_path, log=False, law="pure-pursuit")
    safety = summary["envelope"]["safety"]
    row = dict(flight_rows(summary["envelope"], summary["comparison"]))["safety layer"]
    assert safety["sensing_inflation"] > 0.5 and safety["sensing_error"] > 0.1
    assert row.startswith(
        f"backup, margin 0.833 units (+ {safety['sensing_inflation']:.3g} for the sensors): "
    )
