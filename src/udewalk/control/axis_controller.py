"""Abstract base of the single-axis CoM tracking controllers."""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import Literal

from udewalk._validation import finite, positive
from udewalk.control.gains import FeedbackGains
from udewalk.errors import InvalidParameterError

#: How the feed-forward term of eq. (8) is read: ``"acceleration"`` uses the
#: reference acceleration as eq. (24) does; ``"velocity"`` uses the reference
#: velocity, as eq. (8) is printed.
Feedforward = Literal["acceleration", "velocity"]


@dataclass(frozen=True)
class AxisCommand:
    """What a single-axis controller outputs at one tick.

    Attributes:
        nu: Outer-loop control ``nu`` of eq. (8) [m/s^2].
        acceleration: Commanded model acceleration ``nu - d_hat`` [m/s^2].
        d_hat: Disturbance estimate [m/s^2] (0 for the SFC).
    """

    nu: float
    acceleration: float
    d_hat: float

    @classmethod
    def _unchecked(cls, nu: float, acceleration: float, d_hat: float) -> AxisCommand:
        """Built without the frozen dataclass's per-field ``object.__setattr__`` (the
        class has no checks to skip): for the control laws, twice a tick."""
        obj = object.__new__(cls)
        obj.__dict__.update(nu=nu, acceleration=acceleration, d_hat=d_hat)
        return obj


class AxisController(ABC):
    """A CoM controller of one horizontal axis, run at a fixed period.

    The command is held between ticks (zero-order hold). Subclasses implement
    :meth:`step`; the whole-body layer reports the model acceleration it
    actually achieved with :meth:`report_applied` before the next tick.

    Args:
        gains: Feedback gains of eq. (8).
        dt: Control period [s].
        feedforward: Reading of the feed-forward term of eq. (8).
    """

    def __init__(self, gains: FeedbackGains, dt: float, feedforward: Feedforward) -> None:
        if feedforward not in ("acceleration", "velocity"):
            raise InvalidParameterError(
                "feedforward", feedforward, "must be 'acceleration' or 'velocity'"
            )
        self.gains = gains
        self.dt = positive("dt", dt)
        self.feedforward: Feedforward = feedforward

    def outer_loop(self, x: float, v: float, x_ref: float, v_ref: float, a_ref: float) -> float:
        """``nu = ff + k1 (x* - x) + k2 (v* - v)``, eq. (8) [m/s^2]."""
        ff = a_ref if self.feedforward == "acceleration" else v_ref
        return ff + self.gains.k1 * (x_ref - x) + self.gains.k2 * (v_ref - v)

    def step(self, x: float, v: float, x_ref: float, v_ref: float, a_ref: float) -> AxisCommand:
        """Compute the command from the measured and the reference state.

        Args:
            x: Measured CoM position [m].
            v: Measured CoM velocity [m/s].
            x_ref: Reference position [m].
            v_ref: Reference velocity [m/s].
            a_ref: Reference acceleration [m/s^2].

        Raises:
            InvalidParameterError: naming the first non-finite input.
        """
        check_finite_state(x=x, v=v, x_ref=x_ref, v_ref=v_ref, a_ref=a_ref)
        return self._advance(x, v, x_ref, v_ref, a_ref)

    @abstractmethod
    def _advance(self, x: float, v: float, x_ref: float, v_ref: float, a_ref: float) -> AxisCommand:
        """The control law of :meth:`step` on inputs already checked finite.

        :class:`~udewalk.control.ComController` checks both axes' inputs in one
        pass and calls this directly.
        """

    def report_applied(self, acceleration: float) -> None:  # noqa: B027 (optional hook)
        """Tell the controller the model acceleration actually applied this tick [m/s^2].

        The default does nothing: only an estimator needs it.
        """

    @abstractmethod
    def reset(self) -> None:
        """Forget the controller's internal state."""


def check_finite_state(**values: float) -> None:
    """Raise :class:`InvalidParameterError` naming the first non-finite value."""
    for name, value in values.items():
        finite(name, value)
