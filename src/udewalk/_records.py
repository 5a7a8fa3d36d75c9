"""Frozen result records built on the per-tick path."""

from __future__ import annotations

from typing import Any, TypeVar

T = TypeVar("T")


def unchecked(cls: type[T], **fields: Any) -> T:
    """An instance of the frozen dataclass ``cls`` from every one of its fields.

    For the per-tick callers: a frozen dataclass's ``__init__`` sets each field
    through ``object.__setattr__``, which costs microseconds a record. Only for
    classes without ``__post_init__`` (nothing is skipped but that), and every
    field must be given.
    """
    obj = object.__new__(cls)
    obj.__dict__.update(fields)
    return obj
