"""What a person reads: --version, flags shown as flags in every --help, metrics with units
and sensible digits when --json is not given (issue 13)."""

from __future__ import annotations

import importlib.metadata

import pytest
from typer.testing import CliRunner

from adeptsim.cli import app
from adeptsim.cli.human import format_metrics, format_value, number
from cli_helpers import run


# The inputs are realistic values taken from adeptsim's output; what is checked is only the
# formatting (3 significant digits, one scale per group), which the expected text follows by hand.
@pytest.mark.parametrize("key, value, text", [
    ("dt_s", 4.999999999999449e-05, "50 us"),                       # the 50 us step, float noise dropped
    ("settling_time_s", None, "not within the window"),
    ("settling_time_s", 0.0, "inside the band from t_f on"),
    ("max_torque_nm", [35.75675310611202, 28.80740236677864], "35.8, 28.8 N m"),
    ("total_length_m", 0.38431241425157925, "384 mm"),
    ("max_deflection_m", 4.651097707819745e-05, "46.5 um"),
    ("psd_peaks_hz", [128.0000000000141, 22.000000000002423, 1920.49], "128, 22, 1920 Hz"),
    ("max_accel_m_s2", 86.49318509138234, "86.5 m/s^2"),
    ("max_joint_rate_rad_s", [11.979832370254115, 0.5], "12.0, 0.5 rad/s"),  # one scale per group
    ("n_steps", 10000, "10000"),
    ("payload_kg", 6.0, "6 kg"),
    ("direct", True, "yes"),
])
def test_metric_text(key, value, text):
    label, shown = format_value(key, value)
    assert shown == text
    assert label == LABELS.get(key, key)


LABELS = {"dt_s": "dt", "settling_time_s": "settling_time", "max_torque_nm": "max_torque",
          "total_length_m": "total_length", "max_deflection_m": "max_deflection", "psd_peaks_hz": "psd_peaks",
          "max_accel_m_s2": "max_accel", "max_joint_rate_rad_s": "max_joint_rate", "payload_kg": "payload"}


def test_numbers_keep_three_significant_digits_without_exponents():
    assert [number(x) for x in (1920.488, 0.0345, 2.802278, 0.001234, -0.5)] == \
        ["1920", "0.0345", "2.8", "0.00123", "-0.5"]
    assert number(1.5e-7) == "1.50e-07" and number(3.2e8) == "3.20e+08"


def test_metrics_are_aligned_and_tables_spelled_out():
    lines = format_metrics({"payload_kg": 0.1, "along_band_hz": [[124.0, 129.0, 127.0, 2.34]],
                            "along_band_columns": ["min", "max", "mean", "half_range"]})
    assert lines == ["  payload        0.1 kg", "  along_band[0]  min 124, max 129, mean 127, half_range 2.34 Hz"]


def test_version_flag_matches_the_installed_distribution():
    res = CliRunner().invoke(app, ["--version"])
    assert res.exit_code == 0
    assert res.stdout.strip() == f"adeptsim {importlib.metadata.version('adeptsim')}"


def test_every_help_shows_flags_as_flags():
    r = CliRunner()
    top = r.invoke(app, ["--help"])
    assert top.exit_code == 0 and "--version" in top.stdout
    commands = [ln.split()[0] for ln in top.stdout.split("Commands:")[1].splitlines() if ln.strip()]
    assert {"path", "simulate", "plot", "report"} <= set(commands)
    for c in commands:
        res = r.invoke(app, [c, "--help"])
        assert res.exit_code == 0, (c, res.stderr)
        assert "<bool>" not in res.stdout, (c, res.stdout)
    sim = r.invoke(app, ["simulate", "--help"]).stdout
    assert "--json " in sim and "--set KEY=VALUE" in sim


def test_stage_prints_units_without_json(workdir, runner):
    res = run(runner, "path", "cases/thesis/set1.yaml")
    assert res.exit_code == 0, res.stderr
    lines = res.stdout.splitlines()
    assert lines[0].startswith("wrote ") and lines[0].endswith("path.h5")
    # L_total = 0.4 - 2 * 0.05 + 2 * 0.042156 m (two Lame corners replace 2 x 50 mm of legs)
    assert "  total_length  384 mm" in lines
    assert "  blend_length  42.2 mm" in lines


def test_nested_metrics_one_line_per_leaf():
    lines = format_metrics({"shapers": {"zv": {"residual_ratio": [0.125, 0.0631], "shaper_duration_s": 0.00389}}})
    assert lines == ["  shapers.zv.residual_ratio   0.125, 0.063", "  shapers.zv.shaper_duration  3.89 ms"]


def test_progress_without_a_terminal(capsys, monkeypatch):
    from adeptsim.cli.progress import ProgressBar

    monkeypatch.delenv("ADEPTSIM_PROGRESS", raising=False)
    with ProgressBar("quiet") as bar:  # a stage's bar: nothing in a log
        for i in range(50):
            bar(i / 49)
    with ProgressBar("reproduce", lines=True) as bar:  # a long job: one line per tenth
        for i in range(75):
            bar((i + 1) / 75, note=f"{i + 1}/75 runs done")
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 10 and all(ln.startswith("adeptsim: reproduce ") for ln in err)
    assert err[-1].split()[2] == "100%" and err[-1].endswith("75/75 runs done")
