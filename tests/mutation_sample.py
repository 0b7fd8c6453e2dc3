"""A seeded sample of mutmut's mutants, per module: the names to hand ``make mutate``.

``python tests/mutation_sample.py [--per N] [--seed S] MODULE[:FUNCTION] ...`` reads the
mutants mutmut generated (``mutants/**/*.py.meta``, after any ``mutmut run``) and prints
``N`` names per module (or per function of a module), drawn with
``random.Random(f"{MODULE}[:FUNCTION]#{S}")`` from the sorted names: the same sample on
every machine for the same code. For example (docs/testing.md, the issue-26 sample)::

    make mutate MUTANTS="$(python tests/mutation_sample.py --per 12 --seed 26 \\
        dnfsim/models/reduced.py nav/navfun.py:hessian)"
"""

from __future__ import annotations

import argparse
import random
import sys
from pathlib import Path

import orjson


def names_of(module: str, root: Path = Path("mutants")) -> list[str]:
    """Every mutant name of ``module`` (``path/to/file.py``), sorted."""
    meta = root / f"{module}.meta"
    if not meta.exists():
        raise SystemExit(f"mutation_sample: {meta}: no mutants (run mutmut first)")
    return sorted(orjson.loads(meta.read_bytes())["exit_code_by_key"])


def sample(spec: str, per: int, seed: int, root: Path = Path("mutants")) -> list[str]:
    """``per`` names of ``MODULE[:FUNCTION]`` (all of them when it has fewer)."""
    module, _, function = spec.partition(":")
    names = names_of(module, root)
    # a method's mutants are named ...ǁCLASSǁFUNCTION__mutmut_N, a function's x_FUNCTION__...
    if function:
        ends = ("ǁ" + function, "." + function, ".x_" + function)
        names = [n for n in names if n.split("__mutmut_")[0].endswith(ends)]
    return sorted(random.Random(f"{spec}#{seed}").sample(names, min(per, len(names))))


def main(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("modules", nargs="+", metavar="MODULE[:FUNCTION]")
    parser.add_argument("--per", type=int, default=12, help="mutants per module (12)")
    parser.add_argument("--seed", type=int, default=26)
    args = parser.parse_args(argv)
    print(" ".join(n for spec in args.modules for n in sample(spec, args.per, args.seed)))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
