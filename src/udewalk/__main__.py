"""``python -m udewalk``: the ``udewalk`` command line."""

from udewalk.cli import main

if __name__ == "__main__":
    raise SystemExit(main())
