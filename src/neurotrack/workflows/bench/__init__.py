"""Benchmarks: neurotrack against the ways a user would otherwise simulate the same closed loop."""
