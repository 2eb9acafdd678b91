"""Chapter-4 simulation figures (adeptsim.plot.sim): every figure function renders a
PNG from quickly computed ``simulate`` artefacts, with units on every axis, a legend and a
title naming the thesis figure; SIM_FIGURES covers figures 4.3-4.8 and 4.10-4.18; the report
picks each set's runs out of an index and embeds the figures next to their tables."""

from __future__ import annotations

import re
import shutil
import struct
from pathlib import Path

import pytest

from adeptsim.artifacts import read_artifact

# module-scoped fixtures: the module's tests run on one xdist worker (make test: --dist loadgroup)
pytestmark = pytest.mark.xdist_group("test_plot_sim")

CASES = Path(__file__).resolve().parents[1] / "cases"
SET1, SET2, SET4 = "cases/thesis/set1.yaml", "cases/thesis/set2.yaml", "cases/thesis/set4.yaml"
# a shorter hold window keeps each run under half a second; the figures do not depend on it
FAST = ["--set", "sampling.rate=2000", "--set", "simulation.hold_time=0.05"]
PATHS = {"lame": [], "clothoid": ["--set", "path.blend.type=clothoid"], "polar": ["--set", "path.blend.type=polar"]}
LAWS = {
    "poly7": ["--set", "profile.law=poly7"],
    "bangbang": ["--set", "profile.law=bangbang"],
    "trapezoid_1_4": ["--set", "profile.law=trapezoid", "--set", "profile.accel_fraction=0.25"],
    "trapezoid_1_8": ["--set", "profile.law=trapezoid", "--set", "profile.accel_fraction=0.125"],
}
SIM_IDS = {f"fig_4_{n}" for n in (3, 4, 5, 6, 7, 8, 10, 11, 12, 13, 14, 15, 16, 17, 18)}
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def _cli(runner, *args):
    from adeptsim.cli import app

    res = runner.invoke(app, [str(a) for a in args])
    assert res.exit_code == 0, (args, res.stdout, res.stderr)


@pytest.fixture(scope="module")
def sims(tmp_path_factory):
    """Set 1 (3 paths x 4 laws), one set-1 ``modal --along`` run and the poly7 runs of set 4's
    Lamé paths (d = e = 25 mm from set 2, e = 175 mm from set 4); made once, ~7 s."""
    from typer.testing import CliRunner

    runner = CliRunner()
    root = tmp_path_factory.mktemp("plot_sim")
    shutil.copytree(CASES, root / "cases")
    with pytest.MonkeyPatch.context() as mp:
        mp.chdir(root)
        for p, popts in PATHS.items():
            for law, lopts in LAWS.items():
                _cli(runner, "simulate", SET1, *FAST, *popts, *lopts, "-o", f"set1/{p}_{law}.h5")
        _cli(runner, "modal", SET1, "--set", "sampling.rate=2000", "--along", "-o", "set1/along_lame.h5")
        _cli(runner, "simulate", SET2, *FAST, "-o", "set4/lame_poly7.h5")
        _cli(runner, "simulate", SET4, *FAST, "--set", "path.blend.e=0.175", "-o", "set4/lame_ext_poly7.h5")
    set1 = {(p, law): read_artifact(root / "set1" / f"{p}_{law}.h5", "simulate") for p in PATHS for law in LAWS}
    return {"root": root, "set1": set1, "all12": list(set1.values()),
            "along": read_artifact(root / "set1" / "along_lame.h5", "modal"),
            "set4": [read_artifact(root / "set4" / f"{n}.h5", "simulate") for n in ("lame_poly7", "lame_ext_poly7")]}


def _small(sims) -> list:
    """4 runs: every law once and every path at least once (enough to exercise both legend keys)."""
    s = sims["set1"]
    return [s[("lame", "poly7")], s[("clothoid", "bangbang")], s[("polar", "trapezoid_1_4")],
            s[("lame", "trapezoid_1_8")]]


