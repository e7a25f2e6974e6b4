"""Base kinds: the satellite's attitude group (SO(2) or SO(3)), with three small companions.

``kind = base_kind("planar")`` gives the object that every layer above asks instead of
comparing strings or dimensions. The kind is the group: rotations, exp and log, the residual,
the geodesic, sampling, the nearest-neighbour embedding and the attitude along a joint path
(``rk4_along``). Its companions hold the rest:

* ``kind.layout``: Pinocchio's root joint, q and v, momentum rows, ``configuration(θ, g, r_cm)``;
* ``kind.io``: the attitude at the interface (scenario, summary, trajectory.csv, tables);
* ``kind.policy``: defaults that are not geometry (self-collision, the order of seeds).
"""

from __future__ import annotations

from ffplan.bases.free_flyer import FreeFlyerBase
from ffplan.bases.io import BaseIO
from ffplan.bases.kind import BaseKind
from ffplan.bases.layout import BaseLayout
from ffplan.bases.planar import PlanarBase
from ffplan.bases.policy import BasePolicy
from ffplan.errors import ModelError

__all__ = ["BASE_KINDS", "FREE_FLYER", "PLANAR", "BaseIO", "BaseKind", "BaseLayout",
           "BasePolicy", "FreeFlyerBase", "PlanarBase", "base_kind"]

PLANAR = PlanarBase()
FREE_FLYER = FreeFlyerBase()

#: the kinds by interface name (``[robot] base``)
BASE_KINDS: dict[str, BaseKind] = {kind.name: kind for kind in (PLANAR, FREE_FLYER)}


def base_kind(name: str | BaseKind) -> BaseKind:
    """The kind named ``name`` (``planar`` or ``free-flyer``); a kind is returned as it is.

    Raises:
        ModelError: an unknown name (the message lists the valid ones).
    """
    if isinstance(name, BaseKind):
        return name
    try:
        return BASE_KINDS[name]
    except (KeyError, TypeError):
        raise ModelError(f"unknown base kind {name!r}; valid: {', '.join(BASE_KINDS)}") from None
