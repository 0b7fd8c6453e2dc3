"""The build folders of the aircraft (:mod:`fdm_bridge.build`): one per Aircraft, removed
when it closes, and by the next build when its process died without removing it."""

from __future__ import annotations

import os
import subprocess
import sys

from fdm_bridge import Aircraft, build, load_profile


def test_only_the_folders_of_dead_processes_of_this_host_are_removed(tmp_path):
    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"],
                          capture_output=True, text=True, check=True)  # fmt: skip
    pid, host = int(dead.stdout), build.host_name()
    folders = {
        "dead": tmp_path / f"{build.PREFIX}c172p@{host}-{pid}-x1y2",
        "alive": tmp_path / f"{build.PREFIX}c172p@{host}-{os.getpid()}-x1y2",
        "parent": tmp_path / f"{build.PREFIX}f16@{host}-{os.getppid()}-a_b",
        # another host's (a container sharing the folder): its PIDs are not ours to judge
        "elsewhere": tmp_path / f"{build.PREFIX}c172p@my-{host}-{pid}-x1y2",
        "elsewhere too": tmp_path / f"{build.PREFIX}c172p@{host}-2-{pid}-x1y2",
        "old": tmp_path / f"{build.PREFIX}c172p-06ela1xz",  # without a PID
    }
    for f in folders.values():
        (f / "aircraft").mkdir(parents=True)
    stray = tmp_path / f"{build.PREFIX}J3Cub@{host}-{pid}-file"
    stray.write_text("not a folder")
    assert build.remove_orphans(tmp_path) == [folders["dead"]]
    assert not folders["dead"].exists()
    kept = ("alive", "parent", "elsewhere", "elsewhere too", "old")
    assert all(folders[k].is_dir() for k in kept) and stray.is_file()


def test_an_aircraft_builds_in_a_folder_named_by_its_process_and_removes_it():
    with Aircraft(load_profile("c172p")) as aircraft:
        root = aircraft._build.root
        prefix = f"{build.PREFIX}c172p@{build.host_name()}-{os.getpid()}-"
        assert root.name.startswith(prefix) and root.is_dir()
    assert not root.exists()
