"""The sweep table: rows on disk as they arrive, a crash loses no finished row, CSV = HDF5."""

from __future__ import annotations

import math

import pytest

from adeptsim.errors import InputError
from adeptsim.study.sweep_table import check_writable, guard_table
from adeptsim.study.sweep_table import SweepTable, read_h5, read_rows


def row(i, status="ok", **metrics):
    r = {"case": i, "payload": 0.5 * i, "profile.law": "poly7", "status": status,
         "error": "" if status == "ok" else "bad: thing", "artifact": f"/x/{i}.h5" if status == "ok" else None,
         "wall_time_s": 0.1 * i, "case_id": f"{i:016d}", "identity": "0e12345678901234"}
    r.update(metrics)
    return r


def test_each_row_is_on_disk_when_added_and_new_columns_rewrite(tmp_path):
    t = SweepTable(tmp_path, ["payload", "profile.law"], h5_interval=1e9)
    t.start()
    t.add(row(2, status="failed"))
    assert [r["case"] for r in read_rows(tmp_path / "sweep.csv")] == [2]
    t.add(row(0, m_a=1.5, m_b_0=None))          # new columns: CSV rewritten, earlier row kept
    t.add(row(1, m_a=2.5, m_b_0=3.0))
    rows = read_rows(tmp_path / "sweep.csv")
    assert [r["case"] for r in rows] == [2, 0, 1]   # arrival order while running
    assert rows[1]["m_a"] == 1.5 and rows[1]["m_b_0"] is None and rows[0]["m_a"] is None
    assert rows[0]["error"] == "bad: thing" and rows[2]["m_b_0"] == 3.0
    # the hashes stay text even when they look like numbers
    assert rows[0]["case_id"] == "0000000000000002" and rows[0]["identity"] == "0e12345678901234"
    t.close()
    rows = read_rows(tmp_path / "sweep.csv")
    assert [r["case"] for r in rows] == [0, 1, 2]   # case order at the end
    cols, h5 = read_h5(tmp_path / "sweep.h5")
    assert cols[:3] == ["case", "payload", "profile.law"] and "m_a" in cols
    assert list(h5["case"]) == [0, 1, 2] and list(h5["status"]) == ["ok", "ok", "failed"]
    assert h5["m_a"][0] == 1.5 and math.isnan(h5["m_a"][2]) and list(h5["profile.law"]) == ["poly7"] * 3
    assert not list(tmp_path.glob(".*tmp*"))


def test_an_unfinished_last_line_is_dropped(tmp_path):
    t = SweepTable(tmp_path, ["payload", "profile.law"], h5_interval=1e9)
    t.start()
    t.add(row(0, m=1.0))
    t.add(row(1, m=2.0))
    t._fh.close()
    text = (tmp_path / "sweep.csv").read_text()
    (tmp_path / "sweep.csv").write_text(text[:-7])  # a crash in the middle of the last write
    assert [r["case"] for r in read_rows(tmp_path / "sweep.csv")] == [0]


def test_kept_rows_start_the_table(tmp_path):
    t = SweepTable(tmp_path, ["payload", "profile.law"])
    t.start([row(5, m=1.0)])
    t.close()
    assert [r["m"] for r in read_rows(tmp_path / "sweep.csv")] == [1.0]


def test_a_foreign_table_is_not_overwritten(tmp_path):
    (tmp_path / "sweep.csv").write_text("my,own,data\n1,2,3\n")
    with pytest.raises(InputError, match="not a sweep table"):
        guard_table(tmp_path)
    assert (tmp_path / "sweep.csv").read_text() == "my,own,data\n1,2,3\n"


def test_unwritable_output_folder_leaves_nothing(tmp_path):
    f = tmp_path / "afile"
    f.write_text("x")
    with pytest.raises(InputError, match="not writable"):
        check_writable(f / "sub" / "deeper")
    with pytest.raises(InputError, match="not writable"):
        check_writable(f)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["afile"]
    created = check_writable(tmp_path / "new" / "dir")
    assert created == [tmp_path / "new" / "dir", tmp_path / "new"] and (tmp_path / "new" / "dir").is_dir()
