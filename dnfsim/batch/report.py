"""Batch results: ``results.csv`` / ``.parquet``, ``report.md`` and figures, from ``DIR`` alone.

Rows come from ``DIR/batch.json`` (case order) and each run's ``result.json``; one row per
case x model, columns ``case, model, status, error, scenario`` then the sweep parameters
then every summary metric flattened (``min_clearance.boundary``,
``final_attitude_error_deg.0``). A JSBSim run's row holds its ``jsbsim`` section plus its
``comparison`` section prefixed ``cmp_``. Wall-clock times are never written, so the same
batch gives the same file byte for byte wherever it ran.
"""

from __future__ import annotations

import csv
import math
from collections import Counter
from pathlib import Path
from typing import Any

import numpy as np

from dnfsim.batch.file import BatchError
from dnfsim.jsonio import read_json

TIMING_KEYS = frozenset({"elapsed_s", "wall_time", "wall_time_s", "real_time_factor"})
ARRIVED = ("arrived", "captured")
SEVERITY = {"collision": 0, "diverged": 0, "ground": 0, "lost": 0, "timeout": 1}
GALLERY_SIZE = 6

Row = dict[str, Any]


# --- rows ---------------------------------------------------------------------------------


def outcome(summary: dict[str, Any]) -> str:
    """The status of a run: its ``jsbsim`` section's for a JSBSim run."""
    return str(summary["jsbsim"]["status"] if "jsbsim" in summary else summary["status"])


def flatten(obj: Any, prefix: str = "") -> dict[str, Any]:
    """Nested dicts and lists as ``{"a.b.0": value}``; timing keys are left out."""
    if isinstance(obj, dict):
        items = [(k, v) for k, v in obj.items() if k not in TIMING_KEYS]
    elif isinstance(obj, list):
        items = list(enumerate(obj))
    else:
        return {prefix: obj}
    flat: dict[str, Any] = {}
    for key, value in items:
        flat |= flatten(value, f"{prefix}.{key}" if prefix else str(key))
    return flat


def row_metrics(summary: dict[str, Any]) -> dict[str, Any]:
    """The flattened metrics of one run's summary."""
    if "jsbsim" in summary:
        comparison = flatten(summary.get("comparison", {}))
        return flatten(summary["jsbsim"]) | {f"cmp_{k}": v for k, v in comparison.items()}
    return flatten(summary)


def load_rows(out: str | Path) -> tuple[dict[str, Any], list[Row]]:
    """``(manifest, rows)`` of the finished runs, in case x model order."""
    out = Path(out)
    manifest_path = out / "batch.json"
    if not manifest_path.exists():
        raise BatchError(f"{out}: not a batch output folder (no batch.json)")
    manifest = read_json(manifest_path)
    rows = []
    for case in manifest["cases"]:
        for model in manifest["models"]:
            path = out / "cases" / case["id"] / model.replace(":", "-") / "result.json"
            if not path.exists():
                continue
            result = read_json(path)
            row: Row = {"case": case["id"], "model": model, "status": result["status"],
                        "error": result.get("error"), "scenario": case["scenario"]}  # fmt: skip
            row |= case["params"]
            metrics = row_metrics(result["summary"]) if result.get("summary") else {}
            rows.append(row | {k: v for k, v in metrics.items() if k not in row})
    return manifest, rows


def columns(rows: list[Row]) -> list[str]:
    """Union of the rows' keys; a new key goes right after its predecessor in its row."""
    cols: list[str] = []
    seen: set[str] = set()
    for row in rows:
        after = -1
        for key in row:
            if key in seen:
                after = cols.index(key)
                continue
            after += 1
            cols.insert(after, key)
            seen.add(key)
    return cols


def outcome_counts(out: str | Path) -> dict[str, dict[str, int]]:
    """``{model: {status: count}}`` over the finished runs of ``DIR``."""
    manifest, rows = load_rows(out)
    counts = {m: Counter(r["status"] for r in rows if r["model"] == m) for m in manifest["models"]}
    return {m: dict(sorted(c.items())) for m, c in counts.items()}


