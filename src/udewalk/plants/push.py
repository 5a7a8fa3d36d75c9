"""External pushes as a schedule of wrenches, shared by every plant."""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from udewalk._validation import finite_array, non_negative, positive
from udewalk.errors import InvalidParameterError


@dataclass(frozen=True)
class Push:
    """A constant force applied to a body during ``[start, start + duration)``.

    Attributes:
        force_in_world: Force [N], world frame, shape (3,).
        start: Start time [s].
        duration: Duration [s].
        body: Name of the body (URDF link) pushed; ``"trunk"`` means the robot's
            trunk link as its spec names it. The LIPM plant applies every push to
            the CoM.
        point_in_body: Point of application in the body frame [m], shape (3,).
    """

    force_in_world: NDArray[np.float64]
    start: float
    duration: float
    body: str = "trunk"
    point_in_body: NDArray[np.float64] = field(default_factory=lambda: np.zeros(3))

    def __post_init__(self) -> None:
        object.__setattr__(
            self, "force_in_world", finite_array("force_in_world", self.force_in_world, (3,))
        )
        object.__setattr__(self, "start", non_negative("start", self.start))
        object.__setattr__(self, "duration", positive("duration", self.duration))
        object.__setattr__(
            self, "point_in_body", finite_array("point_in_body", self.point_in_body, (3,))
        )
        if not isinstance(self.body, str) or not self.body:
            raise InvalidParameterError("body", self.body, "must name a body")

    @property
    def end(self) -> float:
        """End time [s] (exclusive)."""
        return self.start + self.duration

    def is_active(self, t: float) -> bool:
        """Whether the push acts at time ``t`` [s]."""
        return self.start <= t < self.end

    @classmethod
    def parse(cls, text: str) -> Push:
        """Parse ``"t=2.0,fx=0,fy=30,fz=0,duration=0.2,body=trunk"``.

        Missing force components are zero; ``duration`` defaults to 0.1 s.
        """
        values: dict[str, str] = {}
        for item in text.split(","):
            key, sep, val = item.partition("=")
            if not sep:
                raise InvalidParameterError("push", text, f"item {item!r} is not key=value")
            if key.strip() in values:
                raise InvalidParameterError("push", text, f"{key.strip()} is given twice")
            values[key.strip()] = val.strip()
        known = {"t", "fx", "fy", "fz", "duration", "body"}
        unknown = set(values) - known
        if unknown:
            raise InvalidParameterError(
                "push", text, f"unknown keys {sorted(unknown)}; known: {sorted(known)}"
            )
        if "t" not in values:
            raise InvalidParameterError("push", text, "needs a start time t=...")
        try:
            force = [float(values.get(k, 0.0)) for k in ("fx", "fy", "fz")]
            start = float(values["t"])
            duration = float(values.get("duration", 0.1))
        except ValueError:
            raise InvalidParameterError(
                "push", text, "t, fx, fy, fz, duration are numbers"
            ) from None
        return cls(np.array(force), start, duration, values.get("body", "trunk"))


@dataclass(frozen=True)
class PushSchedule:
    """A set of pushes; forces of overlapping pushes add up."""

    pushes: tuple[Push, ...] = ()

    def __post_init__(self) -> None:
        if isinstance(self.pushes, list):
            object.__setattr__(self, "pushes", tuple(self.pushes))
        if not isinstance(self.pushes, tuple):
            raise InvalidParameterError("pushes", self.pushes, "must be a tuple of Push")
        for i, push in enumerate(self.pushes):
            if not isinstance(push, Push):
                raise InvalidParameterError(f"pushes[{i}]", push, "must be a Push")

    @classmethod
    def of(cls, pushes: Iterable[Push]) -> PushSchedule:
        """Build a schedule from any iterable of pushes.

        Raises:
            InvalidParameterError: ``pushes`` is not an iterable of :class:`Push`.
        """
        try:
            items = tuple(pushes)
        except TypeError:
            raise InvalidParameterError("pushes", pushes, "must be an iterable of Push") from None
        return cls(items)

    def force_at(self, t: float, body: str | None = None) -> NDArray[np.float64]:
        """Total force [N] in world acting at time ``t`` (on ``body`` if given)."""
        total = np.zeros(3)
        for push in self.pushes:
            if push.is_active(t) and (body is None or push.body == body):
                total += push.force_in_world
        return total

    def active(self, t: float) -> tuple[Push, ...]:
        """The pushes acting at time ``t``."""
        return tuple(p for p in self.pushes if p.is_active(t))

    def check_within(self, duration: float) -> None:
        """Raise if a push starts or ends after ``duration`` [s] (the run's length)."""
        for i, push in enumerate(self.pushes):
            if push.end > duration + 1e-9:
                raise InvalidParameterError(
                    f"push[{i}]",
                    f"t={push.start}, duration={push.duration}",
                    f"ends at {push.end:.3f} s, after the run ends at {duration:.3f} s",
                )
