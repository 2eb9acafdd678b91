"""The results table of a sweep: ``sweep.csv`` and the same table in ``sweep.h5``.

One row per case: ``case`` (its index in the sweep), the swept keys, ``status`` (``ok`` or
``failed``), ``error`` (the one-line message of a failed case), ``artifact`` (path of the
case's artefact), ``wall_time_s`` (time of the evaluation on its worker), ``case_id`` and
``identity`` (what resuming compares), then the stage's ``--json`` metrics flattened as
``adeptsim collect`` does (``max_torque_nm_0``, ``max_torque_nm_1``, ...).

Rows are written as they arrive: each row is appended to ``sweep.csv`` with one ``write`` and
a flush, so a crash loses no finished row (at most an unfinished last line, which
:func:`read_rows` drops); when a row brings a new column the CSV is rewritten under a
temporary name and renamed into place.  ``sweep.h5`` is rewritten the same way (temporary
file, then rename) at most every ``h5_interval`` seconds (longer for a big table, so that the
rewrites stay a small share of the time) and when the sweep ends, so a reader
never sees a partial file.  At the end both hold the rows in case order.  A write that fails
(a full disk) raises ``cannot write sweep.csv: reason`` (:func:`~.runguard.writing`).
"""

from __future__ import annotations

from ..atomic import atomic_path
from ..artifacts import h5_image
from .runguard import writing

import csv
import io
import math
import os
import time
from pathlib import Path
from typing import Any, Iterable

from ..errors import InputError

FIXED = ("case", "status", "error", "artifact", "wall_time_s", "case_id", "identity")
TEXT = ("status", "error", "artifact", "case_id", "identity")


def flatten(prefix: str, value: Any, out: dict) -> None:
    """Nested dicts -> ``a.b``, lists -> ``a_0, a_1`` (the convention of ``adeptsim collect``)."""
    if isinstance(value, dict):
        for k, v in value.items():
            flatten(f"{prefix}.{k}" if prefix else str(k), v, out)
    elif isinstance(value, (list, tuple)):
        for i, v in enumerate(value):
            flatten(f"{prefix}_{i}", v, out)
    else:
        out[prefix] = value


def _cell(v: Any) -> str:
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return ""
    if isinstance(v, float):
        return repr(v)
    return str(v)


def _parse(text: str) -> Any:
    if text == "":
        return None
    for conv in (int, float):
        try:
            return conv(text)
        except ValueError:
            pass
    if text in ("True", "False"):
        return text == "True"
    return text


def read_rows(csv_path: Path) -> list[dict]:
    """Rows of an existing ``sweep.csv`` (values parsed back to numbers); an unfinished last
    line (a crash during a write) is dropped; a missing or foreign file gives no rows."""
    try:
        text = Path(csv_path).read_text()
    except (OSError, UnicodeDecodeError):
        return []
    lines = text.splitlines(keepends=True)
    if lines and not lines[-1].endswith("\n"):
        lines = lines[:-1]
    reader = csv.reader(io.StringIO("".join(lines)))
    try:
        header = next(reader)
    except (StopIteration, csv.Error):
        return []
    if not set(FIXED) <= set(header):
        return []
    rows = []
    try:
        for r in reader:
            if len(r) == len(header):
                rows.append({h: (c if h in TEXT else _parse(c)) for h, c in zip(header, r)})
    except csv.Error:
        pass
    return rows


def _write_atomic(path: Path, write) -> None:
    with atomic_path(path) as tmp:
        write(tmp)


