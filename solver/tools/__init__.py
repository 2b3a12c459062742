"""The ways in besides the Python API: the CLI, batch files (local and Ray), benchmarks and
pictures."""
