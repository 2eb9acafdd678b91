"""Issue 22, "figures and reported numbers that mislead": each figure or number shows what the
metric behind it computes (docs/metrics.md), in display units, with its band visible."""

from __future__ import annotations

import json
import re
import shutil
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from cli_helpers import run
from conftest import scratch_copy, small_sweep_table

REPO = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def sims(tmp_path_factory):
    """``simulate`` artefacts of set 1 and of damped set 2 (2 % modal damping), through the CLI."""
    with scratch_copy(tmp_path_factory, "i22") as root:
        r = CliRunner()
        out = {}
        for name, args in (("set1", ["cases/thesis/set1.yaml"]),
                           ("set2_damped", ["cases/thesis/set2.yaml", "--set", "simulation.damping_ratio=0.02"])):
            res = run(r, "simulate", *args, "--json", "-o", root / f"{name}.h5")
            assert res.exit_code == 0, res.stderr
            out[name] = (root / f"{name}.h5", json.loads(res.stdout))
        yield out


# ----------------------------------------------------------------------------- 1. settle band
def test_simulate_figure_draws_the_settle_band_where_the_metric_judges_it(sims):
    """The settling time is when |X - X_static| enters the band for good (docs/metrics.md): on
    damped set 2 the end effector rests 64 um from the place point (the static sag), 6 x the
    10 um band.  The panel that draws the band must draw a curve that is inside it after the
    settling time the figure states and outside it just before (base: the band was drawn on
    |X - X_desired|, which stays at the 64 um sag)."""
    from adeptsim.artifacts import case_data, read_artifact
    from adeptsim.plot.artifact_figures import draw_artifact

    path, m = sims["set2_damped"]
    a = read_artifact(path)
    case = case_data(a.case_yaml)
    band, tf = case["simulation"]["settle_band"], case["profile"]["cycle_time"]
    band_um, settle = 1e6 * band, m["settling_time_s"]
    assert 0 < settle < 0.2 and m["static_offset_m"] > 5 * band  # the case of the issue: sag >> band
    fig = draw_artifact(a)
    with_band = [ax for ax in fig.axes
                 if any(np.ptp(ln.get_ydata()) == 0 and np.isclose(ln.get_ydata()[0], band_um)
                        for ln in ax.get_lines() if len(ln.get_ydata()))]
    assert with_band, "no panel draws the settle band"
    for ax in with_band:
        curves = [ln for ln in ax.get_lines() if len(ln.get_xdata()) > 10 and np.ptp(ln.get_ydata()) > 0]
        assert curves
        for ln in curves:
            t, y = np.asarray(ln.get_xdata(), float), np.asarray(ln.get_ydata(), float)
            assert np.all(y[t > tf + settle + 1e-9] <= band_um * (1 + 1e-9)), ln.get_label()
            before = (t > tf) & (t < tf + settle)
            assert np.any(y[before] > band_um), ln.get_label()
    # the quantity is the deviation from the static equilibrium, computed here from the datasets
    X_static = np.asarray(a["sim/X_static"]).reshape(-1, 2)[-1]
    t_all = a["sim/t"]
    dev = 1e6 * np.linalg.norm(a["sim/X_actual"] - X_static, axis=1)
    (ln,) = [ln for ax in with_band for ln in ax.get_lines() if "static" in ln.get_label()]
    after = t_all >= tf
    np.testing.assert_allclose(ln.get_ydata()[dev[after] > 1e-3], dev[after][dev[after] > 1e-3], rtol=1e-9)


# ----------------------------------------------------------------------------- 2. PSD peaks
def _two_modes_and_ripple(rate: float = 4000.0):
    """Three forced coordinates (jerk-limited bang-bang deflections over 0.3 s, whose summed
    spectrum ripples) and two lightly damped modes at 61.3 Hz (from t = 0) and 143.7 Hz (from
    t = 0.3 s), 0.5 s at ``rate``."""
    t = np.arange(int(0.5 * rate) + 1) / rate
    f1, f2 = 61.3, 143.7
    m1 = 2e-6 * np.exp(-0.01 * 2 * np.pi * f1 * t) * np.sin(2 * np.pi * f1 * t)
    m2 = np.where(t >= 0.3, 1e-6 * np.exp(-0.005 * 2 * np.pi * f2 * (t - 0.3)) * np.sin(2 * np.pi * f2 * (t - 0.3)), 0)

    def ramp(x, w):
        return np.clip(0.5 - 0.5 * np.cos(np.pi * np.clip(x / w, 0, 1)), 0, 1)

    forced = [1e-5 * (ramp(t, 0.04) - 2 * ramp(t - ts, 0.04) + ramp(t - te, 0.04))
              for ts, te in ((0.15, 0.3), (0.13, 0.29), (0.17, 0.31))]
    return np.column_stack(forced + [m1, m2]), rate, (f1, f2)


