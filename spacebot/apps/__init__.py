"""Applications: the command line, the benchmark, notebook helpers."""
