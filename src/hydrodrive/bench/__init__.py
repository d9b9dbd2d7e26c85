"""Benchmarks behind ``hydrodrive bench`` (timing, not tests)."""