def test_psd_peaks_are_the_resonances_ascending_and_rounded_to_the_resolution():
    from adeptsim.dynamics.metrics import psd_peaks

    q, rate, modes = _two_modes_and_ripple()
    peaks, f, _ = psd_peaks(q, rate)
    df = float(f[1] - f[0])  # 2 Hz
    assert len(peaks) == 2, peaks                       # the ripple of the forced part is not a peak
    assert peaks == sorted(peaks)
    for p, fk in zip(peaks, modes):
        assert abs(p - fk) <= df, (peaks, modes)
        assert p == round(p)                            # 2 Hz bins: whole hertz, no 62.000000000006
        assert json.dumps(p) in (f"{p:.0f}.0",)


def test_resolution_decimals():
    from adeptsim.dynamics.metrics import resolution_decimals

    assert [resolution_decimals(df) for df in (2.0, 1.0, 0.5, 0.25, 0.1, 0.05)] == [0, 0, 1, 1, 1, 2]


def test_set1_psd_peaks_are_its_natural_frequencies(sims):
    """Set 1 (0.1 kg): the resonances of q_e are the natural frequencies of the place pose
    (128.6, 152.6 Hz, modal model), each within a 2 Hz bin; no ripple of the forced response
    (base: 22, 28, 34, 40 Hz) and none within 5 Hz of the largest peak but itself."""
    from adeptsim.artifacts import read_artifact
    from adeptsim.model.modal import frequencies
    from adeptsim.spec import load_case

    path, m = sims["set1"]
    peaks = m["psd_peaks_hz"]
    assert peaks and peaks == sorted(peaks)
    a = read_artifact(path)
    f, P = a["spectrum/f"], a["spectrum/psd_q_e"]
    big = max(peaks, key=lambda p: P[int(np.argmin(np.abs(f - p)))])
    assert all(p == big or abs(p - big) > 5.0 for p in peaks), peaks
    case = load_case(REPO / "cases/thesis/set1.yaml")
    fn = np.atleast_1d(frequencies(case.robot.to_core(), np.asarray(a["sim/X_desired"])[-1], case.payload, 3))
    for p in peaks:
        assert np.min(np.abs(fn - p)) <= 2.0, (peaks, fn)
    assert all(json.dumps(p) == f"{p:.0f}.0" for p in peaks)


# ----------------------------------------------------------------------------- 6. tables of few cells
def test_a_table_of_few_computed_cells_says_so_and_ranks_nothing(sims, tmp_path):
    """One set-1 run: Table 4.4 has 1 of its 12 torque cells.  It must say how many were
    computed and that this is not enough to compare; no rank correlation on fewer than 3
    pairs, and no "nan" anywhere (base: "qualitative: see notes" and "Spearman ... nan")."""
    path, _ = sims["set1"]
    folder = tmp_path / "one"
    folder.mkdir()
    shutil.copy(path, folder / "simulate.h5")
    res = run(CliRunner(), "report", folder, "--out", tmp_path / "rep", "--no-figures")
    assert res.exit_code == 0, res.stderr
    text = (tmp_path / "rep" / "REPORT.md").read_text()
    assert "nan" not in text.lower().replace("nanometre", "")
    row = next(ln for ln in text.splitlines() if ln.startswith("| 4.4 |"))
    assert "**incomplete**" in row and "1 of 12 cells computed; not enough to compare" in row, row
    assert "Spearman" not in text


def test_spearman_needs_three_pairs():
    from adeptsim.report.tables.simulation import _spearman

    assert _spearman([1.0, 2.0], [3.0, 4.0]) is None
    assert _spearman([1.0, 2.0, 3.0], [1.0, 5.0, 9.0]) == 1.0


