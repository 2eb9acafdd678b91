"""Figures of adeptsim.plot: every figure family renders a valid PNG from small artefacts made
through the CLI, with labelled axes, a legend and a title naming the thesis figure."""

from __future__ import annotations

import re
import shutil
import struct
import subprocess
import sys
from pathlib import Path

import pytest

from adeptsim.artifacts import read_artifact

# module-scoped fixtures: the module's tests run on one xdist worker (make test: --dist loadgroup)
pytestmark = pytest.mark.xdist_group("test_plot")

CASES = Path(__file__).resolve().parents[1] / "cases"
CH3 = "cases/thesis/chapter3.yaml"
SET1 = "cases/thesis/set1.yaml"
FAST = ["--set", "sampling.rate=2000"]
LAWS = {
    "poly7": ["--set", "profile.law=poly7"],
    "bangbang": ["--set", "profile.law=bangbang"],
    "trap4": ["--set", "profile.law=trapezoid", "--set", "profile.accel_fraction=0.25"],
    "trap8": ["--set", "profile.law=trapezoid", "--set", "profile.accel_fraction=0.125"],
}
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def _cli(runner, *args):
    from adeptsim.cli import app

    res = runner.invoke(app, [str(a) for a in args])
    assert res.exit_code == 0, (args, res.stdout, res.stderr)


@pytest.fixture(scope="module")
def arts(tmp_path_factory):
    """Small artefacts (2 kHz sampling, 25 x 25 grids), made once for the module."""
    from typer.testing import CliRunner

    runner = CliRunner()
    root = tmp_path_factory.mktemp("plot")
    shutil.copytree(CASES, root / "cases")
    a: dict = {}
    with pytest.MonkeyPatch.context() as mp:
        mp.chdir(root)
        for law, opts in LAWS.items():  # 4 laws on the Lamé path (runs path and profile too)
            _cli(runner, "ik", CH3, *FAST, *opts, "-o", f"ik_lame_{law}.h5")
        for blend in ("clothoid", "polar"):
            _cli(runner, "ik", CH3, *FAST, "--set", f"path.blend.type={blend}", "-o", f"ik_{blend}_poly7.h5")
        _cli(runner, "ik", CH3, *FAST, "--set", "profile.cycle_time=0.5", "-o", "ik_lame_tf05.h5")
        _cli(runner, "path", CH3, "--set", "path.blend.e=0.0445", "-o", "path_lame_ext.h5")
        _cli(runner, "path", CH3, "--set", "path.blend.type=clothoid", "--set", "path.blend.e=0.044",
             "-o", "path_clothoid_ext.h5")
        for m in (0, 10):
            _cli(runner, "modal", CH3, "--grid", "25", "--payload", m, "-o", f"grid_m{m}.h5")
        for blend in ("lame", "clothoid"):
            _cli(runner, "modal", SET1, *FAST, "--set", f"path.blend.type={blend}", "--along",
                 "-o", f"along_{blend}.h5")
    ik = {p.stem: read_artifact(p, "ik") for p in root.glob("ik_*.h5")}
    # the upstream profile / path artefacts of each ik run, found by their input hashes
    by_hash = {}
    for p in (root / "outputs").rglob("*.h5"):
        art = read_artifact(p)
        by_hash[(art.stage, art.identity)] = art
    profile = {k: by_hash[("profile", v.upstream["profile"])] for k, v in ik.items()}
    path = {k: by_hash[("path", v.upstream["path"])] for k, v in profile.items()}
    a.update(root=root, ik=ik, profile=profile, path=path,
             path_ext=[read_artifact(root / f"path_{b}_ext.h5", "path") for b in ("lame", "clothoid")],
             grid={m: read_artifact(root / f"grid_m{m}.h5", "modal") for m in (0, 10)},
             along=[read_artifact(root / f"along_{b}.h5", "modal") for b in ("lame", "clothoid")])
    return a


def _png_size(path: Path) -> tuple[int, int]:
    data = path.read_bytes()
    assert data[:8] == PNG_MAGIC, f"{path} is not a PNG"
    assert data[12:16] == b"IHDR"
    w, h = struct.unpack(">II", data[16:24])
    return w, h


