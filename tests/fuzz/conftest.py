"""Hypothesis profile for the fuzz tests: bounded, deterministic, no example database on disk.

``HYPOTHESIS_FUZZ_EXAMPLES`` (environment) scales ``max_examples`` of every fuzz test (default 1.0):
set it to e.g. 10 for a longer local campaign.
"""
