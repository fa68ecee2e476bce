"""The robustness run in small (issue 14): 30 random event sequences on built-in, highway and random
scenes, each flown on the emulator and audited. The full run is ``agenticswarm bench robustness``."""

from __future__ import annotations

import pytest

from benchmarks.bench_robustness import run_many

pytestmark = pytest.mark.slow


def test_thirty_random_event_sequences_fly_clean():
    rows, summary = run_many(30, seed=0, workers=2)
    failing = [(r["seed"], r["scene"], r["events"], r["problems"][:3]) for r in rows if r["problems"]]
    assert failing == []
    assert summary["constraint_violations"] == summary["unreported_repeated_work"] == 0
    assert summary["unfinished_without_derived_reason"] == summary["uavs_not_home"] == 0
    assert summary["events"] >= 30
