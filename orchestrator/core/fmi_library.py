"""An FMU's shared library, found and loaded as the FMI standard lays it out, its functions
declared with their C signatures (the FMI 2.0.4 and 3.0 headers), and libc's calloc and free
for FMI 2.0's memory callbacks.

It imports only the standard library: a run's child loads its FMUs through it (and
core/fmi_versions.py) without importing fmpy, whose import alone costs some 0.1 s.

Where the binary lies (unpacked FMU folder / binaries / <platform> / <modelIdentifier><ext>):
FMI 2.0 names the platform linux64, win64, darwin64, linux32, win32; FMI 3.0 names it by its
architecture and system, x86_64-linux, aarch64-linux, x86_64-darwin, aarch64-darwin,
x86_64-windows, x86-windows, ...
"""
import ctypes
import os
import sys
from pathlib import Path


class LibraryError(Exception):
    """The FMU's binary is absent, does not load, or lacks an FMI function."""


def _system() -> tuple[str, str]:
    """(FMI system name, shared library extension) of this process's platform."""
    if sys.platform.startswith("win"):
        return "windows", ".dll"
    if sys.platform == "darwin":
        return "darwin", ".dylib"
    if sys.platform.startswith("linux"):
        return "linux", ".so"
    raise LibraryError(f"FMUs have no binaries for the platform {sys.platform!r}")


def _architecture() -> str:
    """FMI 3.0's name of this process's architecture: x86_64, x86 or aarch64."""
    import platform   # only here: its import is not free, and only loading needs it
    machine = platform.machine().lower()
    wide = sys.maxsize > 2 ** 32
    if machine in ("aarch64", "arm64"):
        return "aarch64"
    if machine in ("x86_64", "amd64", "i386", "i686", "x86", "x86pc"):
        return "x86_64" if wide else "x86"
    raise LibraryError(f"FMUs have no binaries for the architecture {machine!r}")


def platform_folder(fmi_version: str) -> str:
    """The folder under binaries/ that holds this platform's binary, by FMI version."""
    system, _ = _system()
    architecture = _architecture()
    if fmi_version.startswith("3."):
        return f"{architecture}-{system}"
    bits = "32" if architecture == "x86" else "64"   # FMI 2.0 names only the width
    return f"{'win' if system == 'windows' else system}{bits}"


def binary_path(unzipped: Path, model_identifier: str, fmi_version: str) -> Path:
    """Where the standard puts this platform's binary in an unpacked FMU."""
    _, extension = _system()
    return (Path(unzipped) / "binaries" / platform_folder(fmi_version) /
            f"{model_identifier}{extension}").absolute()


def _missing_binary(path: Path) -> LibraryError:
    binaries = path.parent.parent
    present = sorted(p.name for p in binaries.iterdir() if p.is_dir()) \
        if binaries.is_dir() else []
    offered = f"it has binaries for: {', '.join(present)}" if present else \
        "it has no binaries/ folder (a source-only FMU must be compiled first)"
    return LibraryError(f"no binary for this platform: {path} not found ({offered})")


def load(path: Path) -> ctypes.CDLL:
    """Load the shared library at `path`. The working directory is its folder while it loads
    (a library may find the libraries it needs there), and on Windows that folder is also
    searched for them: Python's loader no longer searches PATH or the working directory."""
    if not path.is_file():
        raise _missing_binary(path)
    previous = os.getcwd()
    os.chdir(path.parent)
    searched = os.add_dll_directory(str(path.parent)) if sys.platform.startswith("win") \
        else None
    try:
        return ctypes.CDLL(str(path))
    except OSError as error:
        raise LibraryError(f"{path} does not load: {error}") from None
    finally:
        if searched is not None:
            searched.close()
        os.chdir(previous)


def unload(library: ctypes.CDLL) -> None:
    """Release the process's hold on the library (it stays loaded while others hold it)."""
    if sys.platform.startswith("win"):
        release = ctypes.windll.kernel32.FreeLibrary
    else:
        release = ctypes.CDLL(None).dlclose
    release.argtypes = [ctypes.c_void_p]
    release(library._handle)


def declare(library: ctypes.CDLL, prototypes: dict) -> dict:
    """{name: ctypes function} of `library`, each given its (restype, argtypes)."""
    functions = {}
    for name, (restype, argtypes) in prototypes.items():
        try:
            function = getattr(library, name)
        except AttributeError:
            raise LibraryError(f"the binary {library._name} lacks the FMI function "
                               f"{name}") from None
        function.restype, function.argtypes = restype, argtypes
        functions[name] = function
    return functions


def declare_present(library: ctypes.CDLL, prototypes: dict) -> dict:
    """`declare` of the functions of `prototypes` that `library` has (the others left out:
    the functions an FMU need not have, or that the master can do without)."""
    present = {name: prototype for name, prototype in prototypes.items()
               if hasattr(library, name)}
    return declare(library, present)


# The C library's own calloc and free: on POSIX the process's symbols are libc's (looked up
# without ctypes.util.find_library, which starts ldconfig or a compiler to find a file name).
_C_LIBRARY = ctypes.cdll.msvcrt if sys.platform.startswith("win") else ctypes.CDLL(None)
calloc = _C_LIBRARY.calloc
calloc.restype, calloc.argtypes = ctypes.c_void_p, [ctypes.c_size_t, ctypes.c_size_t]
free = _C_LIBRARY.free
free.restype, free.argtypes = None, [ctypes.c_void_p]
