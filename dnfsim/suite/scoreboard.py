"""The suite's scoreboard: per law x aircraft x rung x family, from a suite's folder alone.

``scoreboard.json`` holds, per cell (law, aircraft, rung, family), and pooled over the
families per law x aircraft x rung (``pooled``, what the law cards show): the run count; every
status's count and rate with its 95 % Wilson interval; the 5th percentile of the minimum
clearance to the obstacles (m and turn radii; ``null`` without obstacles); flown length
over the obstacle-free Dubins-airplane optimum (median, 95th percentile); the time to
arrival (median over the ``arrived`` runs); the control effort (medians of each run's bank
travel ``∫|dφ/dt| dt`` and throttle travel); the load factor (median over the runs of each
run's 99th percentile, and the largest); the share of the flight at any saturation (median);
under the safety layer (a law ``LAW+backup``), the share of the guidance samples it overrode
(median) and the runs whose measured premise held (``safety.premise_held``, docs/safety.md:
a run without it has no guarantee from the layer's proposition). Then, per aircraft x rung x
family and pair of laws, on the cases both flew: McNemar's test on ``arrived`` and bootstrap
intervals of the difference of the ``arrived`` rates and of the median paired differences of
flown / Dubins and of the minimum clearance
(:mod:`dnfsim.batch.stats`, resampling the cases of one scenario together, seeded by the
family's seed). ``scoreboard.md`` and ``scoreboard.html`` show the same tables, after a
chart of the pooled arrival rates (``figures/arrived.png``).
"""

from __future__ import annotations

import itertools
import math
from collections import Counter
from pathlib import Path
from typing import Any

from dnfsim.batch import figures, labels
from dnfsim.batch import stats as st
from dnfsim.batch.cells import estimate
from dnfsim.batch.document import Document
from dnfsim.batch.rows import Row, load_rows
from dnfsim.batch.study import STATUS_ORDER, finite
from dnfsim.jsonio import read_json, write_json
from dnfsim.runner import ModelName

STATUSES = (*(s for s in STATUS_ORDER if s != "lost"), "error")
"""Every status a scoreboard cell counts."""
SHOWN = ("arrived", "captured", "collision", "boundary", "ground", "stall", "upset", "timeout")
"""The statuses of the scoreboard's table (the others are in ``scoreboard.json``)."""

Cell = tuple[str, str, str, str]  # law, aircraft, rung, family
CHART = Path("figures") / "arrived.png"
"""The chart of the pooled arrival rates, in the suite's folder."""


def clearance_m(row: Row) -> float | None:
    """The run's smallest clearance to an obstacle (m), ``None`` without obstacles."""
    values = [finite(v) for k, v in row.items() if k.startswith("min_clearance_m.obstacles.")]
    values = [v for v in values if v is not None]
    return min(values) if values else None


def clearance_r(row: Row) -> float | None:
    """:func:`clearance_m` in turn radii (the anchor's ``turn_radius_m``)."""
    c, r = clearance_m(row), finite(row.get("optimality.turn_radius_m"))
    return None if c is None or not r else c / r


def saturated_share(row: Row) -> float | None:
    t, s = finite(row.get("t_end")), finite(row.get("effort.saturated_time_s"))
    return None if not t or s is None else s / t


def layer_scores(rows: list[Row]) -> dict[str, Any]:
    """The safety layer's override share (median over the runs that flew under it) and the
    count of those runs whose measured premise held (``None`` and 0 of 0 without it)."""
    layered = [r for r in rows if r.get("safety.mode") == "backup"]
    return {
        "override_share_median": _q([finite(r.get("safety.override_share")) for r in layered], 0.5),
        "premise_held": sum(r.get("safety.premise_held") is True for r in layered),
        "layered_runs": len(layered),
    }


def _q(values: list[Any], q: float) -> float | None:
    v = st.quantile([x for x in values if x is not None], q)
    return None if math.isnan(v) else v


