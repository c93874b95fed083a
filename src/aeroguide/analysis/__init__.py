"""Closed forms of the paper's theorems, stability conditions, Lyapunov functions, metrics."""
