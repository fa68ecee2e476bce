"""Same inputs, same plan: ``agenticswarm plan`` on every built-in scene writes a byte-identical
plan.json (timings aside) twice in one process and once more in a fresh one (issue 14). The
default stopping rule is a solution / iteration count, not wall time."""

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from app.cli import main

ROOT = Path(__file__).resolve().parent.parent
SCENES = sorted(p.name for p in (ROOT / "scenarios").iterdir() if (p / "scenario.json").is_file())


def _without_timings(value):
    if isinstance(value, dict):
        return {k: _without_timings(v) for k, v in value.items() if k not in ("timings", "timing")}
    if isinstance(value, list):
        return [_without_timings(v) for v in value]
    return value


def _plan_bytes(out: Path) -> bytes:
    return json.dumps(_without_timings(json.loads((out / "plan.json").read_text())), indent=2).encode()


@pytest.mark.parametrize("scene", SCENES)
def test_plan_json_is_byte_identical_across_runs(scene, tmp_path, monkeypatch, capsys):
    monkeypatch.delenv("AGENTICSWARM_SOLVER_STOP", raising=False)
    for k in ("first", "second"):
        assert main(["plan", str(ROOT / "scenarios" / scene), "--out", str(tmp_path / k)]) == 0
    capsys.readouterr()
    env = {k: v for k, v in os.environ.items() if not k.startswith("AGENTICSWARM_")}
    env["PYTHONHASHSEED"] = "12345"  # a different string hashing than this process: set order must not matter
    subprocess.run([sys.executable, "-m", "app.cli", "plan", str(ROOT / "scenarios" / scene), "--out",
                    str(tmp_path / "fresh")], cwd=ROOT, env=env, check=True, capture_output=True)
    first = _plan_bytes(tmp_path / "first")
    assert _plan_bytes(tmp_path / "second") == first
    assert _plan_bytes(tmp_path / "fresh") == first
