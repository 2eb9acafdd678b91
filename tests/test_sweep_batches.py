"""How a sweep cuts its cases into Dask tasks: batch sizes from measured case times, batches
that end where a group of cases sharing upstream artefacts ends, and cases ordered by group.
Pure functions, no cluster."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml

from adeptsim.study.sweep import Batches, by_upstream, check_case, group_runs
from adeptsim.study.sweep import read_sweep as load_sweep

REPO = Path(__file__).resolve().parents[1]


def test_one_case_a_task_until_a_time_is_known_then_about_the_target_seconds():
    b = Batches(seconds=0.5, max_cases=32)
    assert b.size(200, 1) == 1 and b.size(0, 1) == 0
    b.observe([0.1, 0.1])
    assert b.per_case == pytest.approx(0.1)
    assert b.size(200, 1) == 5                    # 0.5 s / 0.1 s
    b.observe([0.3])                              # running estimate: (0.1 + 0.3) / 2
    assert b.per_case == pytest.approx(0.2) and b.size(200, 1) == 2
    b.observe([None])                             # a failed task's cases have no time
    assert b.per_case == pytest.approx(0.2)
    cheap = Batches(seconds=0.5, max_cases=32)
    cheap.observe([0.001])
    assert cheap.size(10_000, 2) == 32            # at most max_cases


def test_the_last_tasks_are_small_so_that_the_threads_finish_together():
    b = Batches(seconds=0.5)
    b.observe([0.01])                             # 50 cases would make 0.5 s
    assert b.size(1000, 2) == 32
    assert b.size(40, 2) == 10                    # a quarter of what is left, with 2 threads
    assert b.size(3, 2) == 1


def test_group_runs_counts_the_cases_left_in_each_group():
    assert group_runs(list("aaabbc")) == [3, 2, 1, 2, 1, 1]
    assert group_runs([]) == []


def test_a_batch_ends_at_a_group_end_within_half_to_twice_its_size():
    b = Batches(seconds=0.5)
    b.observe([0.1])                              # 5 cases a task
    groups = [g for g in range(20) for _ in range(10)]     # 20 groups of 10 cases
    left = group_runs(groups)
    assert b.end(0, left, 1) == 10                # the whole group (10 <= 2 x 5)
    assert b.end(3, left, 1) == 10                # the rest of a group cut before
    small = group_runs([g for g in range(60) for _ in range(3)])
    assert b.end(0, small, 1) == 6                # group ends 3, 6, 9: the nearest to 5
    singles = group_runs(list(range(100)))
    assert b.end(0, singles, 1) == 5              # every case its own group: the size itself
    big = group_runs([0] * 100)
    assert b.end(0, big, 1) == 5                  # a group far longer: cut at the size
    assert b.end(98, big, 1) == 99                # never past the list; the tail one case
    walked = []
    k = 0
    while k < len(left):                          # the batches cover every case once, in order
        e = b.end(k, left, 2)
        walked.extend(range(k, e))
        k = e
    assert walked == list(range(len(left)))


def _sweep(tmp_path, data):
    p = tmp_path / "s.yaml"
    p.write_text(yaml.safe_dump(data))
    return load_sweep(p)


def test_cases_that_share_their_upstream_are_ordered_together(tmp_path):
    """payload x cycle time on set 2: the payload does not change path, profile or ik, the
    cycle time does; so the groups are the cycle times, in the order of their first case,
    and a case that does not validate (a value its law does not take; a value outside the
    schema's bounds is refused when the sweep is read) has a message and no group."""
    sweep = _sweep(tmp_path, {"base": str(REPO / "cases/thesis/set2.yaml"), "stage": "simulate",
                              "grid": {"payload": [0.5, 1.0, 2.0], "profile.cycle_time": [0.3, 0.4]}})
    checked = {c.index: check_case(sweep, c) for c in sweep.cases}
    assert all(err is None and resolved is not None for err, _, resolved in checked.values())
    groups = {i: g for i, (_, g, _) in checked.items()}
    assert all(len(g) == 2 for g in groups.values())   # simulate reads profile and ik
    cycle = {c.index: c.keys["profile.cycle_time"] for c in sweep.cases}
    assert len(set(groups.values())) == 2
    assert all((groups[i] == groups[j]) == (cycle[i] == cycle[j]) for i in groups for j in groups)
    ordered = by_upstream(list(sweep.cases), groups)
    assert [cycle[c.index] for c in ordered] == [0.3, 0.3, 0.3, 0.4, 0.4, 0.4]
    assert [c.index for c in ordered] == [0, 2, 4, 1, 3, 5]  # the sweep's order within a group
    bad = _sweep(tmp_path, {"base": str(REPO / "cases/thesis/set2.yaml"), "stage": "simulate",
                            "grid": {"profile.accel_fraction": [0.2]}})
    err, group, resolved = check_case(bad, bad.cases[0])
    assert err and "accel_fraction" in err and group == () and resolved is None


def test_a_case_whose_artefact_is_fresh_is_not_evaluated_again_without_a_row(workdir):
    """Cases run before (here in-process, as `adeptsim ik BASE --set ...` would; or finished by
    a batch that a Ctrl-C stopped) but not in the table: the sweep rebuilds their rows from
    their artefacts, starts no cluster and evaluates nothing."""
    from adeptsim.study.evaluate import evaluate
    from adeptsim.study.sweep import found_row, run_sweep
    from adeptsim.study.sweep_table import read_rows

    sweep = _sweep(workdir, {"base": "cases/thesis/set2.yaml", "stage": "ik",
                             "grid": {"profile.cycle_time": [0.35, 0.45]}})
    out_root = (workdir / "outputs").resolve()
    done = {c.index: evaluate(sweep.base_data, overrides=list(c.overrides), stage="ik", write=True,
                              out_root=out_root) for c in sweep.cases}

    def never(*a, **k):
        raise AssertionError("a case with a fresh artefact was evaluated again")

    s = run_sweep(sweep, workdir / "table", out_root=out_root, evaluator=never, workers=1)
    assert s.done == s.skipped == 2 and s.failed == 0 and s.workers == 0   # no cluster started
    rows = {r["case"]: r for r in read_rows(workdir / "table" / "sweep.csv")}
    for i, res in done.items():
        assert rows[i]["status"] == "ok" and rows[i]["artifact"] == res["artifact"]
        assert rows[i]["max_joint_rate_rad_s_0"] == res["max_joint_rate_rad_s"][0]   # the stage's metrics
        assert rows[i]["min_transmission"] == res["min_transmission"]
    # not found: another case (no artefact), or an artefact made from other inputs
    other = _sweep(workdir, {"base": "cases/thesis/set2.yaml", "stage": "ik",
                             "grid": {"profile.cycle_time": [0.4]}})
    assert found_row(other, other.cases[0], "x", out_root) is None
    changed = _sweep(workdir, {"base": "cases/thesis/set2.yaml", "stage": "ik", "options": {"workspace": True},
                               "grid": {"profile.cycle_time": [0.35]}})
    assert found_row(changed, changed.cases[0], "x", out_root) is None