class SweepTable:
    """Rows of one sweep, mirrored to ``out_dir/sweep.csv`` and ``out_dir/sweep.h5``."""

    def __init__(self, out_dir: Path, key_names: Iterable[str], attrs: dict[str, Any] | None = None,
                 h5_interval: float = 2.0):
        self.out_dir = Path(out_dir)
        self.csv_path = self.out_dir / "sweep.csv"
        self.h5_path = self.out_dir / "sweep.h5"
        self.key_names = list(key_names)
        self.columns = ["case"] + self.key_names + [c for c in FIXED if c != "case"]
        self.rows: dict[int, dict] = {}
        self.attrs = dict(attrs or {})
        self.h5_interval = h5_interval
        self._h5_written = 0.0
        self._fh = None

    # ---- writing -------------------------------------------------------------------------
    def start(self, kept: Iterable[dict] = ()) -> None:
        """Begin the table with the rows kept from an earlier run (resume)."""
        for r in kept:
            self._add(r)
        self._rewrite_csv()

    def _add(self, row: dict) -> bool:
        new = [k for k in row if k not in self.columns]
        self.columns += new
        self.rows[int(row["case"])] = row
        return bool(new)

    def _rewrite_csv(self, ordered: bool = False) -> None:
        if self._fh is not None:
            self._fh.close()
            self._fh = None
        rows = sorted(self.rows.values(), key=lambda r: r["case"]) if ordered else list(self.rows.values())

        def write(tmp: Path) -> None:
            with tmp.open("w", newline="") as fh:
                w = csv.writer(fh, lineterminator="\n")
                w.writerow(self.columns)
                for r in rows:
                    w.writerow([_cell(r.get(c)) for c in self.columns])

        with writing(self.csv_path):
            _write_atomic(self.csv_path, write)
            self._fh = self.csv_path.open("a", newline="")

    def add(self, row: dict) -> None:
        """Record one finished case (appended to the CSV at once)."""
        if self._add(row):
            self._rewrite_csv()
        else:
            buf = io.StringIO()
            csv.writer(buf, lineterminator="\n").writerow([_cell(row.get(c)) for c in self.columns])
            with writing(self.csv_path):
                self._fh.write(buf.getvalue())
                self._fh.flush()
        if time.monotonic() - self._h5_written > self.h5_interval:
            self.write_h5()

    def close(self) -> None:
        """Final state: both files in case order (the CSV's handle closed even if a write fails)."""
        try:
            self._rewrite_csv(ordered=True)
        finally:
            if self._fh is not None:
                self._fh.close()
                self._fh = None
        self.write_h5()

    def write_h5(self) -> None:
        import h5py
        import numpy as np

        from .. import __version__

        rows = sorted(self.rows.values(), key=lambda r: r["case"])

        def column(name: str):
            vals = [r.get(name) for r in rows]
            present = [v for v in vals if v is not None]
            if present and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in present):
                if all(isinstance(v, int) for v in present) and len(present) == len(vals):
                    return np.asarray(vals, dtype=np.int64)
                return np.asarray([np.nan if v is None else float(v) for v in vals], dtype=float)
            return np.asarray(["" if v is None else str(v) for v in vals], dtype=object)

        def fill(f) -> None:
            f.attrs["adeptsim_version"] = __version__
            f.attrs["columns"] = list(self.columns)
            for k, v in self.attrs.items():
                f.attrs[k] = v
            g = f.create_group("table", track_order=True)
            for name in self.columns:
                data = column(name)
                if data.dtype == object:
                    g.create_dataset(name, data=data.astype(str).tolist(), dtype=h5py.string_dtype())
                else:
                    g.create_dataset(name, data=data)

        t0 = time.monotonic()
        image = h5_image(fill)  # made in memory: a full disk fails the plain write below
        with writing(self.h5_path):
            _write_atomic(self.h5_path, lambda tmp: tmp.write_bytes(image))
        self._h5_written = time.monotonic()
        # a big table: keep the rewrites to a small share of the time (at most ~10 %)
        self.h5_interval = max(self.h5_interval, 10 * (self._h5_written - t0))


def read_h5(path: Path) -> tuple[list[str], dict[str, Any]]:
    """Columns (in table order) and arrays of a ``sweep.h5``."""
    import h5py

    with h5py.File(path, "r") as f:
        cols = [str(c) for c in f.attrs["columns"]]
        g = f["table"]
        data = {}
        for c in cols:
            ds = g[c]
            data[c] = ds.asstr()[()] if ds.dtype.kind in ("O", "S") else ds[()]
    return cols, data


def check_writable(out_dir: Path) -> list[Path]:
    """Create ``out_dir`` and probe it with a temporary file; return the folders created (so a
    later failure can remove them).  Raises :class:`InputError` if it cannot be written."""
    out_dir = Path(out_dir)
    created = []
    p = out_dir
    while not p.exists() and p != p.parent:
        created.append(p)
        p = p.parent
    try:
        if out_dir.exists() and not out_dir.is_dir():
            raise NotADirectoryError(str(out_dir))
        out_dir.mkdir(parents=True, exist_ok=True)
        probe = out_dir / f".sweep-probe-{os.getpid()}"
        probe.write_text("")
        probe.unlink()
    except OSError as exc:
        remove_dirs(created)
        raise InputError("--out", f"{out_dir}: output folder is not writable ({exc.__class__.__name__}: "
                                  f"{exc.strerror or exc}); choose another with --out") from None
    return created


def remove_dirs(created: list[Path]) -> None:
    for d in created:  # innermost first
        try:
            d.rmdir()
        except OSError:
            pass


def guard_table(out_dir: Path) -> None:
    """Refuse an output folder whose ``sweep.csv``/``sweep.h5`` is not a sweep table (a user's file)."""
    csv_path, h5_path = Path(out_dir) / "sweep.csv", Path(out_dir) / "sweep.h5"
    if csv_path.exists():
        try:
            header = csv_path.read_text().split("\n", 1)[0].split(",")
        except (OSError, UnicodeDecodeError):
            header = []
        if not set(FIXED) <= set(header):
            raise InputError("--out", f"{csv_path}: exists and is not a sweep table; refusing to overwrite it "
                                      "(choose another --out)")
    if h5_path.exists():
        import h5py

        try:
            with h5py.File(h5_path, "r") as f:
                ok = "columns" in f.attrs and "table" in f
        except OSError:
            ok = False
        if not ok:
            raise InputError("--out", f"{h5_path}: exists and is not a sweep table; refusing to overwrite it "
                                      "(choose another --out)")
