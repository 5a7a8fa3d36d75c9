"""Push parsing and schedules: bad input is the package's error."""

from __future__ import annotations

import numpy as np
import pytest

from udewalk.errors import InvalidParameterError
from udewalk.plants.push import Push, PushSchedule


def test_parse_reads_every_key() -> None:
    push = Push.parse("t=1.5,fx=1,fy=-2,fz=3,duration=0.2,body=pelvis")
    np.testing.assert_array_equal(push.force_in_world, [1.0, -2.0, 3.0])
    assert (push.start, push.duration, push.body) == (1.5, 0.2, "pelvis")


@pytest.mark.parametrize("text", ["t=1,t=3,fy=10", "t=1,fy=10,fy=20", "t=1, t = 3"])
def test_parse_refuses_a_key_given_twice(text: str) -> None:
    with pytest.raises(InvalidParameterError, match="is given twice"):
        Push.parse(text)


@pytest.mark.parametrize("pushes", [[1, 2], None, 3, ["t=1"]])
def test_schedule_of_refuses_what_is_not_pushes(pushes: object) -> None:
    with pytest.raises(InvalidParameterError, match="pushes"):
        PushSchedule.of(pushes)  # type: ignore[arg-type]


def test_schedule_adds_overlapping_pushes() -> None:
    schedule = PushSchedule.of(
        [Push(np.array([1.0, 0.0, 0.0]), 0.0, 1.0), Push(np.array([0.0, 2.0, 0.0]), 0.5, 1.0)]
    )
    np.testing.assert_array_equal(schedule.force_at(0.75), [1.0, 2.0, 0.0])
