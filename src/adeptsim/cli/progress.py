"""A minimal progress bar on stderr for the stages a person waits for.

The numerical core takes an optional ``progress(fraction)`` callback and knows nothing of
terminals; this is the edge that draws it.  The bar is drawn only when stderr is a terminal
(or ``ADEPTSIM_PROGRESS=1``), so logs and CI stay clean, and never on stdout (``--json``).
"""

from __future__ import annotations

import os
import sys
import time


class ProgressBar:
    def __init__(self, label: str, width: int = 30, min_interval: float = 0.1):
        self.label = label
        self.width = width
        self.min_interval = min_interval
        self.enabled = sys.stderr.isatty() or os.environ.get("ADEPTSIM_PROGRESS") == "1"
        self._t0 = time.monotonic()
        self._last = -1.0
        self._drawn = False

    def __call__(self, fraction: float) -> None:
        if not self.enabled:
            return
        now = time.monotonic()
        if fraction < 1.0 and now - self._last < self.min_interval:
            return
        self._last = now
        f = min(max(float(fraction), 0.0), 1.0)
        n = int(round(f * self.width))
        bar = "#" * n + "-" * (self.width - n)
        sys.stderr.write(f"\r{self.label} [{bar}] {100 * f:5.1f}% {now - self._t0:6.1f} s")
        sys.stderr.flush()
        self._drawn = True

    def close(self) -> None:
        if self._drawn:
            sys.stderr.write("\n")
            sys.stderr.flush()
            self._drawn = False

    def __enter__(self) -> "ProgressBar":
        return self

    def __exit__(self, *exc) -> None:
        self.close()
