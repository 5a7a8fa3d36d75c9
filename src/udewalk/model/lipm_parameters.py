"""Physical parameters of the 3D linear inverted pendulum (3D-LIPM)."""

from __future__ import annotations

import math
from dataclasses import dataclass

from udewalk._validation import positive
from udewalk.errors import InvalidParameterError

#: Table 1 of the paper: mass of the robot [kg].
PAPER_MASS = 4.39964
#: Table 1 of the paper: constrained height of the CoM [m].
PAPER_COM_HEIGHT = 0.35289
#: Table 1 of the paper: gravity acceleration [m/s^2].
PAPER_GRAVITY = 9.81


@dataclass(frozen=True)
class LipmParameters:
    """Mass, constraint-plane height and gravity of a 3D-LIPM.

    Defaults are Table 1 of the paper. The constraint plane is horizontal
    (``k_x = k_y = 0``), so ``z_c`` is the CoM height above the pivot.

    Attributes:
        mass: Point mass ``m`` [kg].
        com_height: Constraint-plane height ``z_c`` [m].
        gravity: Gravity acceleration ``g`` [m/s^2].
    """

    mass: float = PAPER_MASS
    com_height: float = PAPER_COM_HEIGHT
    gravity: float = PAPER_GRAVITY

    def __post_init__(self) -> None:
        object.__setattr__(self, "mass", positive("mass", self.mass))
        object.__setattr__(self, "com_height", positive("com_height", self.com_height))
        object.__setattr__(self, "gravity", positive("gravity", self.gravity))
        # The derived coefficients must be numbers too (1e-300 * 1e-300 underflows to 0).
        product = self.mass * self.com_height
        if not (product > 0.0 and math.isfinite(1.0 / product)):
            raise InvalidParameterError(
                "mass",
                self.mass,
                f"with com_height={self.com_height!r}, m z_c = {product!r} "
                "leaves the input gain b = 1/(m z_c) of eq. (5) without a finite value",
            )
        if not math.isfinite(self.gravity / self.com_height):
            raise InvalidParameterError(
                "com_height", self.com_height, "too small: g / z_c is not a finite number"
            )

    @property
    def omega(self) -> float:
        """Natural frequency ``omega = sqrt(g / z_c)`` [1/s]."""
        return math.sqrt(self.gravity / self.com_height)

    @property
    def a(self) -> float:
        """Open-loop coefficient ``a = g / z_c = omega^2`` [1/s^2] of eqs. (2)-(3)."""
        return self.gravity / self.com_height

    @property
    def b(self) -> float:
        """Input gain ``b = 1 / (m z_c)`` [1/(kg m)] of eq. (5)."""
        return 1.0 / (self.mass * self.com_height)
