"""The ``agenticswarm`` command line: serve | plan | run | bench | eval-perception.

Each subcommand is a small function that parses its arguments, calls one service and
prints; bad input exits non-zero with a one-line reason (never a traceback).
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Callable, Sequence
from pathlib import Path

from app.errors import AgenticSwarmError

Handler = Callable[[argparse.Namespace], int]


def _cmd_plan(args: argparse.Namespace) -> int:
    from app.services.pipeline import plan_scenario, write_plan_outputs

    mission = plan_scenario(args.scenario)
    if args.out:
        write_plan_outputs(mission, Path(args.out))
        plan = mission.plan
        print(
            f"planned {sum(len(r.tasks) for r in plan.routes)} of {len(mission.tasks)} tasks on "
            f"{len(plan.routes)} UAVs, {len(plan.deferred)} deferred, makespan {plan.makespan_s:.1f} s "
            f"-> {Path(args.out) / 'plan.json'}"
        )
    else:
        print(json.dumps(mission.to_json(), indent=2))
    return 0


def build_parser() -> tuple[argparse.ArgumentParser, dict[str, Handler]]:
    parser = argparse.ArgumentParser(prog="agenticswarm", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)
    handlers: dict[str, Handler] = {}

    p = sub.add_parser("plan", help="plan a scenario directory and write plan.json, semantic.json, occupancy.png")
    p.add_argument("scenario", help="scenario directory (scenario.json, image.png, optional semantic.json)")
    p.add_argument("--out", help="output directory; without it the planned mission is printed as JSON")
    handlers["plan"] = _cmd_plan

    # --- further subcommands register here (one block each) -------------
    p = sub.add_parser("eval-perception", help="run perception on scenario directories with truth.json, print Table I")
    p.add_argument("dirs", nargs="+", help="scenario directories (scenario.json, image.png, truth.json)")
    p.add_argument("--backend", choices=["classical", "sam3", "gdino_sam2"], help="overrides the setting")
    p.add_argument("--json", action="store_true", help="per-scene scores and the macro average as JSON")
    handlers["eval-perception"] = lambda a: __import__("app.perception.report", fromlist=["main_eval"]).main_eval(
        a.dirs, backend=a.backend, as_json=a.json
    )

    return parser, handlers


def main(argv: Sequence[str] | None = None) -> int:
    parser, handlers = build_parser()
    args = parser.parse_args(argv)
    try:
        return handlers[args.command](args)
    except AgenticSwarmError as exc:
        print(f"agenticswarm {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        return 130


if __name__ == "__main__":
    sys.exit(main())