def cell_scores(rows: list[Row]) -> dict[str, Any]:
    """The scores of one cell's runs (see the module docstring)."""
    n = len(rows)
    counts = Counter(r["status"] for r in rows)
    statuses = {}
    for status in STATUSES:
        k = counts[status]
        low, high = st.wilson(k, n)
        statuses[status] = {"count": k, "rate": k / n if n else None,
                            "low": None if math.isnan(low) else low,
                            "high": None if math.isnan(high) else high}  # fmt: skip
    col = {key: [finite(r.get(key)) for r in rows] for key in (
        "optimality.flown_over_dubins", "effort.bank_travel_deg", "effort.throttle_travel",
        "effort.load_factor_p99")}  # fmt: skip
    arrived = [finite(r.get("capture.t")) for r in rows if r["status"] == "arrived"]
    loads = [v for v in col["effort.load_factor_p99"] if v is not None]
    return {
        "runs": n,
        "statuses": statuses,
        "min_clearance_p5_m": _q([clearance_m(r) for r in rows], 0.05),
        "min_clearance_p5_turn_radii": _q([clearance_r(r) for r in rows], 0.05),
        "flown_over_dubins_median": _q(col["optimality.flown_over_dubins"], 0.5),
        "flown_over_dubins_p95": _q(col["optimality.flown_over_dubins"], 0.95),
        "arrival_time_s_median": _q(arrived, 0.5),
        "bank_travel_deg_median": _q(col["effort.bank_travel_deg"], 0.5),
        "throttle_travel_median": _q(col["effort.throttle_travel"], 0.5),
        "load_factor_p99_median": _q(loads, 0.5),
        "load_factor_p99_max": max(loads) if loads else None,
        "saturated_share_median": _q([saturated_share(r) for r in rows], 0.5),
    } | layer_scores(rows)


def _estimate(e: st.Estimate) -> dict[str, Any]:
    def num(x: float) -> float | None:
        return None if math.isnan(x) else x

    return {"value": num(e.value), "low": num(e.low), "high": num(e.high), "n": e.n}


def paired_scores(a: list[Row], b: list[Row], seed: int, label: str) -> dict[str, Any] | None:
    """Law B against law A on the cases both flew without an error (``None``: none)."""
    by_case = {r["case"]: r for r in b if r["status"] != "error"}
    pairs = [(r, by_case[r["case"]]) for r in a if r["status"] != "error" and r["case"] in by_case]
    if not pairs:
        return None
    ok_a = [ra["status"] == "arrived" for ra, _ in pairs]
    ok_b = [rb["status"] == "arrived" for _, rb in pairs]
    test = st.mcnemar(sum(x and not y for x, y in zip(ok_a, ok_b, strict=True)),
                      sum(y and not x for x, y in zip(ok_a, ok_b, strict=True)))  # fmt: skip
    clusters = [ra["scenario"] for ra, _ in pairs]

    def diff(get) -> dict[str, Any]:
        return _estimate(st.paired_difference([get(ra) for ra, _ in pairs],
                                              [get(rb) for _, rb in pairs], clusters, seed,
                                              f"{label}: {get.__name__}"))  # fmt: skip

    def flown_over_dubins(row: Row) -> float | None:
        return finite(row.get("optimality.flown_over_dubins"))

    return {
        "cases": len(pairs),
        "mcnemar": {"only_a_arrived": test.b, "only_b_arrived": test.c, "method": test.method,
                    "p_value": test.p_value},
        "arrived_rate_difference": _estimate(st.rate_difference(
            [float(x) for x in ok_a], [float(x) for x in ok_b], clusters, seed,
            f"{label}: arrived")),
        "flown_over_dubins_difference": diff(flown_over_dubins),
        "min_clearance_m_difference": diff(clearance_m),
    }  # fmt: skip


def collect(out: Path) -> tuple[dict[str, Any], dict[Cell, list[Row]], dict[Cell, int]]:
    """The suite's manifest, every cell's rows and every cell's seed."""
    suite = read_json(out / "suite.json")
    cells: dict[Cell, list[Row]] = {}
    seeds: dict[Cell, int] = {}
    for batch in suite["batches"]:
        run_dir = out / batch["dir"]
        if not (run_dir / "batch.json").exists():
            continue
        _, rows = load_rows(run_dir)
        for row in rows:
            rung = ModelName.parse(row["model"]).kind
            key = (batch["law"], batch["aircraft"], rung, batch["family"])
            cells.setdefault(key, []).append(row)
            seeds[key] = batch["seed"]
    return suite, cells, seeds


