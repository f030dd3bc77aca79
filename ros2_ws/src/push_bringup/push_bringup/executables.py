"""Find a package's executable by the rules `ros2 run` uses.

ros2cli finds the package prefix through the ament index marker
`share/ament_index/resource_index/packages/<pkg>` on AMENT_PREFIX_PATH (first match
wins), then requires exactly one executable file named <exe> under `<prefix>/lib/<pkg>`.
The wheel install has no ros2cli, so the project's `ros2 run` and the tests use this.
"""
import os
from pathlib import Path


class ExecutableNotFound(LookupError):
    """The package or its executable is not where `ros2 run` would look."""


def package_prefix(package, ament_prefix_path=None):
    """Return the install prefix of `package` from the ament index."""
    search = ament_prefix_path if ament_prefix_path is not None else os.environ.get('AMENT_PREFIX_PATH', '')
    for prefix in filter(None, search.split(os.pathsep)):
        if (Path(prefix) / 'share' / 'ament_index' / 'resource_index' / 'packages' / package).is_file():
            return Path(prefix)
    raise ExecutableNotFound(
        f"Package '{package}' not found: no ament index marker on AMENT_PREFIX_PATH "
        f"(did you 'source env.bash'?)")


def find_executable(package, executable, ament_prefix_path=None):
    """Return the path of `executable` of `package`, as `ros2 run package executable` would."""
    lib_dir = package_prefix(package, ament_prefix_path) / 'lib' / package
    matches = [
        path for path in (lib_dir.rglob(executable) if lib_dir.is_dir() else [])
        if path.is_file() and os.access(path, os.X_OK)
    ]
    if not matches:
        available = sorted(p.name for p in lib_dir.iterdir() if p.is_file()) if lib_dir.is_dir() else []
        raise ExecutableNotFound(
            f"No executable '{executable}' in package '{package}' (found: {', '.join(available) or 'none'})")
    if len(matches) > 1:
        raise ExecutableNotFound(
            f"Multiple executables named '{executable}' in package '{package}': "
            + ', '.join(str(m) for m in matches))
    return matches[0]
