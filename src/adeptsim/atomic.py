"""Atomic writes: a file appears complete under its name, or not at all.

Every artefact, table, figure and report of adeptsim is written to a temporary file in the
target's folder and renamed onto the target (``os.replace``, atomic on POSIX): an interrupted
or failed write (Ctrl-C, a full disk) leaves the previous file, or none, never half of one.
The temporary name carries the process id and a random part, so concurrent runs never share
one.
"""

from __future__ import annotations

import os
import uuid
from contextlib import contextmanager
from pathlib import Path
from typing import Iterator

__all__ = ["atomic_path", "write_text"]


@contextmanager
def atomic_path(target: str | Path, suffix: str = ".tmp") -> Iterator[Path]:
    """A temporary path beside ``target`` to write to; renamed onto ``target`` when the block
    ends without an exception, removed in every case.  ``suffix`` keeps a file type that a
    writer infers from the name (``.png`` for matplotlib)."""
    target = Path(target)
    target.parent.mkdir(parents=True, exist_ok=True)
    tmp = target.with_name(f".{target.name}.{os.getpid()}-{uuid.uuid4().hex[:8]}{suffix}")
    try:
        yield tmp
        os.replace(tmp, target)
    finally:
        if tmp.exists():
            tmp.unlink()


def write_text(target: str | Path, text: str) -> Path:
    """Write ``text`` to ``target`` atomically; returns ``target``."""
    target = Path(target)
    with atomic_path(target) as tmp:
        tmp.write_text(text)
    return target
