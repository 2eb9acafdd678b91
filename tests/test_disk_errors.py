"""A file system that refuses a write (a full disk): one line naming the file and the reason,
exit 2, nothing partial."""

from __future__ import annotations

import errno
from pathlib import Path

from adeptsim.errors import os_error_message
from cli_helpers import failed_cleanly, run

H5_TEXT = ("Can't close file (file write failed: time = Tue Dec 22 00:19:00 2026\n, filename = "
           "'/data/outputs/.store/simulate/..0d83.h5.new.tmp-9216', file descriptor = 13, errno = 28, "
           "error message = 'No space left on device', buf = 0x7f8dbc0c82b8, total write size = 4520)")


def test_os_error_message_names_the_file_and_the_reason():
    assert os_error_message(OSError(errno.ENOSPC, "No space left on device", "a.h5")) == \
        "a.h5: No space left on device"
    assert os_error_message(OSError(errno.ENOSPC, "No space left on device", "a.h5", None, "b.h5")) == \
        "a.h5 -> b.h5: No space left on device"
    # HDF5's own block of fields, as h5py raises it (errno set, the text as strerror)
    assert os_error_message(OSError(errno.ENOSPC, H5_TEXT), "outputs") == \
        "/data/outputs/.store/simulate/..0d83.h5.new.tmp-9216: No space left on device"
    assert os_error_message(OSError("something else"), "outputs") == "outputs: something else"
    assert os_error_message(OSError("something else")) == "something else"


def test_a_full_disk_during_a_stage_is_one_line_exit_2_and_leaves_no_file(workdir, runner, monkeypatch):
    from adeptsim import atomic

    def full(src, dst):
        raise OSError(errno.ENOSPC, "No space left on device", str(src))

    monkeypatch.setattr(atomic.os, "replace", full)  # every atomic write renames (or links, the store) its file
    monkeypatch.setattr(atomic.os, "link", full)
    res = run(runner, "path", "cases/thesis/set1.yaml")
    failed_cleanly(res, "No space left on device", "outputs/.store/path/")  # the file being written
    assert [p for p in Path("outputs").rglob("*") if p.is_file()] == []  # the temporary file removed
