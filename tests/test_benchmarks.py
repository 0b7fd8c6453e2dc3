"""The benchmarks' straightforward references still do nav.simulate's work: a reference
that drifts from the model it times (another stop rule, another status) would make its
speed-up a comparison of two different runs. bench_nav.py refuses to time such a pair;
this keeps the refusal from being found only when somebody runs it."""

import sys

import pytest

import nav
from tests.conftest import ROOT

sys.path.insert(0, str(ROOT / "benchmarks"))
from bench_nav import CHECK_CASES, agreement  # noqa: E402
from nav_references import float_run, numpy_run  # noqa: E402

SHORT = {"paper.toml at 1 Hz, u_max 60 (boundary collision)", "paper.toml for 20 s (timeout)"}


@pytest.mark.parametrize(
    ("label", "path", "overrides"), CHECK_CASES, ids=[c[0] for c in CHECK_CASES]
)
def test_the_references_end_as_nav_simulate_does(label, path, overrides):
    """Status, detail, sample count and every array within the benchmark's tolerance: the
    plain-float loop on every check case (each scenario file, a boundary exit, a timeout),
    the numpy loop (50 x slower) on the two short ones."""
    scenario = nav.load_scenario(path)
    if overrides:
        scenario = scenario.with_overrides(**overrides)
    result = nav.simulate(scenario)
    agreement(result, float_run(scenario), f"float loop, {label}")
    if label in SHORT:
        agreement(result, numpy_run(scenario), f"numpy loop, {label}")
