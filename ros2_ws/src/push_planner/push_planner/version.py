"""The code version string recorded in datasets and checkpoints.

Kept in one place so a dataset or a checkpoint always says which code produced it.
The git commit is appended when the source tree is a git checkout (a developer's
work tree or CI); an installed package falls back to the package version alone.
"""
from __future__ import annotations

import functools
import pathlib
import subprocess

PACKAGE_VERSION = "0.1.0"


@functools.lru_cache(maxsize=1)
def git_state() -> dict | None:
    """{'commit': full hash, 'clean': no tracked code file modified} of the source checkout, or None."""
    here = pathlib.Path(__file__).resolve().parent
    try:
        commit = subprocess.run(
            ["git", "-C", str(here), "rev-parse", "HEAD"],
            capture_output=True, text=True, timeout=5, check=True,
        ).stdout.strip()
        changed = subprocess.run(
            ["git", "-C", str(here), "status", "--porcelain", "--untracked-files=no"],
            capture_output=True, text=True, timeout=5, check=True,
        ).stdout.splitlines()
    except (OSError, subprocess.SubprocessError):
        return None
    dirty = [line for line in changed if not is_generated_output(line[3:].strip().strip('"'))]
    return {"commit": commit, "clean": not dirty} if commit else None


def is_generated_output(path: str) -> bool:
    """Files the evaluation writes (docs/: result files, reports, diagnoses) and the
    Markdown it regenerates (README, model cards): a run that rewrites them, or follows
    one that did, ran the committed code all the same."""
    return path.startswith("docs/") or path.endswith(".md")


def code_version() -> str:
    """`"<package version>+g<short commit>[.dirty]"` in a git checkout, else the package version."""
    state = git_state()
    if state is None:
        return PACKAGE_VERSION
    return f"{PACKAGE_VERSION}+g{state['commit'][:7]}" + ("" if state["clean"] else ".dirty")
