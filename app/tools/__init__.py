"""Command-line tools: benchmarks, browser benchmark, soak, identification."""
