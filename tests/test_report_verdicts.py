"""Verdicts of a report over part of the thesis's runs: a table whose computed cells all match
and whose other cells have no artefact is "incomplete", not "differs" (issue 13)."""

from __future__ import annotations

import json

import h5py

from cli_helpers import run

SET1 = "cases/thesis/set1.yaml"


def _verdicts(runner, folder, out):
    res = run(runner, "report", folder, "--no-figures", "--out", out, "--json")
    assert res.exit_code == 0, res.stderr
    return json.loads(res.stdout)["tables"]


def test_partial_table_is_incomplete_and_a_wrong_cell_differs(workdir, runner):
    assert run(runner, "path", SET1).exit_code == 0  # the Lamé d = e = 25 mm row of Table 3.1 only
    assert _verdicts(runner, "outputs/set1", "rep1")["3.1"] == "incomplete"
    text = (workdir / "rep1" / "REPORT.md").read_text()
    assert "1 of 3 compared cells computed" in text
    # the same artefact with a blend length off by 1 mm (Table 3.1: Lamé 42.156 mm): differs
    art = next((workdir / "outputs").rglob("path.h5"))
    bad = workdir / "bad" / "path.h5"
    bad.parent.mkdir()
    bad.write_bytes(art.read_bytes())
    with h5py.File(bad, "r+") as f:
        j = json.loads(f.attrs["json"])
        j["blend_length_m"] += 1e-3
        f.attrs["json"] = json.dumps(j)
    assert _verdicts(runner, "bad", "rep2")["3.1"] == "differs"
