"""The maintained benchmarks of chuteflow, run from the repository root as
``python -m benchmarks.<name>`` (docs/benchmarks.md lists each one's command and output)."""
