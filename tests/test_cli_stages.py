"""CLI smoke tests of the ik and modal stages, and their bad-input paths."""

from __future__ import annotations

import json

import h5py
import numpy as np
import pytest

from cli_helpers import failed_cleanly, run
from adeptsim.reference import load as reference

SET1 = "cases/thesis/set1.yaml"


def test_ik_json(workdir, runner):
    res = run(runner, "ik", SET1, "--json")
    assert res.exit_code == 0, res.stderr
    out = json.loads(res.stdout)
    assert len(out["max_joint_rate_rad_s"]) == 2 and len(out["max_joint_accel_rad_s2"]) == 2
    assert 0 < out["min_transmission"] <= 1
    with h5py.File(workdir / "outputs/set1/ik.h5") as f:
        assert f["joints/q"].shape[1] == 4
        assert f["spectrum/psd_qdd_a"].attrs["units"]
        assert "welch" in f.attrs


def test_ik_unreachable_trajectory_fails_with_time_and_position(workdir, runner):
    res = run(runner, "ik", SET1, "--set", "path.pick=[-0.175, 0.60]")
    failed_cleanly(res, "t = ", "X = (", "workspace")
    assert not any((workdir / "outputs").rglob("ik.h5"))


def test_ik_near_singular_trajectory_fails(workdir, runner):
    # pick and place close to the outer boundary: the legs nearly stretch (type I)
    res = run(runner, "ik", SET1, "--set", "path.pick=[-0.175, 0.55]", "--set", "ik.singularity_margin=0.3")
    failed_cleanly(res, "serial singularity (type I)")


def test_ik_workspace_map(workdir, runner):
    res = run(runner, "ik", SET1, "--workspace", "--grid", "41", "--json")
    assert res.exit_code == 0, res.stderr
    out = json.loads(res.stdout)
    assert out["reachable_points"] > 0
    with h5py.File(workdir / "outputs/set1/workspace-grid41.h5") as f:  # --grid is in the name
        assert f["workspace/reachable"].shape == (41, 41)


def test_modal_points_match_table_2_3(workdir, runner):
    ref = reference()["table_2_3"]
    args = ["modal", SET1, "--payload", "0", "--json"]
    for x, y in ref["points"][:2]:
        args += ["--point", f"{x},{y}"]
    res = run(runner, *args)
    assert res.exit_code == 0, res.stderr
    out = json.loads(res.stdout)
    assert out["payload_kg"] == 0.0
    assert out["points"] == ref["points"][:2]
    f = np.array(out["frequencies_hz"])
    assert f.shape == (2, 3)
    np.testing.assert_allclose(f, np.array(ref["amm"][:2]), rtol=1e-3)  # Table 2.3, AMM


def test_modal_load_gives_deflection(workdir, runner):
    res = run(runner, "modal", SET1, "--point", "0.5,0.1", "--load", "100,0", "--payload", "0", "--json")
    assert res.exit_code == 0, res.stderr
    d = np.array(json.loads(res.stdout)["deflection_m"]) * 1e6
    np.testing.assert_allclose(d[0], [15.082, -14.053], rtol=2e-3)  # Table 2.5, [0.5, 0.1]


def test_modal_default_tool_mass_is_payload(workdir, runner):
    res = run(runner, "modal", SET1, "--set", "payload=6.0", "--json")
    assert res.exit_code == 0, res.stderr
    out = json.loads(res.stdout)
    assert out["payload_kg"] == 6.0 and out["points"] == [[-0.175, 0.325]]


def test_modal_grid_and_along(workdir, runner):
    res = run(runner, "modal", SET1, "--grid", "30", "--json")
    assert res.exit_code == 0, res.stderr
    assert json.loads(res.stdout)["grid"] == [30, 30]
    res = run(runner, "modal", SET1, "--along", "--json")
    assert res.exit_code == 0, res.stderr
    band = json.loads(res.stdout)["along_band_hz"]
    assert 123 <= band[0][0] and band[0][1] <= 129  # section 4.1.1: 126 +/- 2 Hz with 100 g


@pytest.mark.parametrize("args,needles", [
    (["--point", "0.9,0.1"], ["--point 0.9,0.1", "outside the workspace"]),
    (["--point", "0.0,0.0"], ["--point 0,0"]),
    (["--point", "abc"], ["--point", "two comma-separated numbers"]),
    (["--payload", "-1"], ["--payload", ">= 0"]),
    (["--grid", "10", "--along"], ["at most one"]),
])
def test_modal_bad_input(workdir, runner, args, needles):
    res = run(runner, "modal", SET1, *args)
    failed_cleanly(res, *needles)
    assert not any((workdir / "outputs").rglob("modal.h5"))
