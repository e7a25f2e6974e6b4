"""What ffplan does by default for a base kind, apart from the group and its coordinates.

``kind.policy`` holds the choices that are not geometry: a scenario may change the first, the
planner reads the second. They sit here, not as checks of the kind's dimension at each use.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class BasePolicy:
    """Defaults of a base kind.

    Attributes:
        self_collision_default: check self-collision unless the scenario says otherwise (a
            planar arm's links overlap in the plane by design, so planar bases do not).
        cyclic_after_each_rrt: the optimiser's cyclic (loop) seeds follow each RRT-Connect
            seed (True: in the plane, where only loops turn the base far) or come after all
            of them (False: a 3D arm's loop-free paths already turn the base about every axis).
    """

    self_collision_default: bool
    cyclic_after_each_rrt: bool


PLANAR_POLICY = BasePolicy(self_collision_default=False, cyclic_after_each_rrt=True)
FREE_FLYER_POLICY = BasePolicy(self_collision_default=True, cyclic_after_each_rrt=False)
