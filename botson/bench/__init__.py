"""Benchmarks: turn latency, a reference cloud model, and the paper's sequential pipeline."""