def scoreboard(out: str | Path) -> dict[str, Any]:
    """The scoreboard of a suite's folder as ``scoreboard.json`` holds it."""
    suite, cells, seeds = collect(Path(out))
    board = [{"law": law, "aircraft": ac, "rung": rung, "family": family} | cell_scores(rows)
             for (law, ac, rung, family), rows in cells.items()]  # fmt: skip
    pooled: dict[tuple[str, str, str], list[Row]] = {}
    for (law, ac, rung, _), rows in cells.items():
        pooled.setdefault((law, ac, rung), []).extend(rows)
    paired = []
    groups = sorted({(ac, rung, family) for _, ac, rung, family in cells})
    for ac, rung, family in groups:
        for law_a, law_b in itertools.combinations(suite["laws"], 2):
            a, b = cells.get((law_a, ac, rung, family)), cells.get((law_b, ac, rung, family))
            if a is None or b is None:
                continue
            label = f"{ac} {rung} {family}: {law_b} - {law_a}"
            scores = paired_scores(a, b, seeds[(law_a, ac, rung, family)], label)
            if scores is not None:
                paired.append({"aircraft": ac, "rung": rung, "family": family, "law_a": law_a,
                               "law_b": law_b} | scores)  # fmt: skip
    return {
        "suite_version": suite["suite_version"], "split": suite["split"],
        "quick": suite["quick"], "laws": suite["laws"], "aircraft": suite["aircraft"],
        "rungs": suite["rungs"], "cells": board,
        "pooled": [{"law": law, "aircraft": ac, "rung": rung} | cell_scores(rows)
                   for (law, ac, rung), rows in pooled.items()],
        "paired": paired,
        "not_sized": suite["not_sized"],
    }  # fmt: skip


def number_cell(x: float | None, scale: float = 1.0, unit: str = "") -> str:
    """A score as a table shows it (``-``: none)."""
    return "-" if x is None else f"{labels.number(scale * x)}{unit}"


def rate_cell(s: dict[str, Any]) -> str:
    """A status's count with its rate and Wilson interval (``0`` alone when none)."""
    if not s["count"]:
        return "0"
    return f"{s['count']} ({100 * s['rate']:.0f} % [{100 * s['low']:.0f}–{100 * s['high']:.0f}])"


STATUS_HEADER = ["runs", *SHOWN]
SCORE_HEADER = ["clearance p5 m (R)", "flown / Dubins med / p95", "arrival s",
                "bank travel deg", "throttle travel", "n p99 (g)", "saturated",
                "layer: overrides / premise held"]  # fmt: skip


def status_cells(c: dict[str, Any]) -> list[Any]:
    """A cell's run count and :data:`SHOWN` statuses, as the tables show them."""
    return [c["runs"], *(rate_cell(c["statuses"][s]) for s in SHOWN)]


def score_cells(c: dict[str, Any]) -> list[str]:
    """A cell's scores under :data:`SCORE_HEADER`, as the tables show them."""
    n = number_cell
    return [
        f"{n(c['min_clearance_p5_m'])} ({n(c['min_clearance_p5_turn_radii'])})",
        f"{n(c['flown_over_dubins_median'])} / {n(c['flown_over_dubins_p95'])}",
        n(c["arrival_time_s_median"]), n(c["bank_travel_deg_median"]),
        n(c["throttle_travel_median"]), n(c["load_factor_p99_median"]),
        n(c["saturated_share_median"], 100, " %"),
        "-" if not c.get("layered_runs") else
        f"{n(c['override_share_median'], 100, ' %')} / {c['premise_held']} of {c['layered_runs']}",
    ]  # fmt: skip


def _est(e: dict[str, Any], percent: bool = False) -> str:
    nan = math.nan
    return estimate(st.Estimate(*(nan if e[k] is None else e[k] for k in ("value", "low",
                                                                          "high")),
                                e["n"], e["n"]), percent)  # fmt: skip