def _cell(value: Any) -> Any:
    return "" if value is None else value


def write_results(out: str | Path) -> tuple[Path, Path | None]:
    """Write ``DIR/results.csv`` and, if pyarrow imports, ``DIR/results.parquet``."""
    out = Path(out)
    _, rows = load_rows(out)
    cols = columns(rows)
    csv_path = out / "results.csv"
    tmp = csv_path.with_name("results.csv.tmp")
    with tmp.open("w", newline="") as f:
        writer = csv.writer(f, lineterminator="\n")
        writer.writerow(cols)
        writer.writerows([_cell(row.get(c)) for c in cols] for row in rows)
    tmp.replace(csv_path)
    try:
        import pyarrow as pa
        import pyarrow.parquet as pq
    except ImportError:
        return csv_path, None
    arrays = {}
    for c in cols:
        values = [row.get(c) for row in rows]
        try:
            arrays[c] = pa.array(values)
        except (pa.ArrowInvalid, pa.ArrowTypeError):
            arrays[c] = pa.array([None if v is None else str(v) for v in values])
    parquet_path = out / "results.parquet"
    pq.write_table(pa.table(arrays), parquet_path)
    return csv_path, parquet_path


# --- report -------------------------------------------------------------------------------


def min_clearance(row: Row) -> float:
    """Smallest of the row's ``min_clearance.*`` values (``nan`` if none)."""
    values = [v for k, v in row.items() if k.startswith("min_clearance.") and v is not None]
    return float(min(values)) if values else math.nan


def _table(header: list[str], body: list[list[Any]]) -> list[str]:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(str(c) for c in line) + " |" for line in body]
    return lines + [""]


def _count_table(rows: list[Row], keys: list[str], statuses: list[str]) -> list[str]:
    groups: dict[tuple, Counter] = {}
    for row in rows:
        groups.setdefault(tuple(row.get(k) for k in keys), Counter())[row["status"]] += 1
    body = [[*group, *(c[s] for s in statuses), sum(c.values())] for group, c in groups.items()]
    return _table([*keys, *statuses, "total"], body)


def _statuses(rows: list[Row]) -> list[str]:
    present = {r["status"] for r in rows}
    order = ["arrived", "captured", "timeout", "collision", "diverged"]
    return (
        [s for s in order if s in present]
        + sorted(present - {*order, "error"})
        + (["error"] if "error" in present else [])
    )


def worst_rows(rows: list[Row], n: int = GALLERY_SIZE) -> list[Row]:
    """The ``n`` worst kinematic runs: collisions first, then timeouts, by min clearance."""
    kin = [r for r in rows if r["model"] == "kinematic" and r["status"] != "error"]

    def key(row: Row) -> tuple[int, float]:
        clearance = min_clearance(row)
        return SEVERITY.get(row["status"], 2), math.inf if math.isnan(clearance) else clearance

    return sorted(kin, key=key)[:n]