# ----------------------------------------------------------------------------- checks
def _save(fig, out: Path) -> Path:
    """Save a figure drawn by a figure function's ``.draw`` as the function itself would (the
    tests inspect that same figure instead of drawing it a second time)."""
    from adeptsim.plot.common import save

    return save(fig, out)


def _check_png(path: Path) -> None:
    data = path.read_bytes()
    assert data[:8] == PNG_MAGIC and data[12:16] == b"IHDR", f"{path} is not a PNG"
    w, h = struct.unpack(">II", data[16:24])
    assert 600 <= w <= 2500 and 500 <= h <= 2500, (w, h)
    assert path.stat().st_size > 30_000, "suspiciously small image"


def _legend_texts(fig) -> list[str]:
    return [t.get_text() for leg in fig.legends for t in leg.get_texts()]


def _check_figure(fig, thesis_figure: str | None) -> None:
    axes = [ax for ax in fig.axes if ax.get_label() != "<colorbar>"]
    assert axes
    for ax in axes:
        assert ax.lines, f"axes {ax.get_title()!r} is empty"
        # stacked panels sharing x carry the x label on the bottom one only
        xlabel = ax.get_xlabel() or next((s.get_xlabel() for s in ax.get_shared_x_axes().get_siblings(ax)
                                          if s.get_xlabel()), "")
        for label in (xlabel, ax.get_ylabel()):
            assert re.search(r"\[[^\]]+\]", label), f"axes {ax.get_title()!r}: label without unit: {label!r}"
    # one figure legend below the panels (one column per key), never over a curve
    assert len(fig.legends) == 1, "expected one figure legend"
    texts = [t for t in _legend_texts(fig) if t]
    assert len(texts) >= 3 and "marks" in texts, texts
    title = fig._suptitle.get_text().replace("\n", " ") if fig._suptitle is not None else ""
    if thesis_figure:
        assert f"thesis figure {thesis_figure}" in title, title


def _check_keys(fig, laws: int, paths: int) -> None:
    texts = _legend_texts(fig)
    assert sum(t in texts for t in ("7th-degree polynomial", "Bang-bang", "Trapezoidal τ = 1/4",
                                    "Trapezoidal τ = 1/8")) == laws, texts
    assert sum(t in texts for t in ("Lamé", "Clothoid pair", "Polar polynomial")) == paths, texts


# ----------------------------------------------------------------------------- figure functions
def test_task_space_and_position(sims, tmp_path):
    from adeptsim.plot.sim.motion import fig_sim_position, fig_sim_task_space

    arts = _small(sims)
    out = fig_sim_task_space(arts, tmp_path / "ts.png")
    assert out == tmp_path / "ts.png"
    _check_png(out)
    fig = fig_sim_task_space.draw(arts)
    _check_figure(fig, "4.3")  # chosen from payload 100 g and t_f = 0.3 s
    _check_keys(fig, laws=4, paths=3)
    assert "[m/s]" in fig.axes[0].get_ylabel() and "[m/s²]" in fig.axes[1].get_ylabel()
    assert "(4 runs)" in fig._suptitle.get_text().replace("\n", " ")
    fig = fig_sim_position.draw(arts, figure="4.16")
    _check_png(_save(fig, tmp_path / "pos.png"))
    _check_figure(fig, "4.16")
    assert fig.axes[0].get_aspect() == 1.0  # the path near the place point is drawn to scale
    assert "[µm]" in fig.axes[1].get_ylabel()  # 100 g: errors below 2 mm are in µm


def test_torques_and_elastic(sims, tmp_path):
    from adeptsim.plot.sim.elastic import fig_sim_elastic
    from adeptsim.plot.sim.torques import fig_sim_torques

    arts = _small(sims)
    fig = fig_sim_torques.draw(arts)
    _check_png(_save(fig, tmp_path / "tau.png"))
    _check_figure(fig, "4.4")
    assert [ax.get_ylabel() for ax in fig.axes] == [r"$\tau_{11}$ [N m]", r"$\tau_{21}$ [N m]"]
    assert "jump of the desired acceleration (law colour)" in _legend_texts(fig)  # bang-bang, trapezoids
    for kind, fid in (("bending", "4.5"), ("axial", "4.6")):
        fig = fig_sim_elastic.draw(arts, kind=kind)
        _check_png(_save(fig, tmp_path / f"{kind}.png"))
        _check_figure(fig, fid)
        assert len(fig.axes) == 2 and all(ax.get_ylabel() == "modal amplitude [µm]" for ax in fig.axes)
    fig = fig_sim_elastic.draw(arts, kind="both", modes=(0, 1))
    _check_figure(fig, None)
    assert len(fig.axes) == 4


