"""Running a batch: cases x models on local worker processes or on a Dask cluster.

Output folder ``DIR``::

    DIR/batch.json                        the expanded case list (written first)
    DIR/cases/<case>/scenario.toml        the case's scenario (sweep point applied)
    DIR/cases/<case>/<model>/summary.json run_case outputs (and run.mcap unless no logs)
    DIR/cases/<case>/<model>/result.json  status, error, summary: written atomically by the
                                          parent as each run finishes (the results index)
    DIR/results.csv, results.parquet, report.md, figures/   (:mod:`dnfsim.batch.report`)

A run is finished when its ``result.json`` exists; rerunning into the same ``DIR`` skips
finished runs, errors included unless ``retry_errors``. Each worker receives the scenario
file's text and parses it itself, so a case runs exactly what its ``scenario.toml`` holds
and its result does not depend on where it ran. ``<model>`` is the model name with ``:``
replaced by ``-`` (``jsbsim-c172p``).
"""

from __future__ import annotations

import hashlib
import multiprocessing
import os
import re
import signal
import time
import tomllib
import traceback
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import tomli_w
from tqdm import tqdm

import nav
from dnfsim.batch import generator
from dnfsim.batch import report as batch_report
from dnfsim.batch.file import BatchError, BatchSpec, Scalar, load_batch, overrides
from dnfsim.jsonio import read_json, write_json
from dnfsim.runner import run_case
from fdm_bridge import load_profile

MANIFEST = "batch.json"
RESULT = "result.json"
SCENARIO = "scenario.toml"
WORKER_PID = ".worker-pid"  # in a run's folder while a worker runs it


@dataclass(frozen=True)
class Case:
    """One scenario at one sweep point; ``error`` is set when its scenario is invalid."""

    id: str
    scenario_index: int
    scenario: str
    params: dict[str, Scalar]
    text: str
    error: str | None = None


@dataclass(frozen=True)
class Task:
    """One model on one case, as shipped to a worker (plain data, picklable)."""

    case: str
    model: str
    scenario_text: str
    scenario_path: str
    out: str
    logs: bool


@dataclass
class BatchSummary:
    """What :func:`run_batch` did: run counts and the outcome counts of the whole folder."""

    out_dir: Path
    total: int
    skipped: int
    ran: int = 0
    failed: int = 0
    counts: dict[str, dict[str, int]] = field(default_factory=dict)

    def __str__(self) -> str:
        outcomes = "; ".join(
            f"{model}: " + ", ".join(f"{n} {status}" for status, n in sorted(c.items()))
            for model, c in self.counts.items()
        )
        return (
            f"{self.out_dir}: {self.total} runs ({self.skipped} already done, {self.ran} run "
            f"now, {self.failed} of them errors). {outcomes}"
        )


def model_dir(model: str) -> str:
    """Folder name of a model's outputs inside a case folder."""
    return model.replace(":", "-")


# --- cases ------------------------------------------------------------------------------


def _slug(value: Any) -> str:
    return re.sub(r"[^A-Za-z0-9.+-]+", "_", str(value)).strip("_")


def case_ids(spec: BatchSpec, names: Sequence[str]) -> list[str]:
    """Stable readable ids: ``<scenario index>[-<file stem>][-<key><value>...]``.

    e.g. ``0007-k4-bank_coordinated``; ``names`` are the scenario file stems (empty strings
    for generated scenarios). Sweep keys with a single value are left out.
    """
    short = [key.split(".", 1)[1] for key in spec.sweep]
    labels = [
        None if len(values) == 1 else name if short.count(name) == 1 else key.replace(".", "_")
        for name, (key, values) in zip(short, spec.sweep.items(), strict=True)
    ]
    width = max(4, len(str(len(names) - 1)))
    ids = []
    for i, name in enumerate(names):
        for point in spec.sweep_points():
            parts = [f"{i:0{width}d}", _slug(name)]
            parts += [
                f"{label}{'_' if isinstance(v, str) else ''}{_slug(v)}"
                for label, v in zip(labels, point.values(), strict=True)
                if label is not None
            ]
            ids.append("-".join(p for p in parts if p))
    return ids


