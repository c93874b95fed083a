"""Whole experiments built from scenarios (reproductions, sweeps)."""
