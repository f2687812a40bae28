"""The builder: a project's block folders (`fmus/<block>/`) into FMUs (pythonfmu or C), and its
SSP source folders (`ssp/<name>/`) into archives. Imports the core's errors only."""
