"""Helpers of the CLI tests: invoke the app, check a clean one-line failure."""

from __future__ import annotations

from adeptsim.cli import app


def run(runner, *args):
    return runner.invoke(app, [str(a) for a in args])


def failed_cleanly(res, *needles):
    """Exit code 2, exactly one ``error:`` line (the last), no traceback, every needle in it."""
    assert res.exit_code == 2, (res.exit_code, res.stdout, res.stderr)
    lines = res.stderr.strip().splitlines()
    errors = [ln for ln in lines if "error:" in ln]
    assert len(errors) == 1 and lines[-1] == errors[0] and "Traceback" not in res.stderr, lines
    err = errors[0]
    for n in needles:
        assert n in err, (n, err)
    return True
