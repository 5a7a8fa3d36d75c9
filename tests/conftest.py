"""Session-wide test setup."""

from __future__ import annotations

import signal


def pytest_configure(config: object) -> None:
    """Give SIGINT its default Python handler when the suite was started with it ignored.

    A shell starts a background job (``cmd &``, ``nohup``) with SIGINT ignored, and a
    child inherits that disposition through exec: the tests that interrupt a run with
    SIGINT (in process, or a CLI subprocess) would then see nothing happen.
    """
    if signal.getsignal(signal.SIGINT) is signal.SIG_IGN:
        signal.signal(signal.SIGINT, signal.default_int_handler)
