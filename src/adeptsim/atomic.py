"""Atomic writes: a file appears complete under its name, or not at all.

Every artefact, table, figure and report of adeptsim is written to a temporary file in the
target's folder and renamed onto the target (``os.replace``, atomic on POSIX): an interrupted
or failed write (Ctrl-C, a full disk) leaves the previous file, or none, never half of one.
The temporary name (:func:`temporary_name`) carries the process id and a random part, so
concurrent runs never share one, and the temporaries of a process that died can be found
(:func:`temporaries_of`).
"""

from __future__ import annotations

import os
import uuid
from contextlib import contextmanager
from pathlib import Path
from typing import Iterator

__all__ = ["atomic_path", "write_text", "temporary_name", "temporaries_of"]


def temporary_name(target: Path, suffix: str = "") -> Path:
    """A fresh temporary path beside ``target``: ``.<name>.tmp-<pid>-<random><suffix>``."""
    target = Path(target)
    return target.with_name(f".{target.name}.tmp-{os.getpid()}-{uuid.uuid4().hex[:8]}{suffix}")


def temporaries_of(root: Path, pid: int):
    """The temporary files that process ``pid`` left below ``root`` (an interrupted write)."""
    return Path(root).rglob(f".*.tmp-{pid}-*")


@contextmanager
def atomic_path(target: str | Path, suffix: str = "") -> Iterator[Path]:
    """A temporary path beside ``target`` to write to; renamed onto ``target`` when the block
    ends without an exception, removed in every case.  ``suffix`` keeps a file type that a
    writer infers from the name (``.png`` for matplotlib)."""
    target = Path(target)
    target.parent.mkdir(parents=True, exist_ok=True)
    tmp = temporary_name(target, suffix)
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
