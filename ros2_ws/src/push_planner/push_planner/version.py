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
def code_version() -> str:
    """`"<package version>+g<short commit>[.dirty]"` in a git checkout, else the package version."""
    here = pathlib.Path(__file__).resolve().parent
    try:
        commit = subprocess.run(
            ["git", "-C", str(here), "rev-parse", "--short", "HEAD"],
            capture_output=True, text=True, timeout=5, check=True,
        ).stdout.strip()
        dirty = subprocess.run(
            ["git", "-C", str(here), "status", "--porcelain", "--untracked-files=no"],
            capture_output=True, text=True, timeout=5, check=True,
        ).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return PACKAGE_VERSION
    if not commit:
        return PACKAGE_VERSION
    return f"{PACKAGE_VERSION}+g{commit}" + (".dirty" if dirty else "")
