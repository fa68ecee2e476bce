"""The ``agenticswarm`` command line: serve | keys | plan | run | bench | eval-perception.

Each subcommand is a small function that parses its arguments, calls one service and
prints; bad input exits non-zero with a one-line reason (never a traceback).
"""

from __future__ import annotations

import argparse
import json
import subprocess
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
            f"{sum(1 for r in plan.routes if r.tasks)} UAVs, {len(plan.deferred)} deferred, makespan {plan.makespan_s:.1f} s "
            f"-> {Path(args.out) / 'plan.json'}"
        )
        for delivery in mission.deliveries:
            print(f"delivery {delivery['line']}")
        for warning in plan.warnings:
            print(f"warning: {warning}", file=sys.stderr)
    else:
        print(json.dumps(mission.to_json(), indent=2))
    return 0


def _cmd_demo(args: argparse.Namespace) -> int:
    from app.demo import run_demo

    return run_demo(args.scenario, speedup=args.speedup, keep_serving=args.keep_serving, backend=args.backend)


def _cmd_serve(args: argparse.Namespace) -> int:
    from app.main import main_serve

    return main_serve(args)


def _cmd_keys(args: argparse.Namespace) -> int:
    """``keys create | list | revoke``: API keys in the data directory's store (the token is printed once)."""
    from app.config import get_settings
    from app.services.auth import AccessControl, Role, make_configured_key
    from app.storage.security import open_security_store

    if args.action == "create" and args.settings:  # for AGENTICSWARM_API_KEYS: nothing is stored
        entry, token = make_configured_key(name=args.name, role=Role(args.role), own_missions=args.own_missions)
        print(token)
        print(f"AGENTICSWARM_API_KEYS entry: {entry.model_dump_json()}", file=sys.stderr)
        return 0
    settings = get_settings()
    store = open_security_store(settings.data_dir)
    try:
        access = AccessControl(store=store, configured=settings.api_keys)
        if args.action == "create":
            key, token = access.create(name=args.name, role=Role(args.role), own_missions=args.own_missions,
                                       created_by="cli")
            print(token)
            print(f"key {key.id} for {key.name!r} ({key.role}{', own missions only' if key.own_missions else ''}) "
                  f"stored in {settings.data_dir}; the token above is shown only this once", file=sys.stderr)
        elif args.action == "list":
            for key in access.list_keys():
                state = "revoked" if key.revoked_at else "active"
                print(f"{key.id}  {key.name:<20} {key.role:<8} {state}{'  own-missions' if key.own_missions else ''}")
        else:
            key = access.revoke(args.key_id)
            print(f"revoked key {key.id} of {key.name!r}")
    finally:
        store.close()
    return 0


def _cmd_export(args: argparse.Namespace) -> int:
    from app.services.exports import main_export

    return main_export(args)


def _cmd_run(args: argparse.Namespace) -> int:
    from app.services.scenario_run import main_run

    return main_run(args)


BENCHMARKS = ("planning", "pyvrp", "replanning", "robustness", "perception", "api", "flight", "language")
#: benchmarks that need something outside the default install (a local LLM server): by name only, not in `all`
EXTERNAL_BENCHMARKS = ("language_llm",)


def _checkout_root() -> Path:
    """The repository checkout holding the offline tools (benchmarks/, tools/): the cwd or the package's parent."""
    for root in (Path.cwd(), Path(__file__).resolve().parent.parent):
        if (root / "benchmarks").is_dir() and (root / "tools").is_dir():
            return root
    raise AgenticSwarmError("no benchmarks/ and tools/ here: run from a checkout of the repository")


def _cmd_bench(args: argparse.Namespace) -> int:
    root = _checkout_root()
    names = BENCHMARKS if args.name == "all" else (args.name,)
    status = 0
    for name in names:
        script = root / "benchmarks" / f"bench_{name}.py"
        print(f"== {name}: {script}", flush=True)
        status = subprocess.call([sys.executable, str(script), *args.extra]) or status
    return status


def _cmd_eval_perception(args: argparse.Namespace) -> int:
    """Table I is offline tooling (tools/perception/report.py), run from the checkout like a benchmark."""
    extra = [*(["--backend", args.backend] if args.backend else []), *(["--json"] if args.json else [])]
    return subprocess.call([sys.executable, "-m", "tools.perception.report", *args.dirs, *extra], cwd=_checkout_root())