# ----------------------------------------------------------------------------- 7. sweep heat maps in display units
def _sweep_figures(tmp_path, monkeypatch, metric: str, value):
    """The heat map and the lines of a small in-memory sweep table (payload x cycle time x law,
    ``metric = value(payload, t_f, law)``), as matplotlib figures (drawn, not only saved)."""
    from adeptsim.plot import sweep_figures as SF
    small_sweep_table(tmp_path, metric, value)
    figs = []
    monkeypatch.setattr(SF, "_save", lambda fig, target: figs.append(fig) or target)
    SF.draw_sweep_figures(tmp_path / "sweep.h5", "payload", "profile.cycle_time", metric, tmp_path / "figures")
    for fig in figs:
        fig.canvas.draw()
    return figs


def _texts(fig) -> list[str]:
    """Every text the figure shows: tick labels, offset texts, annotations, labels, titles."""
    out = [t.get_text() for t in fig.findobj(lambda a: hasattr(a, "get_text") and a.get_visible())]
    return [t for t in out if t]


def test_sweep_heatmap_display_units(tmp_path, monkeypatch):
    """Residual vibration of ~14 µm: the colour bar says [µm], the cells read "13.7" (the
    closed form 1.37e-05 m x payload / (t_f / 0.3 s)^2 scaled by 1e6), and no text anywhere
    is a power of ten (base: cells "1.37e-05", colour bar label [m])."""
    def value(p, tf, law):
        return 1.37e-5 * p / (tf / 0.3) ** 2 * (2 if law == "bangbang" else 1)

    heat, lines = _sweep_figures(tmp_path, monkeypatch, "residual_vibration_m", value)
    bar_ax = heat.axes[-1]
    assert bar_ax.get_ylabel() == "residual vibration [µm]"
    cells = [t.get_text() for ax in heat.axes[:-1] for t in ax.texts]
    assert "13.7" in cells and "27.4" in cells                     # p = 1, t_f = 0.3 s, poly7 / bang-bang
    expected = {f"{1e6 * value(p, tf, law):.3g}" for law in ("poly7", "bangbang") for p in (0.5, 1.0, 2.0)
                for tf in (0.3, 0.4)}
    assert {float(c) for c in cells} == {float(e) for e in expected}
    assert lines.axes[0].get_ylabel() == "residual vibration [µm]"
    for fig in (heat, lines):
        bad = [t for t in _texts(fig) if re.search(r"\de[-+−]?\d", t) or "×10" in t or "1e" in t]
        assert not bad, bad


def test_sweep_heatmap_display_units_times_and_torques(tmp_path, monkeypatch):
    """Settling times below a second in ms; torques stay in N m."""
    heat, _ = _sweep_figures(tmp_path, monkeypatch, "settling_time_s", lambda p, tf, law: 0.0123 * p)
    assert heat.axes[-1].get_ylabel() == "settling time [ms]"
    assert "12.3" in [t.get_text() for ax in heat.axes[:-1] for t in ax.texts]
    heat, _ = _sweep_figures(tmp_path / "t", monkeypatch, "max_torque_nm_0", lambda p, tf, law: 42.0 * p)
    assert heat.axes[-1].get_ylabel() == "max torque, left [N m]"
    assert "42" in [t.get_text() for ax in heat.axes[:-1] for t in ax.texts]


# ----------------------------------------------------------------------------- 8. optimize residual figure
def test_optimize_residual_band_visible(tmp_path, monkeypatch):
    """``residual.png`` of an optimize study: an unshaped design that rings at 1.5 mm and a
    shaped one at 3 µm (decaying sines, in place of the designs' simulate artefacts).  The
    20 µm settle band of the case must take a visible share of the axis height (> 5 %) and be
    in the legend; the axis is logarithmic (base: linear 0-1.5 mm, the band 1.3 % of it)."""
    import yaml

    from adeptsim.plot import optimize_figures as OF
    from adeptsim.spec import Case
    from adeptsim.study.optimize_results import Results, TrialRow

    case = Case.model_validate(yaml.safe_load((REPO / "cases/optimize/adept_6kg.yaml").read_text()))
    band = float(case.simulation.settle_band)
    row = TrialRow(number=3, state="COMPLETE", params={}, metrics={"total_time": 0.5, "max_torque": 50.0},
                   constraints=[-1.0], values=[0.5])
    res = Results(objectives=["total_time"], constraint_names=["max_torque_nm"], rows=[row], best=row)
    t = np.linspace(-0.05, 1.0, 20001)
    amp = {"shaped": 3e-6, "unshaped": 1.5e-3}
    monkeypatch.setattr(OF, "_residual", lambda path: (
        t, amp[path.name] * np.abs(np.sin(2 * np.pi * 60.0 * t)) * np.exp(-np.clip(t, 0, None) / 0.5) + 1e-9))
    designs = [("best design (zv shaper)", Path("shaped"), ""), ("same design, unshaped", Path("unshaped"), "")]
    fig = OF.draw_residual(case, res, [], designs)
    ax = fig.axes[0]
    lo, hi = ax.get_ylim()
    scale = 1e6 if "µm" in ax.get_ylabel() else 1e3
    if ax.get_yscale() == "log":
        share = (np.log10(scale * band) - np.log10(lo)) / (np.log10(hi) - np.log10(lo))
    else:
        share = (scale * band - lo) / (hi - lo)
    assert share > 0.05, share
    assert ax.get_yscale() == "log", ax.get_yscale()
    legend = [tx.get_text() for tx in ax.get_legend().get_texts()]
    assert any("settle band" in tx and f"{scale * band:.3g}" in tx for tx in legend), legend
    assert "µm" in ax.get_ylabel() or "mm" in ax.get_ylabel()
    OF._save(fig, tmp_path / "residual.png")
    assert (tmp_path / "residual.png").stat().st_size > 10_000


