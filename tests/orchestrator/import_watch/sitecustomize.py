"""Watch of the heavy imports in every Python process of a run (a test helper, not a test).

test_lean_start puts this folder first on PYTHONPATH and names a file in IMPORT_WATCH;
Python imports this module at the start of the command and of its run's child, and each
process appends `<wall-clock time [s]> <pid> <module>` the first time it imports a
submodule of a package of WATCHED. A submodule, not the package itself: a package named
lazily (orchestrator/core/lazy.py) is looked up at once but runs, importing its
submodules, only when it is first used.
"""
import os
import sys
import time

WATCHED = ("numpy", "fmpy")
_PATH = os.environ.get("IMPORT_WATCH")
_seen: set[str] = set()


class _Watch:
    """A finder that finds nothing and notes the first submodule of each package."""

    @staticmethod
    def find_spec(name, _path=None, _target=None):
        package = name.partition(".")[0]
        if "." in name and package in WATCHED and package not in _seen:
            _seen.add(package)
            with open(_PATH, "a") as watch:
                watch.write(f"{time.time():.6f} {os.getpid()} {package}\n")
        return None


if _PATH:
    sys.meta_path.insert(0, _Watch())
