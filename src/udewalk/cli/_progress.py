"""Progress of a long run on stderr: a tqdm bar, drawn only when stderr is a terminal."""

from __future__ import annotations

import sys
from typing import Any, TextIO


class _TerminalBar:
    """A tqdm bar on ``stream``, drawn only when it is a terminal.

    Args:
        label: Text before the bar.
        stream: Where to draw (default stderr); nothing is drawn unless it is a terminal.
        period: Least wall time between two redraws [s].
    """

    def __init__(self, label: str, stream: TextIO | None = None, period: float = 0.25) -> None:
        self.label = label
        self.period = period
        self.stream = sys.stderr if stream is None else stream
        isatty = getattr(self.stream, "isatty", None)
        self.enabled = bool(isatty is not None and isatty())
        self._bar: Any = None

    def _open(self, **kwargs: Any) -> Any:
        """The bar, made on first use (tqdm is imported only when one is drawn)."""
        if self._bar is None:
            from tqdm import tqdm

            self._bar = tqdm(
                desc=self.label, file=self.stream, leave=False, mininterval=self.period, **kwargs
            )
        return self._bar

    def close(self) -> None:
        """Remove the bar (the report follows on a clean line)."""
        if self._bar is not None:
            self._bar.close()
            self._bar = None


class ProgressBar(_TerminalBar):
    """A bar of simulated time (``t`` of ``t_end`` [s]); silent when not on a terminal.

    Called with anything that has ``t`` and ``t_end`` [s] (the run loop's
    ``Progress``); a run that goes past ``t_end`` (a walk holding balance after its
    last step) stretches the bar.
    """

    def __call__(self, progress: Any) -> None:
        if not self.enabled:
            return
        t, t_end = float(progress.t), float(progress.t_end)
        bar = self._open(
            total=round(t_end, 2),
            unit="s",
            dynamic_ncols=True,
            bar_format="{desc}: {bar} t={n:.2f}/{total:.2f} s [{elapsed}<{remaining}]",
        )
        if t > bar.total:
            bar.total = round(t, 2)
        bar.update(round(t, 2) - bar.n)


class TrialsBar(_TerminalBar):
    """A count of finished trials (a search's), with the last one's result; silent when
    stderr is not a terminal.
    """

    def __call__(self, trial: Any) -> None:
        """Count one finished trial (anything with ``force`` [N] and ``outcome``)."""
        if not self.enabled:
            return
        bar = self._open(unit=" trials")
        bar.set_postfix_str(f"last {trial.force:g} N: {trial.outcome}", refresh=False)
        bar.update(1)