def build_parser() -> tuple[argparse.ArgumentParser, dict[str, Handler]]:
    parser = argparse.ArgumentParser(prog="agenticswarm", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)
    handlers: dict[str, Handler] = {}

    p = sub.add_parser("plan", help="plan a scenario directory and write plan.json, semantic.json, occupancy.png")
    p.add_argument("scenario", help="scenario directory (scenario.json, image.png, optional semantic.json)")
    p.add_argument("--out", help="output directory; without it the planned mission is printed as JSON")
    handlers["plan"] = _cmd_plan

    p = sub.add_parser("demo", help="start the service, post a built-in scene, fly it with its events, print the report")
    p.add_argument("scenario", nargs="?", default="warehouse", help="built-in scenario name (default: warehouse)")
    p.add_argument("--speedup", type=float, help="simulated seconds per wall second (default 50; mavsdk 10)")
    p.add_argument("--backend", choices=("emulator", "mavsdk"), default="emulator",
                   help="mavsdk: simulated MAVLink vehicles flown through MAVSDK (default: emulator)")
    p.add_argument("--keep-serving", action="store_true", help="leave the service running afterwards")
    handlers["demo"] = _cmd_demo

    # --- further subcommands register here (one block each) -------------
    p = sub.add_parser("serve", help="run the HTTP API (FastAPI + uvicorn; OpenAPI at /docs)")
    p.add_argument("--host", help="bind address (default: AGENTICSWARM_HOST, 127.0.0.1)")
    p.add_argument("--port", type=int, help="port (default: AGENTICSWARM_PORT, 8000)")
    handlers["serve"] = _cmd_serve

    p = sub.add_parser("keys", help="API keys: create (prints the token once), list, revoke")
    keys = p.add_subparsers(dest="action", required=True)
    k = keys.add_parser("create", help="make a key in the data directory's store and print its token once")
    k.add_argument("--name", required=True, help="principal (reuse a name to rotate, then revoke the old key)")
    k.add_argument("--role", required=True, choices=["viewer", "operator", "admin"])
    k.add_argument("--own-missions", action="store_true", help="the key sees only missions its principal created")
    k.add_argument("--settings", action="store_true",
                   help="store nothing: print the token and its AGENTICSWARM_API_KEYS entry instead")
    keys.add_parser("list", help="stored keys (never their tokens)")
    k = keys.add_parser("revoke", help="revoke a stored key at once")
    k.add_argument("key_id")
    handlers["keys"] = _cmd_keys

    p = sub.add_parser("export", help="export a stored plan: QGroundControl .plan per UAV, or GeoJSON (never re-plans)")
    p.add_argument("source", nargs="?", metavar="PLAN",
                   help="plan.json, or the directory `agenticswarm plan DIR --out OUT` wrote it to (same as --plan)")
    p.add_argument("--plan", help="plan.json written by `agenticswarm plan DIR --out OUT` (needs the scene's georef)")
    p.add_argument("--format", choices=["qgc", "geojson"], required=True)
    p.add_argument("--out", required=True, help="output directory (<uav>.plan files or <name>.geojson)")
    p.add_argument("--firmware", choices=["px4", "ardupilot"],
                   help="autopilot flavour of the .plan files (default: each fleet entry's firmware, else px4)")
    handlers["export"] = _cmd_export

    p = sub.add_parser("run", help="plan a scenario, fly it on the emulator with its events, print the report")
    p.add_argument("scenarios", nargs="+", metavar="DIR", help="scenario directory (several with --ablation-table)")
    p.add_argument("--json", action="store_true", help="the report (or every table row) as JSON")
    p.add_argument("--ablate", choices=["capability", "path", "residual"], help="run an ablated variant (§V-D)")
    p.add_argument("--ablation-table", action="store_true", help="full system and every ablation on each DIR")
    p.add_argument("--speedup", type=float, help="simulated s per wall s (0 = as fast as possible)")
    handlers["run"] = _cmd_run

    p = sub.add_parser("eval-perception", help="run perception on scenario directories with truth.json, print Table I")
    p.add_argument("dirs", nargs="+", help="scenario directories (scenario.json, image.png, truth.json)")
    p.add_argument("--backend", choices=["classical", "sam3", "gdino_sam2"], help="overrides the setting")
    p.add_argument("--json", action="store_true", help="per-scene scores and the macro average as JSON")
    handlers["eval-perception"] = _cmd_eval_perception

    p = sub.add_parser("bench", help="run a benchmark from benchmarks/ (extra arguments go to it)")
    p.add_argument("name", choices=[*BENCHMARKS, *EXTERNAL_BENCHMARKS, "all"], help="which benchmark")
    p.add_argument("extra", nargs=argparse.REMAINDER, help="arguments for the benchmark script, e.g. --repeats 3")
    handlers["bench"] = _cmd_bench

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