def test_spectra_and_error_norms(sims, tmp_path):
    from adeptsim.plot.sim.error_norms import fig_sim_error_norms
    from adeptsim.plot.sim.spectra import fig_sim_spectra

    arts = _small(sims)
    _check_png(fig_sim_spectra(arts, tmp_path / "psd.png", modal=sims["along"]))
    fig = fig_sim_spectra.draw(arts, modal=sims["along"], mark_hz=[126.0])
    _check_figure(fig, "4.7")
    ax = fig.axes[0]
    assert ax.get_yscale() == "log" and ax.get_xlim() == (0.0, 700.0)
    texts = _legend_texts(fig)
    assert any(t.startswith("$f_1$ along the cycle: ") for t in texts)  # band shaded from modal --along
    assert "natural frequencies (given)" in texts
    fig = fig_sim_error_norms.draw(arts)
    _check_png(_save(fig, tmp_path / "err.png"))
    _check_figure(fig, "4.8")
    assert len(fig.axes) == 4 and all(ax.get_yscale() == "log" for ax in fig.axes)
    assert any(t.startswith("settle band") for t in _legend_texts(fig))


def test_blends_compare(sims, tmp_path):
    from adeptsim.plot.sim.blends import fig_sim_blends_compare

    arts = sims["set4"]
    _check_png(fig_sim_blends_compare(arts, tmp_path / "ext.png"))
    fig = fig_sim_blends_compare.draw(arts, fmax=300.0)
    _check_figure(fig, "4.18")
    assert fig.axes[0].get_xlabel() == "x [mm]" and fig.axes[-1].get_xlim() == (0.0, 300.0)
    texts = _legend_texts(fig)
    assert any(t.startswith("Lamé (d = e = 25 mm): length ") for t in texts), texts
    assert any(t.startswith("Lamé (d = 25 mm, e = 175 mm): length ") for t in texts), texts
    with pytest.raises(ValueError, match="profile.law = 'bangbang'"):
        fig_sim_blends_compare(arts, tmp_path / "x.png", law="bangbang")
    assert not (tmp_path / "x.png").exists()


def test_wrong_input_is_refused(sims, tmp_path):
    from adeptsim.plot.sim.elastic import fig_sim_elastic
    from adeptsim.plot.sim.motion import fig_sim_task_space
    from adeptsim.plot.sim.spectra import fig_sim_spectra

    with pytest.raises(ValueError, match="expected a 'simulate' artefact"):
        fig_sim_task_space([sims["along"]], tmp_path / "x.png")
    with pytest.raises(ValueError, match="kind"):
        fig_sim_elastic(sims["all12"][:1], tmp_path / "x.png", kind="torsion")
    with pytest.raises(ValueError, match="expected a 'modal' artefact"):
        fig_sim_spectra(sims["all12"][:1], tmp_path / "x.png", modal=sims["set4"][0])
    with pytest.raises(ValueError, match="no 'simulate' artefact"):
        fig_sim_task_space([], tmp_path / "x.png")
    assert not (tmp_path / "x.png").exists()


