"""The shipped robots' speed tables (``[[walking.gait_by_speed]]``) are consistent.

Each row was measured feasible in MuJoCo (``scripts/steer_figures.py``); these
checks are what any row must satisfy whatever its measurement: positive phase
durations, distinct speeds in ascending order, a cadence that does not slow down
as the speed rises, the step a row's speed implies (speed x step period) within
the robot's step-length limit, and a timing the walk generator accepts (both
double supports whole samples of the single support).
"""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from udewalk.experiments.walk_tuning import default_tuning
from udewalk.robots import load_robot, load_spec

ROBOTS = ("talos", "g1", "small_humanoid")
ROBOTS_DIR = Path(__file__).resolve().parents[2] / "robots"


def _period(row, default_ratio: float = 0.5) -> float:
    double = row.double_support_duration
    if double is None:
        double = default_ratio * row.single_support_duration
    return row.single_support_duration + double


@pytest.mark.parametrize("name", ROBOTS)
def test_speed_table_rows_are_ordered_and_within_limits(name: str) -> None:
    spec = load_spec(name)
    rows = spec.gait.gait_by_speed
    assert rows, f"{name} ships no gait_by_speed rows"
    speeds = [row.speed for row in rows]
    assert all(b > a for a, b in zip(speeds, speeds[1:], strict=False)), speeds
    periods = [_period(row) for row in rows]
    # faster rows step at least as often (a slower cadence would need longer steps)
    assert all(b <= a + 1e-12 for a, b in zip(periods, periods[1:], strict=False)), periods
    for row, period in zip(rows, periods, strict=True):
        assert row.single_support_duration > 0.0
        assert row.double_support_duration is None or row.double_support_duration > 0.0
        assert row.speed * period <= spec.max_step_length + 1e-9, (row, spec.max_step_length)
        assert math.isfinite(period)


@pytest.mark.parametrize("name", ROBOTS)
def test_speed_table_rows_build_a_gait(name: str) -> None:
    robot = load_robot(name)
    for row in robot.spec.gait.gait_by_speed:
        gait = default_tuning(robot, speed=row.speed).gait
        assert gait.single_support_duration == pytest.approx(row.single_support_duration)
        if row.double_support_duration is not None:
            assert gait.single_support_duration * gait.double_support_ratio == pytest.approx(
                row.double_support_duration
            )
        # a command between two rows takes the faster one
        slower = default_tuning(robot, speed=0.999 * row.speed).gait
        assert slower.single_support_duration == pytest.approx(row.single_support_duration)
        # a row's CoM height, else the spec's
        expected = robot.spec.com_height if row.com_height is None else row.com_height
        assert gait.com_height == pytest.approx(expected)
        # a row's swing apex (G1's 0.50 m/s row: 25 mm), else the spec's, else 6 % of the CoM height
        apex = row.swing_height or robot.spec.gait.swing_height or round(0.06 * gait.com_height, 3)
        assert gait.foot_height == pytest.approx(apex)


def test_a_row_com_height_is_parsed_and_validated(tmp_path) -> None:
    """``com_height`` in a row: read as the row's walk height; a negative one is named."""
    from udewalk.errors import RobotSpecError

    base = (ROBOTS_DIR / "g1.toml").read_text()
    spec = tmp_path / "g1_row.toml"
    spec.write_text(base.replace("com_height = 0.62                # [m]", "com_height = 0.6"))
    rows = load_spec(str(spec)).gait.gait_by_speed
    assert [r.com_height for r in rows][:3] == [None, None, 0.6]
    spec.write_text(base.replace("com_height = 0.62                # [m]", "com_height = -0.6"))
    with pytest.raises(RobotSpecError, match=r"gait_by_speed\[2\]\.com_height"):
        load_spec(str(spec))
