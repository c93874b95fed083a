"""Scenario files, command-line overrides and result files."""
