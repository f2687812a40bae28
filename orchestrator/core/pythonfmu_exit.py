"""A guard against a use-after-free at process exit in pythonfmu 0.7.0's export library.

The fault (upstream, in `PySlaveInstance.cpp` of pythonfmu 0.7.0): the library keeps its
interpreter state in a static `std::shared_ptr<PyState> pyState` and also resets it in a
function marked `__attribute__((destructor))`, `finalizePythonInterpreter()`. At process exit
glibc runs the C++ static destructors (registered with `__cxa_atexit`) before the ELF
destructors of the libraries still loaded (`_dl_fini`), so the shared pointer is destroyed
first and `finalizePythonInterpreter` then releases its control block a second time. The
library is never unloaded before exit (its libstdc++ symbols make it non-deletable), so this
happens in every process that loaded a pythonfmu FMU. Valgrind shows it every time ("Invalid
read of size 4 ... in finalizePythonInterpreter, 8 bytes inside a block of size 128 free'd");
whether it crashes depends on the heap's state at that moment: usually nothing, sometimes
"corrupted double-linked list" (SIGABRT) or a segfault.

The guard calls `finalizePythonInterpreter()` of every loaded pythonfmu library from Python's
own exit hooks, which run before the C-level ones: the shared pointer is then empty when its
destructor and the ELF destructor run, and neither touches freed memory. In a Python host the
interpreter belongs to the host, so the call only releases the library's bookkeeping; a
library that an instance is created from afterwards makes a new one.
"""
import atexit
import ctypes
import os
import sys

_SYMBOL = "finalizePythonInterpreter"
_installed = False


class _PhdrInfo(ctypes.Structure):
    """The head of glibc's `struct dl_phdr_info` (only the fields read here)."""
    _fields_ = [("addr", ctypes.c_void_p), ("name", ctypes.c_char_p),
                ("phdr", ctypes.c_void_p), ("phnum", ctypes.c_uint16)]


_CALLBACK = ctypes.CFUNCTYPE(ctypes.c_int, ctypes.POINTER(_PhdrInfo), ctypes.c_size_t,
                             ctypes.c_void_p)


def loaded_library_paths() -> list[str]:
    """The file names of the shared objects loaded in this process (Linux: dl_iterate_phdr)."""
    names: list[str] = []

    def collect(info, _size, _data):
        name = info.contents.name
        if name:
            names.append(os.fsdecode(name))
        return 0

    ctypes.CDLL(None).dl_iterate_phdr(_CALLBACK(collect), None)
    return names


def release_pythonfmu_libraries() -> list[str]:
    """Call `finalizePythonInterpreter()` of every loaded pythonfmu FMU library; return their
    paths. Never raises: it runs at exit."""
    if not sys.platform.startswith("linux"):
        return []   # the fault is in the ELF exit order; other platforms are not affected
    released = []
    try:
        paths = loaded_library_paths()
    except (OSError, AttributeError):
        return released
    for path in paths:
        try:   # RTLD_NOLOAD: a handle to the copy already loaded, even if its file is gone
            library = ctypes.CDLL(path, mode=os.RTLD_NOLOAD | os.RTLD_NOW)
            finalize, _ = getattr(library, _SYMBOL), library.fmi2Instantiate
        except (OSError, AttributeError):
            continue
        finalize.restype = None
        finalize()
        released.append(path)
    return released


def install() -> None:
    """Register the guard with Python's exit hooks (once per process)."""
    global _installed
    if not _installed:
        atexit.register(release_pythonfmu_libraries)
        _installed = True
