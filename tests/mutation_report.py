"""Kill rate per module of the last ``mutmut run`` (``make mutate``), from mutants/*.meta.

A mutant is *killed* when a test failed (or timed out) with it, *survived* when the tests
passed, *no tests* when no selected test reaches the mutated function; rates are killed
over checked (killed + survived + no tests). Unchecked mutants (a run on a subset) are
counted apart. Prints one line per module and the survivors' names.
"""

from __future__ import annotations

import sys
from collections import Counter
from pathlib import Path

import orjson

KILLED = {1, 3, 36, -24, 24, 152, 255}  # a failing test, or a timeout (mutmut's codes)
SURVIVED = {0}
NO_TESTS = {5, 33}


def module_counts(meta: Path) -> tuple[Counter, list[str]]:
    """``Counter`` of killed / survived / no tests / unchecked, and the survivors' names."""
    codes = orjson.loads(meta.read_bytes())["exit_code_by_key"]
    counts: Counter = Counter()
    survivors = []
    for name, code in codes.items():
        if code in KILLED:
            counts["killed"] += 1
        elif code in SURVIVED:
            counts["survived"] += 1
            survivors.append(name)
        elif code in NO_TESTS:
            counts["no tests"] += 1
            survivors.append(name)
        elif code is None:
            counts["unchecked"] += 1
        else:
            counts["other"] += 1
    return counts, survivors


def main(root: Path = Path("mutants")) -> int:
    metas = sorted(root.glob("**/*.py.meta"))
    if not metas:
        print(f"mutation_report: no mutmut results under {root}/", file=sys.stderr)
        return 2
    survivors: list[str] = []
    print(f"{'module':36s} {'killed':>7s} {'survived':>8s} {'no tests':>8s} "
          f"{'unchecked':>9s} {'kill rate':>9s}")  # fmt: skip
    for meta in metas:
        counts, names = module_counts(meta)
        if not sum(counts.values()):
            continue
        checked = counts["killed"] + counts["survived"] + counts["no tests"]
        rate = f"{counts['killed'] / checked:.1%}" if checked else "-"
        module = str(meta.relative_to(root))[: -len(".meta")]
        print(f"{module:36s} {counts['killed']:7d} {counts['survived']:8d} "
              f"{counts['no tests']:8d} {counts['unchecked']:9d} {rate:>9s}")  # fmt: skip
        survivors += names
    print(f"\n{len(survivors)} survivors (mutmut show NAME for the diff):")
    for name in survivors:
        print(f"  {name}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
