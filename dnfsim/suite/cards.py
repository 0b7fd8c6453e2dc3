"""Law cards: one page per law of a suite's folder, its scores and its worst cases.

``DIR/cards/<law>.md`` and ``.html`` (:func:`write_cards`), from the folder alone (no run
is flown): the law's scores pooled over the families per aircraft x rung (the scoreboard's
``pooled``), its scores per family (the scoreboard's cells), both read from
``scoreboard.json``; then, per aircraft x rung, its :data:`WORST` worst cases: the runs
that ended on a surface first (:data:`SURFACES`), then the smallest clearance to an
obstacle in turn radii, then to the boundary, the worst of each scenario first. Each is
named by its family, the family's seed, its case and the case's hash (:func:`case_hash`),
drawn from its ``track.json`` (:func:`dnfsim.batch.figures.case_figure`,
``DIR/cards/figures/``) and given the ``dnfsim run`` line that flies it again.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
import shlex
import tomllib
from pathlib import Path
from typing import Any

import nav
from dnfsim.batch import figures, labels
from dnfsim.batch.document import Document
from dnfsim.batch.file import BatchError, model_dir
from dnfsim.batch.rows import Row
from dnfsim.batch.run import SCENARIO
from dnfsim.batch.study import finite
from dnfsim.jsonio import read_json
from dnfsim.runner import TRACK, ModelName
from dnfsim.suite import scoreboard as sb
from dnfsim.suite.families import slug

WORST = 3
"""Worst cases per aircraft x rung on a card."""
SURFACES = ("collision", "boundary", "ground")
"""Statuses of a run that ended on a surface: the worst cases, before any clearance."""
OTHER = ("error",)
"""A status the card's tables show beside the scoreboard's
:data:`dnfsim.suite.scoreboard.SHOWN`."""


def check_suite_folder(out: Path) -> None:
    """Raise a one-line :class:`BatchError` unless ``out`` is a suite's output folder (a
    readable ``suite.json``)."""
    path = out / "suite.json"
    if not path.is_file():
        raise BatchError(f"{out}: not a suite output folder (no suite.json)")
    try:
        suite = read_json(path)
    except (OSError, ValueError) as err:
        raise BatchError(f"{path}: unreadable ({err})") from None
    if not isinstance(suite, dict) or "batches" not in suite:
        raise BatchError(f"{path}: batches: missing (not a suite's manifest)")


def case_hash(scenario_toml: str) -> str:
    """The first 12 hex digits of the sha256 of a case's scenario without its description
    (which names the folder it was written in): the same case has the same hash in every
    suite folder and on every machine."""
    data = tomllib.loads(scenario_toml)
    data.pop("description", None)
    return hashlib.sha256(json.dumps(data, sort_keys=True).encode()).hexdigest()[:12]


def boundary_r(row: Row) -> float | None:
    """The run's smallest clearance to the world's boundary in turn radii."""
    c, r = finite(row.get("min_clearance_m.boundary")), finite(row.get("optimality.turn_radius_m"))
    return None if c is None or not r else c / r


def worst_key(item: tuple[dict[str, Any], Row]) -> tuple:
    """How worst cases are ranked: ended on a surface, then the smallest obstacle clearance
    (R), then the smallest boundary clearance (R); ties by family and case."""
    batch, row = item
    inf = math.inf
    obstacle, boundary = sb.clearance_r(row), boundary_r(row)
    return (row["status"] not in SURFACES, inf if obstacle is None else obstacle,
            inf if boundary is None else boundary, batch["family"], row["case"])  # fmt: skip


def replay_line(batch: dict[str, Any], row: Row, out: Path) -> str:
    """The ``dnfsim run`` line that flies the run again, from the suite folder ``out``: the
    case's scenario, its aircraft (the case's own profile file when its batch changed
    profile keys), the law; the point-mass rungs are flown by ``--ladder`` (every rung).
    Quoted for a POSIX shell where a path needs it."""
    model = ModelName.parse(row["model"])
    case_dir = Path(batch["dir"]) / "cases" / row["case"]
    own = sorted((out / case_dir / "aircraft" / model_dir(row["model"])).glob("*.toml"))
    aircraft = str(own[0].relative_to(out)) if own else model.aircraft
    ladder = [] if model.kind == "jsbsim" else ["--ladder"]
    return shlex.join(["dnfsim", "run", str(case_dir / SCENARIO), "--aircraft", str(aircraft),
                       "--law", batch["law"], *ladder, "--out", "replay"])  # fmt: skip


def _runs(out: Path, suite: dict[str, Any]) -> dict[tuple[str, str, str], list]:
    """Every finished run as ``(batch, row)``, per law x aircraft x rung."""
    _, cells, _ = sb.collect(out)
    batches = {(b["law"], b["aircraft"], b["family"]): b for b in suite["batches"]}
    runs: dict[tuple[str, str, str], list] = {}
    for (law, ac, rung, family), rows in cells.items():
        runs.setdefault((law, ac, rung), []).extend((batches[law, ac, family], r) for r in rows)
    return runs


def worst_runs(runs: list[tuple[dict[str, Any], Row]], n: int = WORST) -> list:
    """The ``n`` worst of ``(batch, row)`` runs (:func:`worst_key`, runs in ``error`` left
    out), the worst of each scenario first (the sweep points of one field, e.g. both
    turbulence levels of a case, are one scenario), as the batch report's worst runs."""
    ranked = sorted((x for x in runs if x[1]["status"] != "error"), key=worst_key)
    firsts: dict[tuple[str, str], tuple] = {}
    for batch, row in ranked:
        firsts.setdefault((batch["family"], row["scenario"]), (batch, row))
    chosen = {id(x) for x in firsts.values()}
    return ([*firsts.values()] + [x for x in ranked if id(x) not in chosen])[:n]