def document(board: dict[str, Any], chart: Path | None = None) -> Document:
    """The scoreboard as a report (tables of :func:`scoreboard`'s numbers), with the
    ``chart`` of the pooled arrival rates (:func:`dnfsim.batch.figures.arrival_rates`)."""
    split = board["split"] + (", quick" if board["quick"] else "")
    doc = Document(f"Suite scoreboard (suite v{board['suite_version']}, {split} seeds)")
    doc.paragraph(
        f"Laws {', '.join(f'`{labels.law(x)}`' for x in board['laws'])} on "
        f"{', '.join(board['aircraft'])}, rungs {', '.join(board['rungs'])}. Rates with 95 % "
        "Wilson intervals; clearance to the obstacles (5th percentile over the runs, m and "
        "turn radii R); flown length over the Dubins-airplane optimum (median / 95th "
        "percentile); time to arrival (median of the arrived runs); bank travel ∫|dφ/dt| dt "
        "and throttle travel (medians); load factor (median of the runs' 99th percentiles); "
        "share of the flight at a saturation (median). docs/suite.md says what each family "
        "varies; never tune a law on the test seeds."
    )
    if chart is not None:
        doc.figure(chart, "The arrived rate of each law pooled over the families, with its "
                   "95 % Wilson interval, per aircraft and rung.")  # fmt: skip
    for ac, rung in itertools.product(board["aircraft"], board["rungs"]):
        cells = [c for c in board["cells"] if c["aircraft"] == ac and c["rung"] == rung]
        if not cells:
            continue
        doc.heading(f"{ac}, {rung} rung")
        doc.table(["law", "family", *STATUS_HEADER],
                  [[f"`{labels.law(c['law'])}`", c["family"], *status_cells(c)]
                   for c in cells])  # fmt: skip
        doc.table(["law", "family", *SCORE_HEADER],
                  [[f"`{labels.law(c['law'])}`", c["family"], *score_cells(c)]
                   for c in cells])  # fmt: skip
    if board["paired"]:
        doc.heading("Paired comparisons (law B - law A on the same cases)")
        doc.paragraph(
            "McNemar's test on `arrived` (cases where only A / only B arrived, p-value); the "
            "difference of the arrived rates, and the median paired differences of flown / "
            "Dubins and of the minimum obstacle clearance (m), with cluster-bootstrap 95 % "
            "intervals."
        )
        doc.table(
            ["aircraft", "rung", "family", "A", "B", "cases", "only A / only B (p)",
             "arrived B - A", "flown/Dubins B - A", "clearance m B - A"],
            [[p["aircraft"], p["rung"], p["family"], f"`{labels.law(p['law_a'])}`",
              f"`{labels.law(p['law_b'])}`", p["cases"],
              f"{p['mcnemar']['only_a_arrived']} / {p['mcnemar']['only_b_arrived']} "
              f"({p['mcnemar']['p_value']:.2g})",
              _est(p["arrived_rate_difference"], percent=True),
              _est(p["flown_over_dubins_difference"]),
              _est(p["min_clearance_m_difference"])] for p in board["paired"]])  # fmt: skip
    if board["not_sized"]:
        doc.heading("Families not sized for an aircraft")
        doc.table(
            ["family", "aircraft", "why"],
            [[s["family"], s["aircraft"], s["reason"]] for s in board["not_sized"]],
        )
    return doc


def write_scoreboard(out: str | Path) -> Path:
    """Write ``scoreboard.json``, ``scoreboard.md``, ``scoreboard.html`` and the chart of
    the pooled arrival rates (:data:`CHART`) into a suite's folder (from its files alone);
    the Markdown file's path."""
    out = Path(out)
    board = scoreboard(out)
    write_json(out / "scoreboard.json", board)
    chart = figures.arrival_rates(board)
    doc = document(board, None if chart is None else figures.save(chart, out / CHART))
    (out / "scoreboard.md").write_text(doc.markdown(out) + "\n")
    (out / "scoreboard.html").write_text(doc.html())
    return out / "scoreboard.md"