def prepare_cases(spec: BatchSpec) -> list[Case]:
    """Expand scenarios x sweep points (generating or loading the scenarios)."""
    points = spec.sweep_points()
    if spec.generator is not None:
        scenarios = generator.generate(spec.generator, spec.seed, spec.name, str(spec.path))
        bases = [(s, "", "", None) for s in scenarios]
    else:
        bases = [_load(path) for path in spec.scenario_files]
    ids = iter(case_ids(spec, [stem for _, stem, _, _ in bases]))
    cases = []
    for index, (base, stem, text, error) in enumerate(bases):
        for point in points:
            case_id = next(ids)
            if base is None:
                cases.append(Case(case_id, index, stem, point, text, error))
                continue
            try:
                scenario = base.with_overrides(**overrides(point))
            except nav.InputError as err:
                cases.append(Case(case_id, index, base.name, point, base.text, str(err)))
                continue
            text = tomli_w.dumps(scenario.to_dict())
            cases.append(Case(case_id, index, scenario.name, point, text))
    return cases


def _load(path: Path) -> tuple[nav.Scenario | None, str, str, str | None]:
    """``(scenario, stem, text, error)``: scenario ``None`` with the error if it does not load."""
    try:
        return nav.load_scenario(path), path.stem, "", None
    except nav.InputError as err:
        try:
            text = path.read_text()
        except OSError:
            text = ""
        return None, path.stem, text, str(err)


def _fingerprint(spec: BatchSpec, cases: Sequence[Case]) -> str:
    """What the results depend on: models, aircraft profile texts, every case's scenario."""
    digest = hashlib.sha256(repr(spec.models).encode())
    for model in spec.models:
        if model.startswith("jsbsim:"):  # an edited profile invalidates the results
            digest.update(load_profile(model.removeprefix("jsbsim:")).source.read_bytes())
    for case in cases:
        digest.update(f"\0{case.id}\0{case.text}".encode())
    return digest.hexdigest()


def write_manifest(spec: BatchSpec, cases: Sequence[Case], out: Path) -> None:
    """Write ``DIR/batch.json`` and every case's ``scenario.toml``.

    Raises
    ------
    BatchError
        If ``out`` already holds a different batch.
    """
    fingerprint = _fingerprint(spec, cases)
    manifest_path = out / MANIFEST
    if manifest_path.exists():
        old = _read_bookkeeping(manifest_path)
        if old.get("fingerprint") != fingerprint:
            raise BatchError(
                f"{out}: holds results of another batch ({old.get('batch_file')}); "
                f"use a new --out folder"
            )
    for case in cases:
        path = out / "cases" / case.id / SCENARIO
        path.parent.mkdir(parents=True, exist_ok=True)
        if not path.exists() or path.read_text() != case.text:
            tmp = path.with_name(SCENARIO + ".tmp")
            tmp.write_text(case.text)
            tmp.replace(path)
    write_json(
        manifest_path,
        {
            "format": 1,
            "name": spec.name,
            "description": spec.description,
            "batch_file": str(spec.path),
            "seed": spec.seed,
            "models": list(spec.models),
            "sweep": {key: list(values) for key, values in spec.sweep.items()},
            "fingerprint": fingerprint,
            "cases": [
                {"id": c.id, "scenario_index": c.scenario_index, "scenario": c.scenario,
                 "params": c.params}
                for c in cases
            ],
        },
    )  # fmt: skip


# --- the worker side ----------------------------------------------------------------------


