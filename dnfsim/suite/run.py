"""``dnfsim suite``: every family x aircraft x law as batches, run at once, then the scoreboard.

Output folder ``DIR``::

    DIR/suite.json                               what was asked, and every batch (written first)
    DIR/batches/<aircraft>/<family>/batch.toml   the family sized for the aircraft, as an
    DIR/batches/<aircraft>/<family>/base.toml    ordinary batch file (and its base scenario)
    DIR/batches/<aircraft>/<family>/+backup/     the same under the safety layer (a law
                                                 named LAW+backup; its base sets
                                                 control.safety = "backup")
    DIR/runs/<aircraft>/<family>/<law>/          that batch's output folder, flown by one law
                                                 (dnfsim.batch.run: batch.json, cases/...)
    DIR/scoreboard.json, .md, .html              the scoreboard (dnfsim.suite.scoreboard) and
    DIR/figures/arrived.png                      its chart of the pooled arrival rates
    DIR/cards/<law>.md, .html, figures/          one card per law (dnfsim.suite.cards)

Every batch's runs go to one pool of local workers, or one Dask cluster
(:func:`dnfsim.batch.run.execute`); rerunning into ``DIR`` skips finished runs, as a batch
does. The law of a batch is given to its runs instead of the scenario's ``control.law``, so
the cases of one family are the same under every law (a pairing by case). A law named
``LAW+backup`` is ``LAW`` flown under the runtime safety layer (docs/safety.md): the same
cases, from a copy of the family's batch whose base scenario sets ``control.safety =
"backup"`` (the generator draws nothing from it), so it pairs with ``LAW`` case by case.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from dnfsim.batch.file import BatchError
from dnfsim.batch.run import Plan, execute, plan_batch
from dnfsim.jsonio import write_json
from dnfsim.models import RUNGS
from dnfsim.suite import families as fam
from dnfsim.suite.cards import write_cards
from dnfsim.suite.scoreboard import write_scoreboard
from fdm_bridge import BridgeError, load_profile
from nav.law import BUILTIN, check_law_name
from nav.safe_law import LAYER

DEFAULT_RUNGS = ("envelope", "jsbsim")
FLOWN_RUNGS = tuple(r for r in RUNGS if r != "kinematic")


@dataclass
class SuiteRun:
    """What :func:`run_suite` did: the batches (``{"family", "aircraft", "law", "dir"}``),
    the families that could not be sized for an aircraft, the runs."""

    out: Path
    batches: list[dict[str, Any]] = field(default_factory=list)
    skipped: list[dict[str, str]] = field(default_factory=list)
    plans: list[Plan] = field(default_factory=list)

    @property
    def errors(self) -> int:
        return sum(c.get("error", 0) for p in self.plans for c in p.summary.counts.values())

    def __str__(self) -> str:
        total = sum(p.summary.total for p in self.plans)
        done = sum(p.summary.skipped for p in self.plans)
        return (
            f"{self.out}: {len(self.batches)} batches, {total} runs ({done} already done); "
            f"{self.errors} errors; {len(self.skipped)} family x aircraft not sized"
        )


def law_spec(law: str) -> str:
    """A LAW argument checked: a built-in name, or ``FILE.py:OBJECT`` with the file's path
    made absolute (the workers may run elsewhere); either with :data:`LAYER` after it."""
    base, layered = split_layer(law)
    check_law_name(base, "LAW", allow_files=True)
    if base in BUILTIN:
        return law
    path, _, obj = base.rpartition(":")
    if not Path(path).is_file():
        raise BatchError(f"LAW: {law}: no such file {path}")
    return f"{Path(path).resolve()}:{obj}" + (LAYER if layered else "")


def split_layer(law: str) -> tuple[str, bool]:
    """``(the law's name, flown under the safety layer)`` of a suite's law name."""
    if law.endswith(LAYER):
        return law[: -len(LAYER)], True
    return law, False


def _rungs(rungs: list[str]) -> list[str]:
    for rung in rungs:
        if rung not in FLOWN_RUNGS:
            raise BatchError(f"--rungs: unknown rung {rung!r} (one of {', '.join(FLOWN_RUNGS)})")
    if len(set(rungs)) != len(rungs) or not rungs:
        raise BatchError(f"--rungs: expected distinct rungs, got {','.join(rungs)}")
    return rungs


def _aircraft(name: str) -> tuple[str, Any]:
    """How the models name an aircraft (a bundled name, or an absolute profile path), and
    its profile."""
    try:
        profile = load_profile(name)
    except BridgeError as err:
        raise BatchError(f"--aircraft: {err}") from None
    is_file = name.endswith(".toml") or "/" in name
    return (str(Path(name).resolve()) if is_file else name), profile


def run_suite(
    laws: list[str],
    out: str | Path,
    *,
    aircraft: list[str] | None = None,
    rungs: list[str] | None = None,
    split: str = "test",
    quick: bool = False,
    workers: int | None = None,
    scheduler: str | None = None,
    logs: bool = False,
    progress: bool = True,
    folder: Path = fam.SUITE_DIR,
) -> SuiteRun:
    """Fly every family of ``folder`` on every aircraft and rung with every law, into
    ``out`` (resumably), and write the scoreboard and the law cards.

    Raises
    ------
    BatchError
        A malformed family file, an unknown law, rung or aircraft, or ``out`` holding the
        results of other cases (a changed family).
    """
    if split not in fam.SPLITS:
        raise BatchError(f"--split: expected one of {', '.join(fam.SPLITS)}, got {split!r}")
    laws = [law_spec(law) for law in laws]
    if len(set(laws)) != len(laws):
        raise BatchError(f"LAW: a law named twice in {' '.join(laws)}")
    rungs = _rungs(list(rungs or DEFAULT_RUNGS))
    out = Path(out).resolve()
    families = [fam.load_family(p) for p in fam.family_paths(folder)]
    if not families:
        raise BatchError(f"{folder}: no family files (*.toml with suite_version)")
    result = SuiteRun(out)
    names = []
    for name in aircraft or ["c172p"]:
        model_name, profile = _aircraft(name)
        names.append(profile.name)
        for family in families:
            try:
                sized = fam.expand(family, profile, model_name, rungs, split, quick)
            except fam.SuiteError as err:
                result.skipped.append({"family": family.name, "aircraft": profile.name,
                                       "reason": str(err)})  # fmt: skip
                continue
            for batch in sized:
                folder = out / "batches" / profile.name / fam.slug(batch.family)
                files = {False: fam.write_batch(batch, folder)}
                if any(split_layer(law)[1] for law in laws):
                    files[True] = fam.write_batch(fam.with_safety(batch), folder / LAYER)
                for law in laws:
                    base_law, layered = split_layer(law)
                    batch_file = files[layered]
                    run_dir = out / "runs" / profile.name / fam.slug(batch.family) / fam.slug(law)
                    result.batches.append(
                        {
                            "family": batch.family,
                            "aircraft": profile.name,
                            "law": law,
                            "seed": batch.seed,
                            "dir": str(run_dir.relative_to(out)),
                            "batch_file": str(batch_file.relative_to(out)),
                        }
                    )
                    result.plans.append(plan_batch(batch_file, run_dir, logs=logs, law=base_law))
    write_json(out / "suite.json", {
        "suite_version": fam.SUITE_VERSION, "laws": laws, "aircraft": names,
        "rungs": rungs, "split": split, "quick": quick, "batches": result.batches,
        "not_sized": result.skipped,
    })  # fmt: skip
    execute(result.plans, workers=workers, scheduler=scheduler, progress=progress,
            desc="suite")  # fmt: skip
    write_scoreboard(out)
    write_cards(out)
    return result
