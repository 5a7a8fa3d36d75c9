"""The ``udewalk`` command line: one module per subcommand, each with ``register``.

Bad input (a :class:`~udewalk.errors.InvalidParameterError` or any other
:class:`~udewalk.errors.UdewalkError` raised before the run starts) prints one
line on stderr and exits with status 2. An ``--out`` folder is checked before
any work (:meth:`udewalk.io.RunFolder.check`: an existing file, a path inside a
file, a folder that cannot be written are bad input). An interrupt (SIGINT, or
SIGTERM during a run) prints ``interrupted`` and exits with status 130; further
signals are then ignored while the process exits. A closed stdout (``--json |
head``) ends the command quietly with status 0.
"""

from __future__ import annotations

import argparse
import contextlib
import importlib
import os
import signal
import sys
from collections.abc import Sequence
from types import FrameType
from typing import Any

from udewalk import __version__
from udewalk.cli._help import DefaultsHelpFormatter
from udewalk.errors import UdewalkError

# Each module defines ``register(subparsers)`` adding a parser whose ``func``
# default takes the parsed namespace and returns an exit status.
_SUBCOMMANDS = ("paper", "robots", "robot", "walk", "push", "plot", "replay", "sweep", "bench")


_DESCRIPTION = (
    "Robust humanoid walking: UDE+SFC (or SFC) CoM control on the 3D-LIPM, PlaCo's "
    "walk pattern and whole-body QP, on a LIPM or MuJoCo plant. "
    "`udewalk COMMAND --help` lists a command's options, their defaults and units."
)


class _Parser(argparse.ArgumentParser):
    def __init__(self, *args: Any, **kwargs: Any) -> None:
        # Every command's --help states each option's default (cli/_help.py).
        kwargs.setdefault("formatter_class", DefaultsHelpFormatter)
        super().__init__(*args, **kwargs)

    def error(self, message: str) -> None:  # type: ignore[override]
        # One line, status 2 (argparse prints usage too; we keep it to one line).
        sys.stderr.write(f"udewalk: error: {message}\n")
        raise SystemExit(2)


def build_parser() -> argparse.ArgumentParser:
    """The top-level parser with every available subcommand."""
    parser = _Parser(prog="udewalk", description=_DESCRIPTION)
    parser.add_argument("--version", action="version", version=f"udewalk {__version__}")
    # dest "subcommand", not "command": a subcommand's own --command (walk's) would
    # overwrite it and every message would name "udewalk None"
    sub = parser.add_subparsers(dest="subcommand", required=True, parser_class=_Parser)
    for name in _SUBCOMMANDS:
        try:
            module = importlib.import_module(f"udewalk.cli.{name}")
        except ModuleNotFoundError as exc:
            if exc.name == f"udewalk.cli.{name}":
                continue  # subcommand not built yet
            raise
        module.register(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``udewalk`` console script."""
    args = build_parser().parse_args(argv)
    previous_sigterm = _sigterm_interrupts()
    try:
        _check_out(args)
        status: int = args.func(args)
    except UdewalkError as exc:
        sys.stderr.write(f"udewalk {args.subcommand}: error: {exc}\n")
        return 2
    except KeyboardInterrupt:
        # A second Ctrl-C must not turn the orderly exit into a traceback.
        with contextlib.suppress(ValueError):  # ValueError: not the main thread
            for name in ("SIGINT", "SIGTERM"):
                signal.signal(getattr(signal, name), signal.SIG_IGN)
        sys.stderr.write(f"udewalk {args.subcommand}: interrupted\n")
        return 130
    except BrokenPipeError:
        # The reader of stdout went away (``| head``): nothing more to say, no
        # "Exception ignored" at exit either.
        with contextlib.suppress(OSError, ValueError):  # no real stdout (captured)
            os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0
    finally:
        if previous_sigterm is not None and signal.getsignal(signal.SIGTERM) is _interrupt:
            signal.signal(signal.SIGTERM, previous_sigterm)
    return status


def _interrupt(signum: int, frame: FrameType | None) -> None:
    raise KeyboardInterrupt  # SIGTERM unwinds like Ctrl-C: temporaries removed, summary final


def _sigterm_interrupts() -> Any:
    """Make SIGTERM raise KeyboardInterrupt (main thread only); the previous handler."""
    try:
        return signal.signal(signal.SIGTERM, _interrupt)
    except ValueError:  # not the main thread
        return None


def _check_out(args: argparse.Namespace) -> None:
    """Refuse an unusable ``--out`` before the command does any work."""
    out = getattr(args, "out", None)
    if out is not None:
        from udewalk.io import RunFolder

        RunFolder(out).check()


if __name__ == "__main__":
    raise SystemExit(main())