# ----------------------------------------------------------------------------- 9. shaper sensitivity, one reference
def test_shape_sensitivity_one_reference():
    """The report's sensitivity case (set 2, bang-bang, ZV on modes 1 and 2): every point of
    the curve is the shaped residual over ONE number, the unshaped base law's residual at
    r = 1, so the curve is smallest at r = 1, where the shaper is designed to work (base:
    each point over the unshaped residual at its own r, which swings from 12 to 208 µm, and
    ZV scored worse at r = 1 than at 0.9 and 1.1)."""
    from adeptsim.spec import load_case
    from adeptsim.stages.shape_stage import sensitivity_curves

    case = load_case(REPO / "cases/thesis/set2.yaml", ["profile.law=bangbang"])
    r = [0.9, 1.0, 1.1]
    zv = sensitivity_curves(case, ["zv"], r, modes=(1, 2), space="task")["shapers"]["zv"]
    curve = np.asarray(zv.get("relative_residual", zv.get("residual_ratio")))
    assert int(np.argmin(curve)) == r.index(1.0), curve
    # one reference: the curve is the shaped residual scaled by one number, the unshaped at r = 1
    shaped, unshaped = np.asarray(zv["shaped_residual_m"]), np.asarray(zv["unshaped_residual_m"])
    np.testing.assert_allclose(curve * zv["reference_residual_m"], shaped, rtol=1e-12)
    assert zv["reference_residual_m"] == unshaped[r.index(1.0)]
    # the reference is the same run when r = 1 is not among the ratios
    other = sensitivity_curves(case, ["zv"], [0.9, 1.1], modes=(1, 2), space="task")["shapers"]["zv"]
    assert other["reference_residual_m"] == pytest.approx(zv["reference_residual_m"], rel=1e-12)
    np.testing.assert_allclose(other["relative_residual"], curve[[0, 2]], rtol=1e-12)


def test_shape_modal_ratio_closed_form():
    """Set 1, ZV on mode 1 only: the shaped / unshaped amplitude of mode 1 at the same r is the
    closed form |cos(pi r / 2)| of one undamped mode, within 0.03, wherever the unshaped base
    law excites mode 1 at all (at least 10 % of its largest amplitude over r: at r = 0.8 the
    base law's spectrum has a zero near f1 and the ratio of two vanishing amplitudes means
    nothing)."""
    from adeptsim.spec import load_case
    from adeptsim.stages.shape_stage import sensitivity_curves

    r = np.array([0.8, 0.9, 1.0, 1.1, 1.2])
    zv = sensitivity_curves(load_case(REPO / "cases/thesis/set1.yaml"), ["zv"], r, modes=(1,),
                            space="task")["shapers"]["zv"]
    mode1 = np.asarray(zv["modal_ratio"])[:, 0]
    excited = np.asarray(zv["unshaped_modal_residual_m"])[:, 0]
    ok = excited >= 0.1 * excited.max()
    assert ok.sum() >= 4 and ok[list(r).index(1.0)], excited
    np.testing.assert_allclose(mode1[ok], np.abs(np.cos(np.pi * r[ok] / 2)), atol=0.03)
