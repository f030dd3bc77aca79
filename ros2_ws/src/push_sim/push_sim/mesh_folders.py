"""Where a PushWorld writes its object meshes: a folder of its own, named after its
process, and the folders of processes that are gone removed.

Bullet loads a collision mesh only from a file. A world removes its folder when it is
closed or collected, but not when its process is SIGKILLed (the graph tests kill the sim
node) or ends without running finalizers (a worker of a process pool): such folders
stayed in the temporary directory, one per process (263 of them on a development
machine after a few sessions). So each folder's name carries its process id
(`push_sim_meshes-<pid>-<random>`: tempfile's random part never holds a "-", so no
other name reads as one), and making one removes this user's folders whose process no
longer runs.

A process id is only meaningful in one PID namespace: two containers that share a
temporary directory but not their processes should each set TMPDIR of their own.
"""
from __future__ import annotations

import os
import shutil
import tempfile

PREFIX = "push_sim_meshes-"


def _process_runs(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:      # someone else's process: it runs
        return True
    return True


def remove_orphaned_mesh_folders(root: str | None = None) -> int:
    """Remove the mesh folders in `root` (default: the temporary directory) that belong
    to this user and to a process that no longer runs; returns how many. Folders named
    without a process id (made by older versions) are left alone."""
    root = tempfile.gettempdir() if root is None else root
    removed = 0
    for entry in os.scandir(root):
        pid, dash, _ = entry.name[len(PREFIX):].partition("-")
        if not entry.name.startswith(PREFIX) or not dash or not pid.isdigit():
            continue
        try:
            if not entry.is_dir(follow_symlinks=False) or entry.stat(follow_symlinks=False).st_uid != os.getuid():
                continue
        except FileNotFoundError:   # another process removed it meanwhile
            continue
        if not _process_runs(int(pid)):
            shutil.rmtree(entry.path, ignore_errors=True)
            removed += 1
    return removed


def make_mesh_folder() -> tempfile.TemporaryDirectory:
    """A new folder for one world's meshes (removed by its `cleanup()`), after removing
    the folders of processes that are gone."""
    remove_orphaned_mesh_folders()
    return tempfile.TemporaryDirectory(prefix=f"{PREFIX}{os.getpid()}-")