def _check_png(path: Path, min_w: int = 500, min_h: int = 350) -> None:
    assert path.is_file()
    w, h = _png_size(path)
    assert min_w <= w <= 2500 and min_h <= h <= 2500, (w, h)
    assert path.stat().st_size > 20_000, "suspiciously small image"


def _check_figure(fig, thesis_figure: str | None) -> None:
    axes = [ax for ax in fig.axes if ax.get_label() != "<colorbar>"]
    assert axes
    for ax in axes:
        # stacked panels sharing x carry the x label on the bottom one only
        xlabel = ax.get_xlabel() or next((s.get_xlabel() for s in ax.get_shared_x_axes().get_siblings(ax)
                                          if s.get_xlabel()), "")
        assert xlabel.strip(), f"axes {ax.get_title()!r} has no x label"
        assert ax.get_ylabel().strip(), f"axes {ax.get_title()!r} has no y label"
        for label in (xlabel, ax.get_ylabel()):
            assert re.search(r"\[[^\]]+\]", label), f"label without unit: {label!r}"
    assert any(ax.get_legend() is not None for ax in axes), "no legend"
    title = fig._suptitle.get_text() if fig._suptitle is not None else ""
    if thesis_figure:
        assert f"thesis figure {thesis_figure}" in title.replace("\n", " "), title


def _ik(arts, *keys):
    return [arts["ik"][f"ik_{k}"] for k in keys]


LAME_LAWS = ("lame_poly7", "lame_bangbang", "lame_trap4", "lame_trap8")


def test_import_adeptsim_does_not_import_matplotlib():
    code = "import sys, adeptsim, adeptsim.artifacts; assert 'matplotlib' not in sys.modules"
    subprocess.run([sys.executable, "-c", code], check=True)


def test_fig_blends_and_extended(arts, tmp_path):
    from adeptsim.plot import fig_blends

    paths = [arts["path"][f"ik_{b}_poly7"] for b in ("lame", "clothoid", "polar")]
    out = fig_blends(paths, tmp_path / "f35.png")
    assert out == tmp_path / "f35.png"
    _check_png(out)
    _check_figure(fig_blends.draw(paths), "3.5")
    out = fig_blends(arts["path_ext"], tmp_path / "f36.png")
    _check_png(out)
    fig = fig_blends.draw(arts["path_ext"])
    _check_figure(fig, "3.6")
    zoom = fig.axes[1]
    assert zoom.get_aspect() == 1.0  # equal aspect, mm
    assert "mm" in zoom.get_xlabel() and "mm" in zoom.get_ylabel()


def test_fig_profiles_and_task_space(arts, tmp_path):
    from adeptsim.plot import fig_profiles, fig_task_space

    profs = [arts["profile"][f"ik_{k}"] for k in LAME_LAWS]
    _check_png(fig_profiles(profs, tmp_path / "f37.png"))
    fig = fig_profiles.draw(profs)
    _check_figure(fig, "3.7")
    labels = [t.get_text() for t in fig.axes[0].get_legend().get_texts()]
    assert labels == ["7th-degree polynomial", "Bang-bang", "Trapezoidal τ = 1/4", "Trapezoidal τ = 1/8"]
    _check_png(fig_task_space(profs, tmp_path / "f38.png"))
    fig = fig_task_space.draw(profs)
    _check_figure(fig, "3.8")
    assert "[m/s]" in fig.axes[0].get_ylabel() and "[m/s²]" in fig.axes[1].get_ylabel()


