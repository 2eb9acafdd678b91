"""``adeptsim plot ARTEFACT``: one figure per stage, drawn from the artefact's own data.

Each test renders the PNG through the CLI (exit 0, a real PNG, not blank) and checks the
figure object against independent values: the curves are the artefact's datasets, t_f is the
case's cycle time (0.3 s in cases/thesis/set1.yaml), the axes carry units.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from adeptsim.artifacts import read_artifact
from cli_helpers import failed_cleanly, run
from conftest import scratch_copy

pytestmark = [pytest.mark.slow, pytest.mark.xdist_group("test_plot_cmd")]  # runs simulate, shape and fecheck once and renders 10 figures

REPO = Path(__file__).resolve().parents[1]
SET1 = "cases/thesis/set1.yaml"
TF_SET1 = 0.3  # profile.cycle_time of cases/thesis/set1.yaml
SETTLE_SET1 = 0.2  # simulation.hold_time of cases/thesis/set1.yaml


@pytest.fixture(scope="module")
def arts(tmp_path_factory):
    """Artefacts of every stage of set 1, made once through the CLI in a scratch folder."""
    with scratch_copy(tmp_path_factory, "plot") as root:
        r = CliRunner()
        for args in (["simulate", SET1], ["ik", SET1, "--workspace", "--grid", "41", "-o", "workspace.h5"],
                     ["modal", SET1, "--grid", "24", "-o", "modal_grid.h5"],
                     ["modal", SET1, "--point", "0.1,0.3", "--point", "0,0.35", "--load", "10,0", "-o", "modal_points.h5"],
                     ["modal", SET1, "--along", "-o", "modal_along.h5"]):
            res = run(r, *args)
            assert res.exit_code == 0, (args, res.stderr)
        found = {p.stem: p for p in (root / "outputs" / "set1").glob("*.h5")}
        found.update({p.stem: p for p in root.glob("*.h5")})
        yield root, found, r


def _png_ok(path: Path) -> None:
    import matplotlib.image as mpimg

    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    img = mpimg.imread(path)
    assert img.shape[0] > 300 and img.shape[1] > 500
    assert float(np.std(img[..., :3])) > 0.05  # something is drawn, not a blank canvas


def _plot(arts, name: str, *extra) -> Path:
    root, found, r = arts
    os.chdir(root)
    res = run(r, "plot", found[name], *extra)
    assert res.exit_code == 0, res.stderr
    out = Path(res.stdout.strip().removeprefix("wrote "))
    _png_ok(out)
    return out


def _fig(path: Path):
    from adeptsim.plot.artifact_figures import draw_artifact

    return draw_artifact(path)


def _lines(ax):
    return [ln for ln in ax.get_lines() if len(ln.get_xdata()) > 10]


def test_path_figure(arts):
    out = _plot(arts, "path")
    assert out == arts[1]["path"].with_suffix(".png")  # default: next to the artefact
    a = read_artifact(arts[1]["path"])
    ax = _fig(arts[1]["path"]).axes[0]
    assert "[mm]" in ax.get_xlabel() and "[mm]" in ax.get_ylabel()
    # the whole blended cycle is drawn: x spans the traverse L = 350 mm
    x = np.concatenate([ln.get_xdata() for ln in _lines(ax)])
    assert np.ptp(x) == pytest.approx(350.0, rel=1e-3)
    assert np.ptp(a["path/position"][:, 0]) == pytest.approx(0.35, rel=1e-3)


def test_profile_figure(arts, tmp_path):
    out = _plot(arts, "profile", "-o", tmp_path / "prof.png")
    assert out == tmp_path / "prof.png"
    a = read_artifact(arts[1]["profile"])
    ax_s, ax_v, ax_a = _fig(arts[1]["profile"]).axes
    assert ax_s.get_lines()[0].get_xdata()[-1] == pytest.approx(TF_SET1)
    assert "[m/s]" in ax_v.get_ylabel() and "[m/s²]" in ax_a.get_ylabel()
    speed = [ln for ln in ax_v.get_lines() if ln.get_label().startswith("‖")][0]
    assert np.array_equal(speed.get_ydata(), a["trajectory/speed"])
    # |X'| >= each component: the norm is drawn, not a component
    assert np.max(speed.get_ydata()) >= np.max(np.abs(a["trajectory/velocity"])) - 1e-12


def test_ik_figure(arts):
    _plot(arts, "ik")
    a = read_artifact(arts[1]["ik"])
    axs = _fig(arts[1]["ik"]).axes
    assert [ax.get_ylabel().split("[")[1] for ax in axs] == ["rad]", "rad/s]", "rad/s²]"]
    rates = np.column_stack([ln.get_ydata() for ln in axs[1].get_lines()])
    assert np.array_equal(rates, a["joints/qd"])


def test_workspace_figure(arts):
    _plot(arts, "workspace")
    fig = _fig(arts[1]["workspace"])
    assert "reachable" in fig.get_suptitle()


@pytest.mark.parametrize("name", ["modal_grid", "modal_points", "modal_along"])
def test_modal_figures(arts, name):
    _plot(arts, name)
    a = read_artifact(arts[1][name])
    fig = _fig(arts[1][name])
    if name == "modal_grid":
        assert len([ax for ax in fig.axes if ax.get_title().startswith("$f_")]) == 3
    elif name == "modal_points":
        heights = sorted(p.get_height() for p in fig.axes[0].patches)
        assert np.allclose(heights, np.sort(a["points/frequencies"].ravel()))
    else:
        f1 = fig.axes[0].get_lines()[0].get_ydata()
        assert np.array_equal(f1, a["along/frequencies"][:, 0])


def test_simulate_figure(arts):
    _plot(arts, "simulate")
    a = read_artifact(arts[1]["simulate"])
    ax_tau, ax_err, ax_settle, ax_qe, ax_psd = _fig(arts[1]["simulate"]).axes
    assert "[N m]" in ax_tau.get_ylabel() and "[Hz]" in ax_psd.get_xlabel()
    tau = [ln for ln in ax_tau.get_lines() if ln.get_label().startswith("τ")]
    assert np.array_equal(tau[0].get_ydata(), a["sim/tau"][:, 0])
    # t_f marked at the case's cycle time, the hold shaded up to t_f + hold_time
    vlines = [ln.get_xdata()[0] for ln in ax_tau.get_lines() if ln.get_label().startswith("$t_f$")]
    assert vlines == [pytest.approx(TF_SET1)]
    assert ax_tau.get_xlim()[1] == pytest.approx(TF_SET1 + SETTLE_SET1)
    assert any(p.get_label() == "hold at the place point" for p in ax_tau.patches)


def test_plot_refuses_bad_input(arts, tmp_path):
    root, found, r = arts
    os.chdir(root)
    foreign = tmp_path / "notes.png"
    foreign.write_text("my notes")
    assert failed_cleanly(run(r, "plot", found["ik"], "-o", foreign), "not a PNG")
    assert foreign.read_text() == "my notes"
    assert failed_cleanly(run(r, "plot", found["ik"], "-o", tmp_path / "a.pdf"), ".png")
    assert failed_cleanly(run(r, "plot", tmp_path / "missing.h5"), "not found")
    (tmp_path / "fake.h5").write_text("x")
    assert failed_cleanly(run(r, "plot", tmp_path / "fake.h5"), "HDF5")
    assert not list(tmp_path.glob("*.tmp*"))


def test_fecheck_points_figure(arts):
    root, found, r = arts
    os.chdir(root)
    res = run(r, "fecheck", SET1, "--point", "0.1,0.3", "--elements", "2", "-o", "fe_points.h5")
    assert res.exit_code == 0, res.stderr
    res = run(r, "plot", root / "fe_points.h5")
    assert res.exit_code == 0, res.stderr
    _png_ok(root / "fe_points.png")
    a = read_artifact(root / "fe_points.h5")
    ax = _fig(root / "fe_points.h5").axes[0]
    heights = sorted(p.get_height() for p in ax.patches)
    assert np.allclose(heights, np.sort(np.concatenate([a["points/fe_frequencies"][0], a["points/amm_frequencies"][0]])))


def test_shape_figure(arts):
    root, found, r = arts
    os.chdir(root)
    res = run(r, "shape", SET1, "--shaper", "zv", "--ratios", "0.9,1.1", "--mode", "1", "-o", "shape.h5")
    assert res.exit_code == 0, res.stderr
    res = run(r, "plot", root / "shape.h5")
    assert res.exit_code == 0, res.stderr
    _png_ok(root / "shape.png")
    a = read_artifact(root / "shape.h5")
    ax = _fig(root / "shape.h5").axes[0]
    total = [ln for ln in ax.get_lines() if ln.get_label() == "ZV: total residual"][0]
    assert np.array_equal(total.get_xdata(), [0.9, 1.1])
    assert np.array_equal(total.get_ydata(), a["sensitivity/zv/relative_residual"])


def test_plot_of_a_stored_artefact_lands_outside_the_store(arts):
    root, found, r = arts
    os.chdir(root)
    stored = next((root / "outputs" / ".store" / "path").glob("*.h5"))
    res = run(r, "plot", stored)
    assert res.exit_code == 0, res.stderr
    assert not list((root / "outputs" / ".store").rglob("*.png"))  # the store holds artefacts only
    _png_ok(root / f"path-{stored.stem[:12]}.png")
