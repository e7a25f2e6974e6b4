"""Base kinds: the satellite's attitude group (SO(2) or SO(3)) and its root joint.

``kind = base_kind("planar")`` gives the object that every layer above asks instead of
comparing strings: coordinates of Pinocchio's root joint, rotations, the geodesic, sampling,
the nearest-neighbour embedding, interface conversions and ``configuration(θ, g, r_cm)``.
"""

from __future__ import annotations

from ffplan.bases.free_flyer import FreeFlyerBase
from ffplan.bases.kind import BaseKind
from ffplan.bases.planar import PlanarBase
from ffplan.errors import ModelError

__all__ = ["BASE_KINDS", "FREE_FLYER", "PLANAR", "BaseKind", "FreeFlyerBase", "PlanarBase",
           "base_kind"]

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
