"""Causal state estimators (human velocity from handle positions)."""
