"""Attitude steering: seeded, constrained optimisation of the joint path.

Its planner, ``optimize`` (:class:`~ffplan.optimize.planner.OptimizePlanner`), is known to
:mod:`ffplan.planning.registry` by name; importing the package registers nothing.
"""
