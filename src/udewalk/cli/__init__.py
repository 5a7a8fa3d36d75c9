"""The ``udewalk`` command line: one module per subcommand, each with ``register``.

Bad input (a :class:`~udewalk.errors.InvalidParameterError` or any other
:class:`~udewalk.errors.UdewalkError` raised before the run starts) prints one
line on stderr and exits with status 2.
"""

from __future__ import annotations

import argparse
import importlib
import sys
from collections.abc import Sequence

from udewalk.errors import UdewalkError

# Each module defines ``register(subparsers)`` adding a parser whose ``func``
# default takes the parsed namespace and returns an exit status.
_SUBCOMMANDS = ("paper", "robots", "walk", "push")


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # type: ignore[override]
        # One line, status 2 (argparse prints usage too; we keep it to one line).
        sys.stderr.write(f"udewalk: error: {message}\n")
        raise SystemExit(2)


def build_parser() -> argparse.ArgumentParser:
    """The top-level parser with every available subcommand."""
    parser = _Parser(prog="udewalk", description=__doc__.splitlines()[0] if __doc__ else None)
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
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
    try:
        status: int = args.func(args)
    except UdewalkError as exc:
        sys.stderr.write(f"udewalk {args.command}: error: {exc}\n")
        return 2
    except KeyboardInterrupt:
        sys.stderr.write(f"udewalk {args.command}: interrupted\n")
        return 130
    return status


if __name__ == "__main__":
    raise SystemExit(main())
