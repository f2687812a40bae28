"""A module imported when it is first used rather than when it is named.

`orchestrator simulate` hands its run to a child process after reading and checking the
archive; numpy (some 70 ms to import) is first needed only after that, to write the rows
the child sends. The modules on that path name numpy as `np = lazy.module("numpy")`, so
the import happens while the child loads its FMUs, not before the job is sent. (The
modules say `from __future__ import annotations` where their annotations name numpy: an
annotation evaluated at definition would import it.)
"""
import importlib
import importlib.util
import sys


def module(name: str):
    """The module `name`: the one already imported, or one that imports itself on its first
    attribute read (importlib.util.LazyLoader); a name that is not installed raises
    ModuleNotFoundError here, at once, as `import name` would."""
    if name in sys.modules:
        return sys.modules[name]
    spec = importlib.util.find_spec(name)
    if spec is None:
        raise ModuleNotFoundError(f"No module named {name!r}", name=name)
    spec.loader = importlib.util.LazyLoader(spec.loader)
    lazy = importlib.util.module_from_spec(spec)
    sys.modules[name] = lazy
    spec.loader.exec_module(lazy)
    return lazy


def load(name: str):
    """The module `name`, imported now, even if it was named lazily (`module`)."""
    loaded = importlib.import_module(name)
    getattr(loaded, "__name__")   # a lazy module's first attribute read imports it
    return loaded
