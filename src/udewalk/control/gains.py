"""Feedback gains of the tracking-error dynamics, eq. (9)."""

from __future__ import annotations

from dataclasses import dataclass

from udewalk._validation import positive

#: ``zeta * omega_n * t_s`` for the 2 % settling-time rule of a second-order system.
SETTLING_RULE_2_PERCENT = 4.0


@dataclass(frozen=True)
class FeedbackGains:
    """Gains ``k1`` (position) and ``k2`` (velocity) of eq. (8).

    The tracking error obeys eq. (9), ``e'' + k2 e' + k1 e = 0``, so
    ``k1 = omega_n^2`` and ``k2 = 2 zeta omega_n``.

    Attributes:
        k1: Position gain [1/s^2].
        k2: Velocity gain [1/s].
    """

    k1: float
    k2: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "k1", positive("k1", self.k1))
        object.__setattr__(self, "k2", positive("k2", self.k2))

    @classmethod
    def from_settling_time(cls, settling_time: float, damping_ratio: float = 1.0) -> FeedbackGains:
        """Gains from a settling time and a damping ratio (2 % rule).

        .. math::

            \\omega_n = \\frac{4}{\\zeta t_s}, \\qquad k_1 = \\omega_n^2, \\qquad
            k_2 = 2 \\zeta \\omega_n

        Args:
            settling_time: 2 % settling time ``t_s`` of the error envelope [s].
            damping_ratio: Damping ratio ``zeta`` (1 is critically damped).
        """
        ts = positive("settling_time", settling_time)
        zeta = positive("damping_ratio", damping_ratio)
        omega_n = SETTLING_RULE_2_PERCENT / (zeta * ts)
        return cls(k1=omega_n * omega_n, k2=2.0 * zeta * omega_n)

    @property
    def natural_frequency(self) -> float:
        """``omega_n = sqrt(k1)`` [rad/s]."""
        return float(self.k1**0.5)

    @property
    def damping_ratio(self) -> float:
        """``zeta = k2 / (2 sqrt(k1))``."""
        return float(self.k2 / (2.0 * self.k1**0.5))
