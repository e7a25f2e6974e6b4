"""Attitude steering: seeded, constrained optimisation of the joint path.

Importing the package registers its planner, ``optimize``, with :mod:`ffplan.planning.registry`.
"""

from ffplan.planning.registry import register

register("optimize", "ffplan.optimize.planner:OptimizePlanner")