def _worst_section(doc: Document, out: Path, figure_stem: str, title: str, runs: list) -> None:
    ranked = worst_runs(runs)
    if not ranked:
        return
    doc.heading(f"Worst cases: {title}", 3)
    doc.paragraph(
        "The runs that ended on a surface first, then the smallest clearance to an obstacle, "
        "then to the boundary; the worst of each scenario first (both turbulence levels of "
        "a case are one scenario). Each figure: the top view (obstacles dashed: their full "
        "extent; filled: their cross-section at the altitude where the path passes closest) "
        "and the altitude along the path (an obstacle the path passes over, under, through "
        "or within a vehicle radius of, where it passes closest: dashed, its full height; "
        "filled, the altitudes it fills there); solid: the flown path, dashed: its "
        "kinematic twin, a cross where it ended on a surface; green dot: the start; red "
        "star, dotted line: the target."
    )
    info = []
    for batch, row in ranked:
        case_dir = out / batch["dir"] / "cases" / row["case"]
        info.append(case_hash((case_dir / SCENARIO).read_text()))
    doc.table(
        ["", "family", "seed", "case", "hash", "status", "clearance m (R)", "boundary m (R)",
         "detail"],
        [[k + 1, b["family"], b["seed"], r["case"], h, r["status"],
          f"{sb.number_cell(sb.clearance_m(r))} ({sb.number_cell(sb.clearance_r(r))})",
          f"{sb.number_cell(finite(r.get('min_clearance_m.boundary')))} "
          f"({sb.number_cell(boundary_r(r))})", str(r.get("detail") or "")[:120]]
         for k, ((b, r), h) in enumerate(zip(ranked, info, strict=True))],
    )  # fmt: skip
    for k, ((batch, row), digest) in enumerate(zip(ranked, info, strict=True)):
        case_dir = out / batch["dir"] / "cases" / row["case"]
        folder = case_dir / model_dir(row["model"])
        track = folder / TRACK
        if not track.exists():
            doc.paragraph(f"{k + 1}. {batch['family']} case {row['case']}: no {TRACK}.")
            continue
        tracks = read_json(track)
        flown = next(name for name in tracks if name not in ("kinematic", "kinematic-drift"))
        name = f"{k + 1}. {batch['family']}, seed {batch['seed']}, case {row['case']} ({digest})"
        scenario = nav.load_scenario(case_dir / SCENARIO)
        fig = figures.case_figure(f"{name}: {row['status']}", scenario, tracks, flown,
                                  row["status"])  # fmt: skip
        path = figures.save(fig, out / "cards" / "figures" / f"{figure_stem}-{k + 1}.png")
        doc.figure(path, f"{name}: {row['status']}, {row.get('detail') or ''}")
        doc.paragraph(f"Fly it again, in the suite folder: `{replay_line(batch, row, out)}`")


