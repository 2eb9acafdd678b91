"""A minimal progress bar on stderr for the stages a person waits for.

The numerical core takes an optional ``progress(fraction)`` callback and knows nothing of
terminals; this is the edge that draws it.  The bar is drawn only when stderr is a terminal
(or ``ADEPTSIM_PROGRESS=1``), so logs and CI stay clean, and never on stdout (``--json``).
A long job whose log is worth reading (``reproduce``) passes ``lines=True``: without a
terminal it then writes one plain line per tenth of the work instead of the bar.
"""

from __future__ import annotations

import os
import sys
import time


class ProgressBar:
    def __init__(self, label: str, width: int = 30, min_interval: float = 0.1, lines: bool = False):
        self.label = label
        self.width = width
        self.min_interval = min_interval
        self.enabled = sys.stderr.isatty() or os.environ.get("ADEPTSIM_PROGRESS") == "1"
        self.lines = lines and not self.enabled
        self._t0 = time.monotonic()
        self._last = -1.0
        self._tenth = 0
        self._drawn = False
        self._width_drawn = 0

    def __call__(self, fraction: float, note: str = "") -> None:
        f = min(max(float(fraction), 0.0), 1.0)
        now = time.monotonic()
        if self.lines:
            tenth = int(f * 10 + 1e-9)
            if tenth > self._tenth:
                self._tenth = tenth
                sys.stderr.write(f"adeptsim: {self.label} {100 * f:3.0f}% {now - self._t0:6.1f} s"
                                 f"{'  ' + note if note else ''}\n")
                sys.stderr.flush()
            return
        if not self.enabled:
            return
        if f < 1.0 and now - self._last < self.min_interval and not note:
            return
        self._last = now
        n = int(round(f * self.width))
        bar = "#" * n + "-" * (self.width - n)
        text = f"\r{self.label} [{bar}] {100 * f:5.1f}% {now - self._t0:6.1f} s{'  ' + note if note else ''}"
        pad = max(self._width_drawn - len(text), 0)
        sys.stderr.write(text + " " * pad)
        self._width_drawn = len(text)
        self._drawn = True
        if f >= 1.0:  # done: end the line, so that a log line that follows starts on its own
            sys.stderr.write("\n")
            self._drawn = False
            self._width_drawn = 0
        sys.stderr.flush()

    def close(self) -> None:
        if self._drawn:
            sys.stderr.write("\n")
            sys.stderr.flush()
            self._drawn = False

    def __enter__(self) -> "ProgressBar":
        return self

    def __exit__(self, *exc) -> None:
        self.close()
