"""The generic co-simulation core: reads any SSP 1.0 archive, runs FMI 2.0 and 3.0 co-simulation FMUs
with a fixed-step master (Jacobi or Gauss-Seidel), writes the results.

It knows nothing of the system it runs or the studies made with it, and imports
nothing from `orchestrator.builder` or `orchestrator.studies` (tests/orchestrator/
test_architecture.py checks both).
"""
