"""Shared fixtures: the repository's scenarios."""

from pathlib import Path

import pytest

import nav

ROOT = Path(__file__).resolve().parents[1]
SCENARIOS = ROOT / "scenarios"


@pytest.fixture(scope="session")
def paper() -> nav.Scenario:
    return nav.load_scenario(SCENARIOS / "paper.toml")


@pytest.fixture(scope="session")
def paper_result(paper) -> nav.KinematicResult:
    return nav.simulate(paper)
