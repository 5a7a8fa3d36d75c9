"""Progress of a long run on stderr: a tqdm bar, drawn only when stderr is a terminal."""

from __future__ import annotations

import sys
from typing import Any, TextIO


class ProgressBar:
    """A bar of simulated time (``t`` of ``t_end`` [s]); silent when not on a terminal.

    Called with anything that has ``t`` and ``t_end`` [s] (the run loop's
    ``Progress``); a run that goes past ``t_end`` (a walk holding balance after its
    last step) stretches the bar.

    Args:
        label: Text before the bar.
        stream: Where to draw; nothing is drawn unless it is a terminal.
        period: Least wall time between two redraws [s].
    """

    def __init__(self, label: str, stream: TextIO | None = None, period: float = 0.25) -> None:
        self.label = label
        self.period = period
        self.stream = sys.stderr if stream is None else stream
        isatty = getattr(self.stream, "isatty", None)
        self.enabled = bool(isatty is not None and isatty())
        self._bar: Any = None

    def __call__(self, progress: Any) -> None:
        if not self.enabled:
            return
        t, t_end = float(progress.t), float(progress.t_end)
        if self._bar is None:
            from tqdm import tqdm

            self._bar = tqdm(
                total=round(t_end, 2),
                desc=self.label,
                unit="s",
                file=self.stream,
                leave=False,
                dynamic_ncols=True,
                mininterval=self.period,
                bar_format="{desc}: {bar} t={n:.2f}/{total:.2f} s [{elapsed}<{remaining}]",
            )
        if t > self._bar.total:
            self._bar.total = round(t, 2)
        self._bar.update(round(t, 2) - self._bar.n)

    def close(self) -> None:
        """Remove the bar (the report follows on a clean line)."""
        if self._bar is not None:
            self._bar.close()
            self._bar = None


class TrialsBar:
    """A count of finished trials (a search's), with the last one's result; silent when
    stderr is not a terminal.

    Args:
        label: Text before the count.
        stream: Where to draw; nothing is drawn unless it is a terminal.
        period: Least wall time between two redraws [s].
    """

    def __init__(self, label: str, stream: TextIO | None = None, period: float = 0.25) -> None:
        self.label = label
        self.period = period
        self.stream = sys.stderr if stream is None else stream
        isatty = getattr(self.stream, "isatty", None)
        self.enabled = bool(isatty is not None and isatty())
        self._bar: Any = None

    def __call__(self, trial: Any) -> None:
        """Count one finished trial (anything with ``force`` [N] and ``outcome``)."""
        if not self.enabled:
            return
        if self._bar is None:
            from tqdm import tqdm

            self._bar = tqdm(
                desc=self.label,
                unit=" trials",
                file=self.stream,
                leave=False,
                mininterval=self.period,
            )
        self._bar.set_postfix_str(f"last {trial.force:g} N: {trial.outcome}", refresh=False)
        self._bar.update(1)

    def close(self) -> None:
        """Remove the bar."""
        if self._bar is not None:
            self._bar.close()
            self._bar = None