def test_fig_joint_space_and_spectra(arts, tmp_path):
    from adeptsim.plot import fig_joint_space, fig_spectra_compare

    iks = _ik(arts, *LAME_LAWS)
    _check_png(fig_joint_space(iks, tmp_path / "f311.png"))
    fig = fig_joint_space.draw(iks)
    _check_figure(fig, "3.11")
    psd_axes = [ax for ax in fig.axes if "PSD" in ax.get_ylabel()]
    assert len(psd_axes) == 2 and all(ax.get_yscale() == "log" for ax in psd_axes)
    paths = _ik(arts, "lame_poly7", "clothoid_poly7", "polar_poly7")
    _check_png(fig_spectra_compare(paths, None, tmp_path / "f314.png"))
    _check_figure(fig_spectra_compare.draw(paths, None), "3.14")
    tfs = _ik(arts, "lame_poly7", "lame_tf05")
    out = fig_spectra_compare(tfs, ["t_f = 1 s", "t_f = 0.5 s"], tmp_path / "f315.png", mark_hz=[126.9])
    _check_png(out)
    fig = fig_spectra_compare.draw(tfs, None)
    _check_figure(fig, "3.15")
    assert [t.get_text() for t in fig.axes[0].get_legend().get_texts()] == ["$t_f$ = 1 s", "$t_f$ = 0.5 s"]


def test_fig_frequency_maps_and_tool_mass(arts, tmp_path):
    from adeptsim.plot import fig_frequency_map, fig_payload

    for mode, fid in ((0, "2.10"), (2, "2.12")):
        out = fig_frequency_map(arts["grid"][0], tmp_path / f"map{mode}.png", mode=mode)
        _check_png(out)
        fig = fig_frequency_map.draw(arts["grid"][0], mode)
        _check_figure(fig, fid)
        cbars = [ax for ax in fig.axes if ax.get_label() == "<colorbar>"]
        assert len(cbars) == 1 and "[Hz]" in cbars[0].get_ylabel()
        assert fig.axes[0].get_aspect() == 1.0
    grids = [arts["grid"][10], arts["grid"][0]]  # sorted by tool mass inside
    _check_png(fig_payload(grids, tmp_path / "f213.png"))
    fig = fig_payload.draw(grids)
    _check_figure(fig, "2.13")
    assert "0 kg" in fig.axes[0].get_title()


def test_fig_frequencies_along(arts, tmp_path):
    from adeptsim.plot import fig_frequencies_along

    _check_png(fig_frequencies_along(arts["along"], None, tmp_path / "f42.png"))
    fig = fig_frequencies_along.draw(arts["along"], None)
    _check_figure(fig, "4.2")  # set1: 100 g payload
    assert len(fig.axes) == 3
    assert [ax.get_ylabel() for ax in fig.axes] == ["$f_1$ [Hz]", "$f_2$ [Hz]", "$f_3$ [Hz]"]
    legend = [t.get_text() for t in fig.axes[0].get_legend().get_texts()]
    assert legend[0].startswith("Lamé: ") and legend[1].startswith("Clothoid pair: ")


def test_registry_and_determinism(arts, tmp_path):
    from adeptsim.plot import FIGURE_INPUTS, FIGURES

    assert set(FIGURES) == set(FIGURE_INPUTS)
    assert all(re.fullmatch(r"fig_\d_\d+", k) for k in FIGURES)
    assert all(callable(f) and callable(f.draw) for f in FIGURES.values())
    a = FIGURES["fig_2_11"](arts["grid"][0], tmp_path / "a.png")
    b = FIGURES["fig_2_11"](arts["grid"][0].path, tmp_path / "b.png")  # a path works as well
    assert a.read_bytes() == b.read_bytes()
    _check_figure(FIGURES["fig_3_16"].draw(_ik(arts, "lame_poly7", "lame_tf05"), None), "3.16")


def test_wrong_artefacts_are_refused(arts, tmp_path):
    from adeptsim.plot import fig_blends, fig_frequencies_along, fig_frequency_map

    with pytest.raises(ValueError, match="expected a 'path' artefact"):
        fig_blends([arts["ik"]["ik_lame_poly7"]], tmp_path / "x.png")
    with pytest.raises(ValueError, match="--grid"):
        fig_frequency_map(arts["along"][0], tmp_path / "x.png")
    with pytest.raises(ValueError, match="--along"):
        fig_frequencies_along([arts["grid"][0]], None, tmp_path / "x.png")
    with pytest.raises(ValueError, match="labels"):
        fig_frequencies_along(arts["along"], ["only one"], tmp_path / "x.png")
    assert not (tmp_path / "x.png").exists()
