"""Residual-replanning benchmark: the built-in scenarios through the full system N times
(report figures, per-event replanning latency median / worst), then the §V-D ablation table.

    /tmp/venv/bin/python benchmarks/bench_replanning.py [--runs N] [--no-ablations] [DIR ...]
"""

from __future__ import annotations

import argparse
import statistics
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:  # run as a script from the checkout: its `app` package
    sys.path.insert(0, str(ROOT))

from app.services.scenario_run import ablation_rows, format_table, run_scenario


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("dirs", nargs="*")
    parser.add_argument("--runs", type=int, default=3)
    parser.add_argument("--no-ablations", action="store_true")
    args = parser.parse_args(argv)
    dirs = args.dirs or sorted(str(p) for p in (ROOT / "scenarios").iterdir() if (p / "scenario.json").is_file())
    latencies: list[float] = []
    reports = []
    for directory in dirs:
        for _ in range(args.runs):
            report = run_scenario(directory)
            latencies.extend(report.replan_latency_s)
        reports.append(report)
    print(f"full system, last of {args.runs} runs per scenario:")
    print(format_table(reports))
    if latencies:
        print(f"\nreplanning latency over {len(latencies)} events: median {statistics.median(latencies):.3f} s, "
              f"worst {max(latencies):.3f} s")
    if not args.no_ablations:
        print("\nablations (§V-D):")
        print(format_table(ablation_rows(dirs)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