def _init_worker() -> None:
    """Workers leave Ctrl-C to the parent, which stops the batch and keeps finished runs."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _error(message: str, trace: str | None = None) -> dict[str, Any]:
    return {"status": "error", "error": message, "traceback": trace, "summary": None}


def run_task(task: Task) -> dict[str, Any]:
    """Run one task; exceptions become an ``error`` record (never raised).

    Returns
    -------
    ``{"status", "error", "traceback", "summary", "elapsed_s"}``; ``status`` is the
    outcome of the run (e.g. ``arrived``) or ``error``.
    """
    start = time.perf_counter()
    out = Path(task.out)
    out.mkdir(parents=True, exist_ok=True)
    marker = out / WORKER_PID
    marker.write_text(str(os.getpid()))
    try:
        data = tomllib.loads(task.scenario_text)
        scenario = nav.scenario_from_dict(data, task.scenario_path, task.scenario_text)
        summary = run_case(scenario, task.model, out, log=task.logs, force=True)
        record = {"status": batch_report.outcome(summary), "error": None, "traceback": None,
                  "summary": summary}  # fmt: skip
    except nav.InputError as err:
        record = _error(str(err))
    except Exception as err:
        record = _error(f"{type(err).__name__}: {err}", traceback.format_exc())
    marker.unlink(missing_ok=True)
    record["elapsed_s"] = time.perf_counter() - start
    return record


# --- executors ----------------------------------------------------------------------------

Record = Callable[[Task, dict[str, Any]], None]


def _run_local(tasks: list[Task], workers: int, record: Record) -> None:
    """Run on a warm pool of forkserver workers, rebuilding it when a worker dies.

    When the pool breaks, the runs that had started (their worker-pid marker exists) on a
    worker that did not exit by the pool's own SIGTERM are the culprits and become errors;
    the other unfinished runs are resubmitted.
    """
    ctx = multiprocessing.get_context("forkserver")
    ctx.set_forkserver_preload(["dnfsim.batch.run"])
    todo = tasks
    while todo:
        pool = ProcessPoolExecutor(workers, mp_context=ctx, initializer=_init_worker)
        futures = {pool.submit(run_task, task): task for task in todo}
        procs = {p.pid: p for p in multiprocessing.active_children()}
        broken: list[Task] = []
        try:
            for future in as_completed(futures):
                try:
                    result = future.result()
                except BrokenProcessPool:
                    broken.append(futures[future])
                    continue
                record(futures[future], result)
        except KeyboardInterrupt:
            pool.shutdown(wait=False, cancel_futures=True)
            for proc in procs.values():
                proc.terminate()
            raise
        pool.shutdown(wait=True)
        todo = _after_break(broken, procs, record)


def _after_break(broken: list[Task], procs: dict[int | None, Any], record: Record) -> list[Task]:
    """Record the culprits of a broken pool as errors; return the runs to resubmit."""
    started: dict[Task, int] = {}
    for task in broken:
        try:
            started[task] = int((Path(task.out) / WORKER_PID).read_text())
        except (OSError, ValueError):
            continue
    codes = {t: procs[pid].exitcode if pid in procs else None for t, pid in started.items()}
    culprits = [t for t, code in codes.items() if code != -signal.SIGTERM] or list(started)
    if broken and not culprits:
        culprits = broken  # no run had started: the pool cannot start workers
    for task in culprits:
        (Path(task.out) / WORKER_PID).unlink(missing_ok=True)
        reason = _exit(codes.get(task))
        record(task, _error(f"worker process died while running this case ({reason})"))
    return [t for t in broken if t not in culprits]


def _exit(code: int | None) -> str:
    if code is None:
        return "exit status unknown"
    if code < 0:
        return f"killed by {signal.Signals(-code).name}"
    return f"exit code {code}"


def _run_dask(tasks: list[Task], scheduler: str, record: Record) -> None:
    """Run on an existing ``dask.distributed`` cluster; a lost run is an ``error``."""
    try:
        from dask.distributed import Client
        from dask.distributed import as_completed as dask_completed
    except ImportError:
        raise BatchError("--scheduler needs dask.distributed (pip install dnfsim[dask])") from None
    try:
        client = Client(scheduler, timeout=10)
    except (OSError, TimeoutError, ValueError) as err:
        raise BatchError(f"--scheduler {scheduler}: cannot connect: {err}") from None
    with client:
        futures = client.map(run_task, tasks, pure=False, retries=0)
        by_key = {f.key: t for f, t in zip(futures, tasks, strict=True)}
        try:
            for future in dask_completed(futures):
                try:
                    result = future.result()
                except Exception as err:
                    result = _error(f"dask: {type(err).__name__}: {err}")
                record(by_key[future.key], result)
        except KeyboardInterrupt:
            client.cancel(futures)
            raise


# --- the batch ----------------------------------------------------------------------------


def run_batch(
    batch_path: str | Path,
    out_dir: str | Path,
    *,
    workers: int | None = None,
    scheduler: str | None = None,
    logs: bool = True,
    progress: bool = True,
    retry_errors: bool = False,
    report: bool = True,
) -> BatchSummary:
    """Run every case x model of a batch file into ``out_dir`` (resumably).

    Parameters
    ----------
    batch_path : the batch TOML file.
    out_dir : output folder (created); rerunning into it skips finished runs.
    workers : local worker processes (default: all cores); ignored with ``scheduler``.
    scheduler : ``"tcp://HOST:PORT"`` of a Dask scheduler; ``DIR`` must be at the same path
        on the workers (shared filesystem) for their ``summary.json`` / ``run.mcap``.
    logs : write each run's ``run.mcap``.
    progress : show a progress bar (done / failed / ETA) on stderr.
    retry_errors : rerun runs whose recorded status is ``error``.
    report : write ``results.csv`` and the report at the end (:func:`build_report`).

    Returns
    -------
    BatchSummary

    Raises
    ------
    BatchError
        Malformed batch file, or ``out_dir`` holds another batch.
    KeyboardInterrupt
        On Ctrl-C, after cancelling pending runs; finished runs are kept (exit with 130).
    """
    spec = load_batch(batch_path)
    out = Path(out_dir).resolve()
    cases = prepare_cases(spec)
    out.mkdir(parents=True, exist_ok=True)
    write_manifest(spec, cases, out)
    summary = BatchSummary(out, total=len(cases) * len(spec.models), skipped=0)
    bar = tqdm(total=summary.total, desc=spec.name, unit="run", disable=not progress,
               dynamic_ncols=True)  # fmt: skip

    def record(task: Task, result: dict[str, Any]) -> None:
        write_json(Path(task.out) / RESULT, {"case": task.case, "model": task.model} | result)
        summary.ran += 1
        summary.failed += result["status"] == "error"
        bar.set_postfix(failed=summary.failed, refresh=False)
        bar.update()

    tasks = []
    for case in cases:
        case_dir = out / "cases" / case.id
        for model in spec.models:
            task = Task(case.id, model, case.text, str(case_dir / SCENARIO),
                        str(case_dir / model_dir(model)), logs)  # fmt: skip
            if _finished(Path(task.out) / RESULT, retry_errors):
                summary.skipped += 1
                continue
            (Path(task.out) / WORKER_PID).unlink(missing_ok=True)
            if case.error is not None:
                Path(task.out).mkdir(parents=True, exist_ok=True)
                record(task, _error(case.error))
            else:
                tasks.append(task)
    bar.update(summary.skipped)
    try:
        if not tasks:
            pass
        elif scheduler:
            _run_dask(tasks, scheduler, record)
        else:
            _run_local(tasks, workers or os.cpu_count() or 1, record)
    finally:
        bar.close()
    summary.counts = batch_report.outcome_counts(out)
    if report:
        batch_report.build_report(out)
    return summary


def _finished(result_path: Path, retry_errors: bool) -> bool:
    if not result_path.exists():
        return False
    return not (retry_errors and _read_bookkeeping(result_path).get("status") == "error")


def _read_bookkeeping(path: Path) -> dict[str, Any]:
    """A batch's own JSON file (manifest, per-run result); a damaged one is a BatchError."""
    try:
        data = read_json(path)
    except (OSError, ValueError) as err:
        raise BatchError(f"{path}: unreadable batch record ({err}); delete it to rerun") from None
    if not isinstance(data, dict):
        raise BatchError(f"{path}: unreadable batch record (not a JSON object)")
    return data
