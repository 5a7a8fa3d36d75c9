"""What a run simulates: how long, and from when balance decides its outcome."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from udewalk._validation import finite, positive
from udewalk.errors import InvalidParameterError
from udewalk.metrics.balance import BalanceCriteria


@dataclass(frozen=True)
class Scenario:
    """How long a run lasts and how its outcome is decided.

    The loop runs at least until ``duration`` (e.g. the end of the plan) unless
    the robot fails first. With ``balance_from`` set, a
    :class:`~udewalk.metrics.BalanceWatch` on the plant's ground truth decides
    ``recovered`` / ``fell`` / ``not_settled`` (``recovered`` only counts from
    ``balance_from`` on: the push's end, or the walk's last step), and the run
    continues past ``duration`` until that decision (at most ``criteria.horizon``
    after ``balance_from``). A fall ends the run whenever it happens.

    Attributes:
        duration: Simulated time the run covers at least [s].
        balance_from: Time from which balance is decided [s]; None: no
            decision (the run ends at ``duration``, outcome ``completed``).
        criteria: Balance thresholds.
        name: What the scenario is (for logs).
    """

    duration: float
    balance_from: float | None = None
    criteria: BalanceCriteria = field(default_factory=BalanceCriteria)
    name: str = "run"

    def __post_init__(self) -> None:
        object.__setattr__(self, "duration", positive("duration", self.duration))
        if self.balance_from is not None:
            start = finite("balance_from", self.balance_from)
            if start < 0.0:
                raise InvalidParameterError("balance_from", start, "must be >= 0")
            object.__setattr__(self, "balance_from", start)

    @property
    def max_duration(self) -> float:
        """Longest simulated time [s]: ``duration``, or the balance horizon past it."""
        if self.balance_from is None:
            return self.duration
        return max(self.duration, self.balance_from + self.criteria.horizon)

    def ticks(self, dt: float) -> int:
        """Most ticks of period ``dt`` the run takes."""
        return int(math.floor(self.max_duration / dt + 1e-9)) + 1
