"""AUH path following as FMI co-simulation: the master, its builder and the AUH studies.

    orchestrator.core      a generic FMI 2.0 and 3.0 co-simulation master for SSP 1.0 archives
    orchestrator.builder   block folders -> FMUs, SSP source folders -> archives
    orchestrator.studies   what knows the AUH: run measures, plots, compare, reproduce
    orchestrator.api       the Python API (simulate, inspect, validate, build_all)

The names below are loaded on first use, so that importing `orchestrator.core` loads the
core alone (docs/architecture.md).
"""
from importlib import metadata as _metadata

try:
    __version__ = _metadata.version("auh-cosim")
except _metadata.PackageNotFoundError:   # run from a checkout that is not installed
    __version__ = "0.0.0+unknown"

_API = {"simulate": "api", "inspect": "api", "validate": "api", "build_all": "builder.build",
        "OrchestratorError": "core.errors", "ParameterError": "core.errors",
        "SimulationError": "core.errors", "SspError": "core.errors"}
__all__ = sorted(_API)


def __getattr__(name: str):
    if name not in _API:
        raise AttributeError(f"module 'orchestrator' has no attribute {name!r}")
    import importlib
    return getattr(importlib.import_module(f"orchestrator.{_API[name]}"), name)
