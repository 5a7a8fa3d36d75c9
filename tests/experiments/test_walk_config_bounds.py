"""WalkConfig bounds sizes and refuses odd values before anything is built."""

from __future__ import annotations

import pytest

from udewalk._validation import MAX_DT, MAX_STEPS
from udewalk.errors import InvalidParameterError
from udewalk.experiments.walk import WalkConfig


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"steps": MAX_STEPS + 1}, f"steps={MAX_STEPS + 1}: must be <= {MAX_STEPS}"),
        ({"steps": 10**9}, "must be <= 100"),
        ({"steps": 0}, "must be a positive integer"),
        ({"steps": 2.0}, "must be a positive integer"),
        ({"dt": 5.0}, f"dt=5.0: must be <= {MAX_DT:g}"),
        ({"pushes": None}, "pushes=None: must be an iterable of Push"),
        ({"pushes": [1, 2]}, r"pushes\[0\]=1: must be a Push"),
    ],
)
def test_walk_config_refuses(kwargs: dict[str, object], message: str) -> None:
    with pytest.raises(InvalidParameterError, match=message):
        WalkConfig(robot="talos", **kwargs)  # type: ignore[arg-type]


def test_the_largest_walk_is_accepted() -> None:
    assert WalkConfig(robot="talos", steps=MAX_STEPS, dt=MAX_DT).steps == MAX_STEPS
