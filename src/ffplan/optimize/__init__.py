"""Attitude steering: seeded, constrained optimisation of the joint path (issue 12)."""
