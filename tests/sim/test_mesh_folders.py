import os
import subprocess
import sys
import tempfile

from push_sim import mesh_folders
from push_sim.world import PushWorld


def _pid_of_a_finished_process():
    child = subprocess.Popen([sys.executable, "-c", "pass"])
    child.wait()
    return child.pid


def test_folders_of_finished_processes_are_removed_and_the_others_kept(tmp_path):
    dead = _pid_of_a_finished_process()
    gone = tmp_path / f"{mesh_folders.PREFIX}{dead}-abc_1234"
    running = tmp_path / f"{mesh_folders.PREFIX}{os.getpid()}-def_5678"
    # An older version's name (no process id), even when its random part begins with digits.
    older = tmp_path / f"push_sim_meshes_{dead}_vj55"
    unfinished = tmp_path / f"{mesh_folders.PREFIX}{dead}"     # not a name make_mesh_folder gives
    other = tmp_path / "something_else_1"
    for folder in (gone, running, older, unfinished, other):
        folder.mkdir()
        (folder / "mesh.obj").write_text("v 0 0 0\n")
    assert mesh_folders.remove_orphaned_mesh_folders(str(tmp_path)) == 1
    assert not gone.exists()
    assert running.exists() and older.exists() and unfinished.exists() and other.exists()


def test_a_world_keeps_its_meshes_in_a_folder_named_after_its_process_and_removes_it_on_close():
    world = PushWorld()
    folder = world._mesh_dir.name
    assert os.path.basename(folder).startswith(f"{mesh_folders.PREFIX}{os.getpid()}-")
    world.reset("object1")
    assert any(name.endswith(".obj") for name in os.listdir(folder))
    world.close()
    assert not os.path.exists(folder)


def test_a_killed_worlds_folder_is_removed_by_the_next_world(tmp_path, monkeypatch):
    # A process that makes a world and is SIGKILLed leaves its folder behind ...
    env = dict(os.environ, TMPDIR=str(tmp_path))
    script = ("import os, signal; from push_sim.world import PushWorld; w = PushWorld(); w.reset('object1'); "
              "print(w._mesh_dir.name, flush=True); os.kill(os.getpid(), signal.SIGKILL)")
    child = subprocess.run([sys.executable, "-c", script], env=env, capture_output=True, text=True, timeout=120)
    left = child.stdout.strip().splitlines()[-1]
    assert os.path.isdir(left)
    # ... and the next world made with that temporary directory removes it.
    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path))
    world = PushWorld()
    assert not os.path.exists(left)
    assert os.listdir(tmp_path) == [os.path.basename(world._mesh_dir.name)]
    world.close()
