"""AUH path following as FMI co-simulation: the master, its builder and the AUH studies.

    orchestrator.core      a generic FMI 2.0 and 3.0 co-simulation master for SSP 1.0 archives
    orchestrator.builder   block folders -> FMUs, SSP source folders -> archives
    orchestrator.studies   what knows the AUH: run measures, plots, compare, reproduce
    orchestrator.api       the Python API (simulate, inspect, validate, build_all)

The names below are loaded on first use, so that importing `orchestrator.core` loads the
core alone (docs/architecture.md); so is `__version__` (importlib.metadata costs some 25 ms,
which a run's child process, core/process/worker.py, does not need).
"""
_API = {"simulate": "api", "inspect": "api", "validate": "api", "RunOptions": "api",
        "build_all": "builder.build",
        "OrchestratorError": "core.errors", "ParameterError": "core.errors",
        "SimulationError": "core.errors", "SspError": "core.errors"}
__all__ = sorted(_API)


def _version() -> str:
    from importlib import metadata
    try:
        return metadata.version("auh-cosim")
    except metadata.PackageNotFoundError:   # run from a checkout that is not installed
        return "0.0.0+unknown"


def __getattr__(name: str):
    if name == "__version__":
        globals()["__version__"] = version = _version()
        return version
    if name not in _API:
        raise AttributeError(f"module 'orchestrator' has no attribute {name!r}")
    import importlib
    return getattr(importlib.import_module(f"orchestrator.{_API[name]}"), name)
