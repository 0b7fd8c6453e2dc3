"""Ctrl-C at random moments of many real ``dnfsim run``s, to find the races a test run cannot.

``tests/dnfsim/test_ctrl_c.py`` interrupts 21 runs at seeded moments; a race that fails one
run in a hundred at some moment passes it most of the time. This script (``make stress``;
not collected by pytest, and not in CI: 200 runs take about 15 minutes here) runs the same
short c172p flight of ``paper.toml`` ``--runs`` times, four at once on this machine's two
cores (the load widens the races), ``--live`` every other run, each sent SIGINT to its
process group at a moment drawn uniformly from ``--window``, and judges each as the test
does (:func:`tests.dnfsim.test_ctrl_c.judged`). It prints each problem and one line of
where the moments landed; exit status 1 if any run went wrong.

    python -m tests.stress_ctrl_c [--runs N] [--window FROM TO] [--seed S]
"""

from __future__ import annotations

import argparse
import collections
import sys
import tempfile
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np

from tests.dnfsim.test_ctrl_c import compiled_env, interrupted_run, judged

AT_ONCE = 4


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=200)
    parser.add_argument("--window", type=float, nargs=2, default=(0.5, 5.0), metavar=("FROM", "TO"),
                        help="seconds after Python is up (default 0.5 5)")  # fmt: skip
    parser.add_argument("--seed", type=int, default=1)
    args = parser.parse_args()
    rng = np.random.default_rng(args.seed)
    delays = np.round(rng.uniform(*args.window, args.runs), 3)
    with tempfile.TemporaryDirectory(prefix="dnfsim-stress-") as tmp:
        root = Path(tmp)
        env = compiled_env(root / "pycache")

        def one(i: int) -> tuple[str, list[str]]:
            live = i % 2 == 1
            out = root / f"{i:04d}"
            code, err = interrupted_run(out, None, float(delays[i]), live, env)
            what = f"#{i} at {delays[i]} s{' --live' if live else ''}"
            return judged(out, what, code, err)

        phases: collections.Counter[str] = collections.Counter()
        problems = 0
        with ThreadPoolExecutor(max_workers=AT_ONCE) as pool:
            for phase, wrong in pool.map(one, range(args.runs)):
                phases[phase] += 1
                for line in wrong:
                    problems += 1
                    print(line, flush=True)
    print(f"{args.runs} runs, {problems} problems; {dict(phases)}")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
