"""CoM controllers and estimators: SFC (eqs. (6)-(8)) and UDE+SFC (eqs. (12)-(21))."""

from udewalk.control.axis_controller import AxisCommand, AxisController, Feedforward
from udewalk.control.com_controller import (
    CONTROLLER_KINDS,
    ComCommand,
    ComController,
    ControllerKind,
)
from udewalk.control.gains import FeedbackGains
from udewalk.control.sfc import SfcAxis
from udewalk.control.ude_sfc import UdeSfcAxis

__all__ = [
    "CONTROLLER_KINDS",
    "AxisCommand",
    "AxisController",
    "ComCommand",
    "ComController",
    "ControllerKind",
    "FeedbackGains",
    "Feedforward",
    "SfcAxis",
    "UdeSfcAxis",
]
