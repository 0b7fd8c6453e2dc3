"""The suite tests' small families: two shipped families, cut to one quick case each."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from dnfsim.suite import families as fam


def small_families(folder: Path) -> Path:
    """Two of the shipped families with one quick case each (clutter: one per level), their
    flights cut to 30 turn times (172 s on the c172p), in ``folder``."""
    folder.mkdir(parents=True)
    shutil.copy(fam.SUITE_DIR / "base.toml", folder)
    for name in ("behind", "clutter"):
        text = (fam.SUITE_DIR / f"{name}.toml").read_text()
        text = text.replace("quick = 2", "quick = 1").replace("duration = 100.0", "duration = 30.0")
        (folder / f"{name}.toml").write_text(text)
    return folder


@pytest.fixture
def families(tmp_path) -> Path:
    """:func:`small_families` in the test's folder."""
    return small_families(tmp_path / "families")
