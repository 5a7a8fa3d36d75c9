"""The one run loop: a controller, a plant and a scenario; what was recorded.

Building the parts (:mod:`udewalk.walking`, :mod:`udewalk.plants`), running
the loop (:func:`run`), computing the metrics (:mod:`udewalk.metrics`) and
writing the files (:mod:`udewalk.io`, the experiments) are four places.

Public API: :func:`run`, :class:`Scenario`, :class:`Recorder`,
:class:`RunResult`, :class:`Progress`, :class:`JointPlant` (the plant protocol).
"""

from udewalk.runner.loop import JointPlant, Progress, RunResult, run
from udewalk.runner.recorder import FEET, Recorder
from udewalk.runner.scenario import Scenario

__all__ = ["FEET", "JointPlant", "Progress", "Recorder", "RunResult", "Scenario", "run"]
