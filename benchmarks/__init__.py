"""Speed benchmarks: `python -m benchmarks` runs them all, `python -m benchmarks.bench_X` one."""
