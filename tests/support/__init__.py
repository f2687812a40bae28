"""What the tests share: drivers of FMUs and hosts, builders of test archives, the faulty
system, the robustness tests' process runner. Importable as `support.<module>` (pytest's
`pythonpath` in pyproject.toml puts tests/ on the path); no test module imports another."""
