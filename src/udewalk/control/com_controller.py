"""Two-axis CoM controller: an SFC or a UDE+SFC per horizontal axis."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from udewalk._records import unchecked
from udewalk._validation import finite_array
from udewalk.control.axis_controller import AxisController, Feedforward
from udewalk.control.dcm_pi import DcmPiAxis
from udewalk.control.gains import FeedbackGains
from udewalk.control.sfc import SfcAxis
from udewalk.control.ude_sfc import UdeSfcAxis
from udewalk.errors import InvalidParameterError
from udewalk.model.lipm import _TORQUE_SIGN, Lipm
from udewalk.model.lipm_parameters import LipmParameters

#: _TORQUE_SIGN's entries (x, y) as floats.
_SIGN_X, _SIGN_Y = (float(s) for s in _TORQUE_SIGN)

ControllerKind = Literal["sfc", "ude-sfc", "dcm-pi"]
#: The controller kinds :meth:`ComController.create` accepts.
CONTROLLER_KINDS: tuple[str, ...] = ("sfc", "ude-sfc", "dcm-pi")


@dataclass(frozen=True)
class ComCommand:
    """Output of :meth:`ComController.step` (world x-y, shape (2,) each).

    Attributes:
        nu: Outer-loop control of eq. (8) [m/s^2].
        acceleration: Commanded CoM acceleration ``nu - d_hat`` [m/s^2].
        zmp: Equivalent ZMP ``c - acceleration / omega^2`` [m].
        ankle_torque: Equivalent ankle torques ``(u_x, u_y)`` of eqs. (2)-(3)
            about the pivot passed to :meth:`ComController.step` [N m].
        d_hat: Disturbance estimate [m/s^2] (zeros for the SFC).
    """

    nu: NDArray[np.float64]
    acceleration: NDArray[np.float64]
    zmp: NDArray[np.float64]
    ankle_torque: NDArray[np.float64]
    d_hat: NDArray[np.float64]


class ComController:
    """Tracks a horizontal CoM reference on the 3D-LIPM, one controller per axis.

    The paper designs the x axis and states the y axis is the same; the only
    difference is the sign of ``u_y`` in eq. (3), which the torque output
    carries. In acceleration form both axes close the same loop.

    Args:
        params: LIPM parameters (for the ZMP and torque outputs).
        axes: Controllers for x and y.
    """

    def __init__(self, params: LipmParameters, axes: tuple[AxisController, AxisController]) -> None:
        if len(axes) != 2:
            raise InvalidParameterError("axes", axes, "needs one controller for x and one for y")
        self.params = params
        self.lipm = Lipm(params)
        self.axes = axes

    @classmethod
    def create(
        cls,
        kind: str,
        params: LipmParameters | None = None,
        *,
        settling_time: float = 0.05,
        damping_ratio: float = 1.0,
        filter_time_constant: float = 0.005,
        dt: float = 1e-3,
        feedforward: Feedforward = "acceleration",
    ) -> ComController:
        """Build an SFC, UDE+SFC or DCM-PI with gains from a settling time.

        Args:
            kind: ``"sfc"``, ``"ude-sfc"`` or ``"dcm-pi"`` (its DCM error settles
                like the others' CoM error: :meth:`DcmPiAxis.from_gains`).
            params: LIPM parameters (Table 1 by default).
            settling_time: 2 % settling time of the tracking error [s].
            damping_ratio: Damping ratio of the tracking error.
            filter_time_constant: UDE filter time constant ``tau`` [s].
            dt: Control period [s].
            feedforward: Reading of the feed-forward term of eq. (8).
        """
        params = params if params is not None else LipmParameters()
        gains = FeedbackGains.from_settling_time(settling_time, damping_ratio)
        axes: tuple[AxisController, AxisController]
        if kind == "sfc":
            axes = (SfcAxis(gains, dt, feedforward), SfcAxis(gains, dt, feedforward))
        elif kind == "ude-sfc":
            axes = (
                UdeSfcAxis(gains, filter_time_constant, dt, feedforward),
                UdeSfcAxis(gains, filter_time_constant, dt, feedforward),
            )
        elif kind == "dcm-pi":
            if feedforward != "acceleration":
                raise InvalidParameterError(
                    "feedforward", feedforward, "dcm-pi feeds the reference ZMP forward"
                )
            axes = (
                DcmPiAxis.from_gains(gains, params.omega, dt),
                DcmPiAxis.from_gains(gains, params.omega, dt),
            )
        else:
            raise InvalidParameterError("kind", kind, f"must be one of {list(CONTROLLER_KINDS)}")
        return cls(params, axes)

    @property
    def dt(self) -> float:
        """Control period [s]."""
        return self.axes[0].dt

    def step(
        self,
        p_com: ArrayLike,
        v_com: ArrayLike,
        p_ref: ArrayLike,
        v_ref: ArrayLike,
        a_ref: ArrayLike,
        pivot: ArrayLike = (0.0, 0.0),
    ) -> ComCommand:
        """One control tick.

        Args:
            p_com: Measured CoM position [m], shape (2,).
            v_com: Measured CoM velocity [m/s], shape (2,).
            p_ref: Reference CoM position [m], shape (2,).
            v_ref: Reference CoM velocity [m/s], shape (2,).
            a_ref: Reference CoM acceleration [m/s^2], shape (2,).
            pivot: Ankle (pivot) position the torque output refers to [m], shape (2,).
        """
        # One pass checks all twelve inputs (a tick's whole check); only an input it
        # rejects goes through the per-argument checks, which name it.
        try:
            inputs = np.array((p_com, v_com, p_ref, v_ref, a_ref, pivot), dtype=float)
        except (TypeError, ValueError):
            inputs = None
        if inputs is None or inputs.shape != (6, 2) or not np.isfinite(inputs).all():
            for name, value in zip(
                ("p_com", "v_com", "p_ref", "v_ref", "a_ref", "pivot"),
                (p_com, v_com, p_ref, v_ref, a_ref, pivot),
                strict=True,
            ):
                finite_array(name, value, (2,))
            raise AssertionError("unreachable: the per-argument checks raise")  # pragma: no cover
        (x, y), (vx, vy), (x_ref, y_ref), (vx_ref, vy_ref), (ax_ref, ay_ref), (ox, oy) = (
            inputs.tolist()
        )
        out_x = self.axes[0]._advance(x, vx, x_ref, vx_ref, ax_ref)
        out_y = self.axes[1]._advance(y, vy, y_ref, vy_ref, ay_ref)
        acc_x, acc_y = out_x.acceleration, out_y.acceleration
        params = self.params
        a, b = params.a, params.b
        # Per axis on Python floats: numpy's elementwise operations on the (2,) arrays,
        # in the same order, without their overhead.
        return unchecked(
            ComCommand,
            nu=np.array([out_x.nu, out_y.nu]),
            acceleration=np.array([acc_x, acc_y]),
            zmp=np.array([x - acc_x / a, y - acc_y / a]),
            # Lipm.torque_from_acceleration, eqs. (2)-(3), on the inputs checked above:
            # _TORQUE_SIGN * (acceleration - a (c - o)) / b.
            ankle_torque=np.array(
                [_SIGN_X * (acc_x - a * (x - ox)) / b, _SIGN_Y * (acc_y - a * (y - oy)) / b]
            ),
            d_hat=np.array([out_x.d_hat, out_y.d_hat]),
        )

    def report_applied(self, acceleration: ArrayLike) -> None:
        """Report the CoM model acceleration [m/s^2] actually applied this tick, shape (2,)."""
        # A float vector (the whole-body layer's) is checked in floats; anything
        # else, and a non-finite value, goes through the full check, which names it.
        if (
            type(acceleration) is np.ndarray
            and acceleration.dtype == np.float64
            and acceleration.shape == (2,)
        ):
            acc: NDArray[np.float64] = acceleration
        else:
            acc = finite_array("acceleration", acceleration, (2,))
        a_x, a_y = acc.tolist()
        if not (math.isfinite(a_x) and math.isfinite(a_y)):
            finite_array("acceleration", acc, (2,))
            raise AssertionError("unreachable: the check raises")  # pragma: no cover
        self.axes[0].report_applied(a_x)
        self.axes[1].report_applied(a_y)

    def reset(self) -> None:
        """Reset both axes."""
        for axis in self.axes:
            axis.reset()