# ----------------------------------------------------------------------------- registry
def test_registry_covers_the_simulation_figures(sims, tmp_path):
    from adeptsim.plot.registry import FIGURES, SIM_FIGURE_INPUTS, SIM_FIGURES

    assert set(SIM_FIGURES) == SIM_IDS == set(SIM_FIGURE_INPUTS)
    assert not set(SIM_FIGURES) & set(FIGURES)  # 4.2 and 4.9 are in FIGURES (modal_figures.py)
    assert all(callable(f) and callable(f.draw) for f in SIM_FIGURES.values())
    arts = sims["all12"][:2]  # any simulate runs: the preset names the thesis figure
    for fid in sorted(SIM_IDS - {"fig_4_18"}):
        fig = SIM_FIGURES[fid].draw(arts)
        _check_figure(fig, fid[4:].replace("_", "."))
    _check_figure(SIM_FIGURES["fig_4_18"].draw(sims["set4"]), "4.18")
    a = SIM_FIGURES["fig_4_4"](arts, tmp_path / "a.png")
    b = SIM_FIGURES["fig_4_4"]([x.path for x in arts], tmp_path / "b.png")  # paths work as well
    assert a.read_bytes() == b.read_bytes()  # deterministic


# ----------------------------------------------------------------------------- report
def _fake_index(sims):
    """An index whose entries claim to be sets 1-4, to test the selection without 48 runs."""
    import yaml

    from adeptsim.report.index import Entry, Index

    entries = []
    for study, paths in (("set2", ("lame", "clothoid", "polar")), ("set4", ("lame", "clothoid", "lame_ext",
                                                                            "clothoid_ext"))):
        for i, p in enumerate(paths):
            for law in LAWS:
                art = sims["set1"][(("lame", "clothoid", "polar")[i % 3], law)]
                entries.append(Entry(art, yaml.safe_load(art.case_yaml), p, law, (study,)))
    return Index(entries)


def case_law(art) -> str:
    import yaml

    return yaml.safe_load(art.case_yaml)["profile"]["law"]


def test_selection_per_set(sims):
    from adeptsim.report.figures import SIM_SELECTION, _select_sim
    from adeptsim.report.index import build_index

    assert set(SIM_SELECTION) == SIM_IDS
    sel = _select_sim(build_index([sims["root"] / "set1"]))
    assert set(sel) == {f"fig_4_{n}" for n in range(3, 9)}
    assert all(len(arts) == 12 for arts, _ in sel.values())
    assert [a.path for a in sel["fig_4_7"][1]["modal"]] == [sims["along"].path]
    assert "modal" not in sel["fig_4_3"][1]
    sel = _select_sim(_fake_index(sims))
    assert set(sel) == {f"fig_4_{n}" for n in range(10, 16)} | {"fig_4_18"}  # no set 3 runs
    assert len(sel["fig_4_18"][0]) == 4  # poly7 on the four paths of section 4.4
    assert {case_law(a) for a in sel["fig_4_18"][0]} == {"poly7"}


@pytest.mark.slow  # the whole report with all of set 1's figures drawn from 12 runs (make test-slow)
def test_report_embeds_the_set1_figures(sims, tmp_path):
    from adeptsim.report.build import build_tables, write_report
    from adeptsim.report.index import build_index

    summary = write_report([sims["root"] / "set1"], tmp_path / "rep")
    set1_ids = {f"fig_4_{n}" for n in range(3, 9)}
    assert set1_ids <= set(summary["figures"])
    text = (tmp_path / "rep" / "REPORT.md").read_text()
    where = {}
    for sec in re.split(r"^### ", text, flags=re.M):
        head = sec.split("\n", 1)[0].split(":")[0]
        for fid in re.findall(r"!\[(fig_\d_\d+)\]\(figures/\1\.png\)", sec):
            where[fid] = head
    # each figure sits in the section of the table that lists it (report/tables/), all in set 1's tables
    owner = {fid: f"Table {t.id}" for t in build_tables(build_index([sims["root"] / "set1"])) for fid in t.figures}
    assert set(where) == set1_ids, where
    assert all(where[fid] == owner[fid] for fid in where), (where, owner)
    assert {where[fid] for fid in where} <= {"Table 4.2", "Table 4.3", "Table 4.4", "Table 4.5"}
    for fid in where:
        _check_png(tmp_path / "rep" / "figures" / f"{fid}.png")
    assert "## Other figures" not in text
