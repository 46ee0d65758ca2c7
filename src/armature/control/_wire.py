"""Exceptions across the process boundary, with their cause.

Armature's exceptions take keyword fields, which ``pickle`` (it calls the class with
``args``) cannot rebuild: send the class, its args and its fields; post-mortem data that
does not pickle (a solver's result) is left out. The ``__cause__`` (a driver's own
exception) travels the same way, or as a :class:`ControlError` carrying its text and
traceback when its class does not load on the other side.
"""

from __future__ import annotations

import traceback
from typing import Any

import cloudpickle

from armature.control._errors import ControlError

__all__ = ["pack_error", "unpack_error"]

_TAG = "__error__"


def _fields(exc: BaseException) -> dict[str, Any]:
    out = {}
    for k, v in vars(exc).items():
        try:
            cloudpickle.loads(cloudpickle.dumps(v))
        except Exception:
            v = None
        out[k] = v
    return out


def _packable(exc: BaseException) -> tuple[Any, ...]:
    try:
        rec = (_TAG, type(exc), exc.args, _fields(exc))
        cloudpickle.loads(cloudpickle.dumps(rec))
        return rec
    except Exception:
        text = "".join(traceback.format_exception_only(type(exc), exc)).strip()
        return (_TAG, ControlError, (text,), {"reason": text, "robot": None})


def pack_error(exc: BaseException) -> bytes:
    """``exc`` (and its ``__cause__`` chain, 4 deep) as bytes that load on the other side."""
    chain: list[Any] = []
    e: BaseException | None = exc
    while e is not None and len(chain) < 4:
        rec = _packable(e)
        tb = "".join(traceback.format_exception(type(e), e, e.__traceback__))
        chain.append((*rec, tb))
        e = e.__cause__
    return cloudpickle.dumps(("__chain__", chain))


def _build(rec: tuple[Any, ...]) -> BaseException:
    _, cls, args, fields, _tb = rec
    exc = cls.__new__(cls)
    exc.args = args
    exc.__dict__.update(fields)
    return exc  # type: ignore[no-any-return]


def unpack_error(packed: Any) -> BaseException | None:
    """The exception of :func:`pack_error`, its cause set; ``None`` for anything else."""
    if not (isinstance(packed, tuple) and len(packed) == 2 and packed[0] == "__chain__"):
        return None
    excs = [_build(rec) for rec in packed[1]]
    for outer, inner in zip(excs, excs[1:], strict=False):
        outer.__cause__ = inner
    return excs[0]
