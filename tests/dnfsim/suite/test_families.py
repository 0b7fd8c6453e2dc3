"""The suite's families: frozen cases (their hash pinned), sized for every aircraft in its
own turn radii and altitude room, documented."""

from __future__ import annotations

import hashlib
import json
import math
import tomllib
from pathlib import Path

import pytest

import nav
from dnfsim.batch.cases import prepare_cases
from dnfsim.batch.file import load_batch
from dnfsim.suite import families as fam
from dnfsim.terrain import terrain_warnings
from fdm_bridge import list_profiles, load_profile
from fdm_bridge.setup import Setup

ROOT = Path(__file__).resolve().parents[3]
RUNGS = ["envelope", "jsbsim"]
FROZEN = {  # sha256 of every case's scenario on the c172p, per split: change suite_version too
    "test": "633d8a5060469243eae8050348eb357954c4927fbcc1dc338baa53b42b4d90c7",
    "train": "13f42883e2d03d89b9ba14b4223d6db3c1079db040a4d1a21af4f492c2029ef1",
}
NOT_SIZED = {"f16": {"clutter", "descent", "sensors", "turbulence", "wind"}}
"""Families an aircraft has no altitude room for (the f16: R 5.5 km, trimmed at 3000 m)."""


def _cases(family: fam.Family, aircraft: str, tmp: Path, split: str = "test",
           quick: bool = False) -> list:  # fmt: skip
    out = []
    for sized in fam.expand(family, load_profile(aircraft), aircraft, RUNGS, split, quick):
        path = fam.write_batch(sized, tmp / aircraft / split / sized.family.replace(":", "-"))
        out += [(sized.family, c) for c in prepare_cases(load_batch(path))]
    return out


def _content(case) -> str:
    """A case's scenario but its description (which names the folder it was written in)."""
    data = tomllib.loads(case.text)
    data.pop("description")
    return json.dumps(data, sort_keys=True)


def _families() -> list[fam.Family]:
    return [fam.load_family(p) for p in fam.family_paths()]


@pytest.mark.parametrize("split", fam.SPLITS)
def test_cases_are_frozen(split, tmp_path):
    digest = hashlib.sha256()
    count = 0
    for family in _families():
        for name, case in _cases(family, "c172p", tmp_path, split):
            assert case.error is None, case.error
            digest.update(f"{name}\0{case.id}\0{_content(case)}\0".encode())
            count += 1
    assert count == 260
    assert digest.hexdigest() == FROZEN[split]


def test_every_family_on_shipped_files_and_documented():
    names = {f.name for f in _families()}
    assert names == {"behind", "beside", "front", "heading", "climb", "descent", "clutter",
                     "wind", "turbulence", "sensors"}  # fmt: skip
    docs = (ROOT / "docs" / "suite.md").read_text()
    for family in _families():
        assert f"`{family.name}`" in docs
        assert family.seeds["train"] != family.seeds["test"]
        assert family.description


def test_quick_cases_are_the_first_of_the_split(tmp_path):
    family = fam.load_family(fam.SUITE_DIR / "clutter.toml")
    full = _cases(family, "c172p", tmp_path / "full")
    quick = _cases(family, "c172p", tmp_path / "quick", quick=True)
    first = [(n, _content(c)) for n, c in full if int(c.id.split("-")[-1]) < family.cases["quick"]]
    assert [(n, _content(c)) for n, c in quick] == first
    assert {n for n, _ in quick} == {"clutter:2-3", "clutter:4-6", "clutter:7-10"}


@pytest.mark.parametrize("aircraft", list_profiles())
def test_sized_in_turn_radii_within_the_envelope_and_above_the_terrain(aircraft, tmp_path):
    profile = load_profile(aircraft)
    scale = fam.scale_of(profile)
    table = profile.climb_table
    top = table.altitude_band_m[1] if table is not None else math.inf
    sized = set()
    for family in _families():
        if family.name in NOT_SIZED.get(aircraft, ()):
            with pytest.raises(fam.SuiteError, match="no room"):
                fam.expand(family, profile, aircraft, RUNGS)
            continue
        sized.add(family.name)
        for name, case in _cases(family, aircraft, tmp_path, quick=True):
            s = nav.scenario_from_dict(tomllib.loads(case.text), name)
            setup = Setup.of(s, profile)
            assert terrain_warnings(setup) == [], (name, case.id)
            target_h = setup.geo_reference.h_m - s.target_ned[2] * profile.metres_per_unit
            assert target_h <= top
            assert s.workspace.radius == pytest.approx(family.world_radius * scale.turn_radius)
            distance = math.dist(s.start_ned, s.target_ned) / scale.turn_radius
            assert 4.0 <= distance <= 15.0, (name, distance)  # in the aircraft's turn radii
            if name == "climb":
                assert s.start_ned[2] - s.target_ned[2] >= scale.turn_radius * 0.99
    assert sized >= {"behind", "beside", "front", "heading", "climb"}


def test_a_malformed_family_is_one_line(tmp_path):
    text = (
        (fam.SUITE_DIR / "behind.toml")
        .read_text()
        .replace("suite_version = 1", "suite_version = 7")
    )
    path = tmp_path / "behind.toml"
    path.write_text(text)
    with pytest.raises(fam.SuiteError, match=r"behind.toml: suite_version: this dnfsim runs"):
        fam.load_family(path)


def test_wind_is_drawn_per_case_to_10_mps_from_any_direction(tmp_path):
    family = fam.load_family(fam.SUITE_DIR / "wind.toml")
    winds = []
    for _, case in _cases(family, "c172p", tmp_path):
        s = nav.scenario_from_dict(tomllib.loads(case.text), case.id)
        winds.append(s.environment.wind_ned_mps)
    speeds = [math.hypot(n, e) for n, e, _ in winds]
    assert all(0.0 <= v <= 10.0 for v in speeds) and max(speeds) > 8.0
    quadrants = {(n > 0, e > 0) for n, e, _ in winds}
    assert len(quadrants) == 4  # from every side
    behind = fam.load_family(fam.SUITE_DIR / "behind.toml")
    (_, case), *_ = _cases(behind, "c172p", tmp_path / "calm")
    assert not nav.scenario_from_dict(tomllib.loads(case.text), case.id).environment.has_wind