def build_report(out: str | Path) -> Path:
    """Regenerate ``results.csv`` (+ parquet), ``report.md`` and ``figures/`` from ``DIR``.

    Returns
    -------
    The path of ``report.md``.
    """
    out = Path(out)
    write_results(out)
    manifest, rows = load_rows(out)
    figures = draw_figures(out, manifest, rows)
    statuses = _statuses(rows)
    sweep = list(manifest["sweep"])
    total = len(manifest["cases"]) * len(manifest["models"])
    lines = [
        f"# Batch {manifest['name']}",
        "",
        manifest.get("description", ""),
        "",
        f"Batch file `{manifest['batch_file']}`, seed {manifest['seed']}, "
        f"models {', '.join(manifest['models'])}; {len(manifest['cases'])} cases, "
        f"{len(rows)} of {total} runs finished. Results: `results.csv`.",
        "",
        "## Outcomes per model",
        "",
        *_count_table(rows, ["model"], statuses),
    ]
    for key in sweep:
        lines += [f"## Outcomes per model and {key}", "", *_count_table(rows, ["model", key],
                                                                         statuses)]  # fmt: skip
    if len(sweep) > 1:
        lines += ["## Outcomes per parameter set", "", *_count_table(rows, ["model", *sweep],
                                                                     statuses)]  # fmt: skip
    worst = worst_rows(rows)
    if worst:
        body = [[r["case"], r["status"], f"{min_clearance(r):.3g}", f"{float(r['t_end']):.4g}"]
                for r in worst]  # fmt: skip
        lines += ["## Worst kinematic cases", "",
                  *_table(["case", "status", "min clearance", "t_end"], body)]  # fmt: skip
    errors = [r for r in rows if r["status"] == "error"]
    if errors:
        lines += [
            "## Errors",
            "",
            *_table(
                ["case", "model", "error"], [[r["case"], r["model"], r["error"]] for r in errors]
            ),
        ]
    lines += ["## Figures", ""]
    lines += [f"![{p.stem}](figures/{p.name})" for p in figures] or ["(no figures)"]
    if any(r["model"] != "kinematic" for r in rows):
        lines += ["", "The gallery shows kinematic trajectories (re-simulated from each case's "
                  "scenario.toml); flown trajectories are in each run's run.mcap."]  # fmt: skip
    path = out / "report.md"
    path.write_text("\n".join(lines) + "\n")
    return path


# --- figures ------------------------------------------------------------------------------


def _finite(values: list[Any]) -> np.ndarray:
    arr = np.array([v for v in values if isinstance(v, int | float)], dtype=float)
    return arr[np.isfinite(arr)]


