"""The reduced model: the 3D linear inverted pendulum (3D-LIPM)."""

from udewalk.model.lipm import Lipm, LipmState
from udewalk.model.lipm_parameters import (
    PAPER_COM_HEIGHT,
    PAPER_GRAVITY,
    PAPER_MASS,
    LipmParameters,
)

__all__ = [
    "PAPER_COM_HEIGHT",
    "PAPER_GRAVITY",
    "PAPER_MASS",
    "Lipm",
    "LipmParameters",
    "LipmState",
]
