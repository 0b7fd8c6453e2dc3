"""The output folder of one run: dnfsim replaces its own earlier outputs as a whole and
never touches anything else.

A run writes ``DIR/.dnfsim-outputs.json``, the list of the files it wrote. The next run
into ``DIR`` deletes exactly those files first (so a ``dnfsim kinematic`` into the folder
of an earlier ``dnfsim run`` leaves no stale ``compare_*.png``), then writes its own. A
folder holding any other file is refused (one line naming it) unless ``force``; even then
only dnfsim's files are removed. A folder written before the list existed is recognised by
its file names (:data:`KNOWN`).
"""

from __future__ import annotations

import fnmatch
from collections.abc import Iterable
from pathlib import Path

import orjson

from nav import InputError

MANIFEST = ".dnfsim-outputs.json"
KNOWN = ("summary.json", "summary.json.tmp", "track.json", "run.mcap", "*.png", "*.svg", "*.pdf")
"""Names dnfsim writes into a run folder (for folders without the list)."""


class OutputError(InputError):
    """An output folder dnfsim may not write into."""


def _ours(names: Iterable[str]) -> set[str]:
    return {n for n in names if any(fnmatch.fnmatch(n, p) for p in KNOWN)}


def prepare(out: Path, force: bool = False) -> None:
    """Make ``out`` ready for a new run: create it, or delete the outputs of the run that
    wrote it last.

    Raises
    ------
    OutputError
        ``out`` is a file, or holds files dnfsim did not write (unless ``force``).
    """
    if out.exists() and not out.is_dir():
        raise OutputError(f"{out}: --out is a file, not a folder")
    out.mkdir(parents=True, exist_ok=True)
    manifest = out / MANIFEST
    present = {p.name for p in out.iterdir() if p.is_file()} - {MANIFEST}
    folders = sorted(p.name for p in out.iterdir() if p.is_dir())
    if manifest.exists():
        try:
            ours = set(orjson.loads(manifest.read_bytes())) & present
        except (orjson.JSONDecodeError, TypeError):
            ours = _ours(present)
    else:
        ours = _ours(present)
    foreign = sorted(present - ours) + [f"{name}/" for name in folders]
    if foreign and not force:
        more = f" and {len(foreign) - 3} more" if len(foreign) > 3 else ""
        raise OutputError(
            f"{out}: holds files dnfsim did not write ({', '.join(foreign[:3])}{more}): "
            "choose another --out, or --force to write beside them"
        )
    for name in ours:
        (out / name).unlink(missing_ok=True)
    manifest.unlink(missing_ok=True)


def record(out: Path, written: Iterable[Path]) -> None:
    """Write the list of the files this run wrote into ``out``."""
    folder = out.resolve()
    names = sorted({Path(p).name for p in written if Path(p).resolve().parent == folder})
    (out / MANIFEST).write_bytes(orjson.dumps(names))