def draw_figures(out: Path, manifest: dict[str, Any], rows: list[Row]) -> list[Path]:
    """Draw every figure into ``DIR/figures`` (matplotlib, Agg); returns their paths."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    folder = out / "figures"
    folder.mkdir(exist_ok=True)
    paths: list[Path] = []
    for figure, name in [
        *((_outcome_rates(plt, rows, manifest["models"], key), f"outcomes_vs_{key}")
          for key in manifest["sweep"]),
        (_distributions(plt, rows, manifest["models"]), "distributions"),
        *((_kinematic_vs(plt, rows, model), f"kinematic_vs_{model.replace(':', '-')}")
          for model in manifest["models"] if model != "kinematic"
          and "kinematic" in manifest["models"]),
        (_gallery(plt, out, worst_rows(rows)), "worst_cases"),
    ]:  # fmt: skip
        if figure is None:
            continue
        path = folder / f"{name}.png"
        figure.savefig(path, dpi=90)
        plt.close(figure)
        paths.append(path)
    return paths


def _outcome_rates(plt: Any, rows: list[Row], models: list[str], key: str) -> Any:
    """Stacked outcome fractions per value of one swept parameter, one panel per model."""
    statuses = _statuses(rows)
    values = list(dict.fromkeys(r[key] for r in rows))
    if not rows:
        return None
    fig, axes = plt.subplots(1, len(models), figsize=(4 + 2.5 * len(models), 3.5), squeeze=False)
    for ax, model in zip(axes[0], models, strict=True):
        mine = [r for r in rows if r["model"] == model]
        bottom = np.zeros(len(values))
        for status in statuses:
            frac = np.array([
                np.mean([r["status"] == status for r in mine if r[key] == v] or [0.0])
                for v in values
            ])  # fmt: skip
            ax.bar([str(v) for v in values], frac, bottom=bottom, label=status)
            bottom += frac
        ax.set(title=model, xlabel=key, ylabel="fraction of cases", ylim=(0, 1))
    axes[0, -1].legend(fontsize="small", loc="upper left", bbox_to_anchor=(1.0, 1.0))
    fig.tight_layout()
    return fig


def _distributions(plt: Any, rows: list[Row], models: list[str]) -> Any:
    """Histograms of min clearance, arrival time and the deviation (cross-track), per model."""
    deviation = next((c for c in columns(rows) if "deviation" in c or "cross_track_max" in c
                      and not c.endswith("_m")), None)  # fmt: skip
    panels = [
        ("min clearance (units)", lambda r: min_clearance(r)),
        ("arrival time (s)", _arrival_time),
    ]
    if deviation:
        panels.append((deviation, lambda r: r.get(deviation)))
    fig, axes = plt.subplots(1, len(panels), figsize=(4 * len(panels), 3.2), squeeze=False)
    for ax, (label, get) in zip(axes[0], panels, strict=True):
        for model in models:
            data = _finite([get(r) for r in rows if r["model"] == model])
            if data.size:
                ax.hist(data, bins=30, alpha=0.6, label=f"{model} ({data.size})")
        ax.set(xlabel=label, ylabel="runs")
        if ax.has_data():
            ax.legend(fontsize="small")
        else:
            ax.text(0.5, 0.5, "no data", ha="center", transform=ax.transAxes)
    fig.tight_layout()
    return fig


def _arrival_time(row: Row) -> float:
    return float(row["t_end"]) if row["status"] in ARRIVED else math.nan


def _kinematic_vs(plt: Any, rows: list[Row], model: str) -> Any:
    """Kinematic vs flown arrival time (and min clearance) for the cases both finished."""
    kin = {r["case"]: r for r in rows if r["model"] == "kinematic"}
    pairs = [(kin[r["case"]], r) for r in rows if r["model"] == model and r["case"] in kin]
    if not pairs:
        return None
    fig, axes = plt.subplots(1, 2, figsize=(9, 4))
    for ax, (label, get) in zip(
        axes,
        [("arrival time (s)", _arrival_time), ("min clearance (units)", min_clearance)],
        strict=True,
    ):
        for status in sorted({flown["status"] for _, flown in pairs}):
            xy = np.array([(get(k), get(f)) for k, f in pairs if f["status"] == status],
                          dtype=float)  # fmt: skip
            ax.scatter(xy[:, 0], xy[:, 1], s=14, label=status)
        ax.axline((0, 0), slope=1, color="grey", lw=0.8)
        ax.set(xlabel=f"kinematic {label}", ylabel=f"{model} {label}")
    axes[1].legend(fontsize="small", title=f"{model} status")
    fig.tight_layout()
    return fig


def _gallery(plt: Any, out: Path, worst: list[Row]) -> Any:
    """Top views (east vs north) of the worst kinematic cases, re-simulated from their files."""
    if not worst:
        return None
    import nav

    cols = min(3, len(worst))
    n_rows = math.ceil(len(worst) / cols)
    fig, axes = plt.subplots(n_rows, cols, figsize=(4 * cols, 4 * n_rows), squeeze=False)
    for ax in axes.flat[len(worst) :]:
        ax.set_axis_off()
    for ax, row in zip(axes.flat, worst, strict=False):
        scenario = nav.load_scenario(out / "cases" / row["case"] / "scenario.toml")
        result = nav.simulate(scenario)
        ws = scenario.workspace
        ax.add_patch(plt.Circle((0, 0), ws.radius, fill=False, color="k", lw=0.8))
        for ob in ws.obstacles:
            ax.add_patch(plt.Circle(ob.center_ned[1::-1], ob.radius, color="tab:grey", alpha=0.5))
        ax.plot(result.state[:, 1], result.state[:, 0], lw=1.0)
        ax.plot(*scenario.start_ned[1::-1], "go", ms=4)
        ax.plot(*scenario.target_ned[1::-1], "r*", ms=8)
        ax.set(
            title=f"{row['case']}: {row['status']}",
            xlabel="east",
            ylabel="north",
            aspect="equal",
            xlim=(-ws.radius, ws.radius),
            ylim=(-ws.radius, ws.radius),
        )
        ax.title.set_fontsize("small")
    fig.tight_layout()
    return fig
