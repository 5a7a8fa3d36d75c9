"""CoM controllers and estimators: SFC (eqs. (6)-(8)), UDE+SFC (eqs. (12)-(21)), DCM-PI."""

from udewalk.control.axis_controller import AxisCommand, AxisController, Feedforward
from udewalk.control.com_controller import (
    CONTROLLER_KINDS,
    ComCommand,
    ComController,
    ControllerKind,
)
from udewalk.control.dcm_pi import DcmPiAxis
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
    "DcmPiAxis",
    "FeedbackGains",
    "Feedforward",
    "SfcAxis",
    "UdeSfcAxis",
]
