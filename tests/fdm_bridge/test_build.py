"""The build folders of the aircraft (:mod:`fdm_bridge.build`): one per Aircraft, removed
when it closes, and by the next build when its process died without removing it."""

from __future__ import annotations

import os
import subprocess
import sys

from fdm_bridge import Aircraft, build, load_profile


def test_only_the_folders_of_dead_processes_are_removed(tmp_path):
    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"],
                          capture_output=True, text=True, check=True)  # fmt: skip
    pid = int(dead.stdout)
    folders = {
        "dead": tmp_path / f"{build.PREFIX}c172p-{pid}-x1y2",
        "alive": tmp_path / f"{build.PREFIX}c172p-{os.getpid()}-x1y2",
        "parent": tmp_path / f"{build.PREFIX}f16-{os.getppid()}-a_b",
        "old": tmp_path / f"{build.PREFIX}c172p-06ela1xz",  # without a PID: not ours to judge
    }
    for f in folders.values():
        (f / "aircraft").mkdir(parents=True)
    stray = tmp_path / f"{build.PREFIX}J3Cub-{pid}-file"
    stray.write_text("not a folder")
    assert build.remove_orphans(tmp_path) == [folders["dead"]]
    assert not folders["dead"].exists()
    assert all(folders[k].is_dir() for k in ("alive", "parent", "old")) and stray.is_file()


def test_an_aircraft_builds_in_a_folder_named_by_its_process_and_removes_it():
    with Aircraft(load_profile("c172p")) as aircraft:
        root = aircraft._build.root
        assert root.name.startswith(f"{build.PREFIX}c172p-{os.getpid()}-") and root.is_dir()
    assert not root.exists()
