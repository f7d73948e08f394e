"""Benchmarks: tether against the bus's own ceiling and the in-process floor (`make bench`)."""
