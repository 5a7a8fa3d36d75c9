"""Push experiments: force schedule, capture-point bound, closed-loop figures, CLI."""

from __future__ import annotations

import json
import math

import numpy as np
import pinocchio as pin
import pytest

from udewalk.cli import main
from udewalk.control import FeedbackGains
from udewalk.errors import InvalidParameterError
from udewalk.experiments.push import (
    PushSetup,
    push_schedule,
    run_push,
)
from udewalk.experiments.push_search import find_max_push_grid
from udewalk.metrics.capture_bounds import exact_push_bound, standing_push_bounds
from udewalk.robots import load_robot

GRAVITY = 9.81


@pytest.fixture(scope="module")
def small():
    return load_robot("small_humanoid")


def test_push_schedule_is_a_pure_function_of_its_arguments():
    schedule = push_schedule(10.0, 90.0, start=1.0, duration=0.2, body="trunk")
    np.testing.assert_allclose(schedule.force_at(1.1), [0.0, 10.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(schedule.force_at(0.99), np.zeros(3))
    np.testing.assert_allclose(schedule.force_at(1.2), np.zeros(3))  # end is exclusive
    backward = push_schedule(5.0, 180.0, 0.0, 0.1).force_at(0.0)
    np.testing.assert_allclose(backward, [-5.0, 0.0, 0.0], atol=1e-12)
    assert push_schedule(0.0, 0.0, 0.0, 0.1).pushes == ()
    with pytest.raises(InvalidParameterError, match="force"):
        push_schedule(-1.0, 0.0, 0.0, 0.1)


def test_standing_bound_closed_form(small):
    """d from the CoM to the soles' front (left: outer) edge; the exact bound of that d."""
    com = pin.centerOfMass(small.model, small.model.createData(), np.asarray(small.q0))
    x_front = small.frame_placement("left_foot").translation[0] + small.foot_length / 2.0
    d = x_front - com[0]
    bound = standing_push_bounds(small, 0.0, 0.1)
    assert bound.edge_distance == pytest.approx(d, abs=1e-9)
    z_c = bound.com_height
    assert bound.omega == pytest.approx(math.sqrt(GRAVITY / z_c))
    assert bound.impulsive == pytest.approx(small.mass * math.sqrt(GRAVITY / z_c) * d / 0.1)
    assert bound.exact == pytest.approx(
        exact_push_bound(small.mass, z_c, d, 0.1, bound.push_height), rel=1e-12
    )
    y_outer = small.frame_placement("left_foot").translation[1] + small.foot_width / 2.0
    assert standing_push_bounds(small, 90.0, 0.1).edge_distance == pytest.approx(
        y_outer - com[1], abs=1e-9
    )


def test_sustained_lateral_push_sfc_offset_and_ude_rejection(small):
    """A sustained lateral push (30 N on Talos scaled by mass to the small humanoid).

    SFC: the LIPM steady state of eq. (9) under a constant d is e = d / k1 with
    d = F / m. UDE+SFC: at least 20 times smaller, and m d_hat within 10 % of F.
    """
    force = 30.0 * small.mass / 90.27  # [N]
    common = dict(robot="small_humanoid", force=force, direction_deg=90.0, duration=1.0, start=0.2)
    sfc = run_push(PushSetup(controller="sfc", recovery=0.0, **common), robot=small)
    ude = run_push(PushSetup(controller="ude-sfc", recovery=0.0, **common), robot=small)
    # Standing at the end (the run observes hold_time = 1 s after the push).
    assert sfc.outcome in ("recovered", "not_settled") and ude.outcome == sfc.outcome
    k1 = FeedbackGains.from_settling_time(0.5).k1
    expected = force / small.mass / k1
    assert sfc.com_offset_under_push[1] == pytest.approx(expected, rel=0.15)
    assert abs(ude.com_offset_under_push[1]) < abs(sfc.com_offset_under_push[1]) / 20.0
    assert ude.force_estimate_error < 0.1 * force
    np.testing.assert_allclose(sfc.force_estimate, 0.0)  # the SFC estimates nothing


def test_largest_push_recovered_lies_near_the_exact_bound(small):
    """Stepping off, the largest 0.1 s forward push recovered is near the ankle bound.

    A 2 N grid from 0.6 to 1.25 times the exact bound: every force up to the largest
    recovered one (all below) recovers, and some force of the grid falls.
    """
    setup = PushSetup(
        robot="small_humanoid", direction_deg=0.0, duration=0.1, recovery=2.0, stepping=False
    )
    exact = standing_push_bounds(small, 0.0, 0.1).exact
    forces = np.arange(2.0 * math.floor(0.3 * exact), 1.25 * exact, 2.0)
    found = find_max_push_grid(setup, forces=[float(f) for f in forces], jobs=1)
    best = found.search.max_recovered_all_below
    assert best is not None and 0.6 <= best / found.bounds.exact <= 1.25, found.as_dict()
    outcomes = {t.force: t.outcome for t in found.search.trials}
    assert outcomes[best] == "recovered"
    assert any(o in ("fell", "not_settled", "qp_failed") for o in outcomes.values())


def test_cli_push_json(capsys):
    status = main(
        [
            "push",
            "--robot",
            "small_humanoid",
            "--force",
            "3",
            "--direction",
            "90",
            "--recovery",
            "2.0",
            "--json",
        ]
    )
    out = json.loads(capsys.readouterr().out)
    assert status == 0
    assert out["outcome"] == "recovered"
    assert out["recovered"] is True and "survived" not in out
    assert out["setup"]["controller"] == "ude-sfc"
    assert out["capture_point_bound"]["exact"] > 3.0
    # The run stops once balance has held 1 s after the push (at 0.6 s).
    settle = out["balance"]["time_to_settle"]
    assert 0.0 <= settle < 1.0
    assert out["timing"]["ticks"] == pytest.approx(600 + 1000 * (settle + 1.0), abs=2)
    assert out["max_base_tilt_rad"] < 0.2


def test_cli_push_bad_input_is_one_line(capsys):
    assert main(["push", "--robot", "small_humanoid", "--duration", "-1"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "duration" in err


@pytest.mark.slow
def test_talos_sustained_lateral_push():
    """Talos, 30 N lateral on the trunk for 1.5 s: UDE+SFC rejects it and estimates it."""
    talos = load_robot("talos")
    common = dict(robot="talos", force=30.0, direction_deg=90.0, duration=1.5, start=0.2)
    sfc = run_push(PushSetup(controller="sfc", recovery=0.0, **common), robot=talos)
    ude = run_push(PushSetup(controller="ude-sfc", recovery=0.0, **common), robot=talos)
    assert sfc.outcome in ("recovered", "not_settled") and ude.outcome == sfc.outcome
    k1 = FeedbackGains.from_settling_time(0.5).k1
    assert sfc.com_offset_under_push[1] == pytest.approx(30.0 / talos.mass / k1, rel=0.15)
    assert abs(ude.com_offset_under_push[1]) < abs(sfc.com_offset_under_push[1]) / 20.0
    assert ude.force_estimate_error < 3.0  # [N], 10 % of the push