def card(board: dict[str, Any], law: str, runs: dict, out: Path) -> Document:
    """The card of ``law`` (its figures written under ``out/cards/figures``)."""
    split = f"{board['split']} seeds" + (", the quick subset" if board["quick"] else "")
    label = labels.law(law)
    doc = Document(f"Law card: {label}")
    doc.paragraph(
        f"`{label}` in the suite v{board['suite_version']} ({split}) on "
        f"{', '.join(board['aircraft'])}, rungs {', '.join(board['rungs'])}: its scores from "
        "this folder's scoreboard.json (rates with 95 % Wilson intervals; clearance p5: the "
        "5th percentile over the runs of the smallest clearance to an obstacle, m and turn "
        "radii R; flown length over the Dubins-airplane optimum, median / 95th percentile; "
        "time to arrival, median of the arrived runs; effort and load factor, medians), "
        f"then its {WORST} worst cases per aircraft and rung. The test seeds are held out: "
        "never tune a law on them."
    )
    header = [*sb.STATUS_HEADER, *OTHER]
    pooled = [c for c in board["pooled"] if c["law"] == law]
    doc.heading("Pooled over the families")
    doc.table(["aircraft", "rung", *header],
              [[c["aircraft"], c["rung"], *sb.status_cells(c),
                *(sb.rate_cell(c["statuses"][s]) for s in OTHER)] for c in pooled])  # fmt: skip
    doc.table(["aircraft", "rung", *sb.SCORE_HEADER],
              [[c["aircraft"], c["rung"], *sb.score_cells(c)] for c in pooled])  # fmt: skip
    for ac, rung in itertools.product(board["aircraft"], board["rungs"]):
        cells = [c for c in board["cells"]
                 if (c["law"], c["aircraft"], c["rung"]) == (law, ac, rung)]  # fmt: skip
        if not cells:
            continue
        doc.heading(f"{ac}, {rung} rung")
        doc.table(["family", *header],
                  [[c["family"], *sb.status_cells(c),
                    *(sb.rate_cell(c["statuses"][s]) for s in OTHER)] for c in cells])  # fmt: skip
        doc.table(["family", *sb.SCORE_HEADER],
                  [[c["family"], *sb.score_cells(c)] for c in cells])  # fmt: skip
        _worst_section(doc, out, f"{slug(law)}-{slug(ac)}-{rung}", f"{ac}, {rung} rung",
                       runs.get((law, ac, rung), []))  # fmt: skip
    return doc


def write_cards(out: str | Path) -> list[Path]:
    """Write ``DIR/cards/<law>.md`` and ``.html`` for every law of a suite's folder, from
    its ``scoreboard.json`` (:func:`dnfsim.suite.scoreboard.write_scoreboard`) and its runs'
    files; the Markdown files' paths.

    Raises
    ------
    BatchError
        ``out`` is not a suite's folder, or has no scoreboard yet.
    """
    out = Path(out)
    check_suite_folder(out)
    if not (out / "scoreboard.json").is_file():
        raise BatchError(f"{out}: no scoreboard.json (write the scoreboard first)")
    board, suite = read_json(out / "scoreboard.json"), read_json(out / "suite.json")
    folder = out / "cards"
    for old in [*folder.glob("*.md"), *folder.glob("*.html"), *folder.glob("figures/*.png")]:
        old.unlink()
    runs = _runs(out, suite)
    written = []
    for law in board["laws"]:
        doc = card(board, law, runs, out)
        path = folder / f"{slug(law)}.md"
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(doc.markdown(folder) + "\n")
        path.with_suffix(".html").write_text(doc.html())
        written.append(path)
    return written
