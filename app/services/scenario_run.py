"""``agenticswarm run``: plan a scenario directory, fly it on the emulator with its events, report.

Also the §V-D ablation table: the same inputs through the full system and each ablated variant.
"""

from __future__ import annotations

import argparse
import asyncio
import json
from pathlib import Path
from typing import Any

from app.config import Settings, get_settings
from app.domain.events import Event
from app.domain.plan import Plan
from app.errors import InputError, PlanningError
from app.execution.report import ExecutionReport
from app.execution.supervisor import ABLATION_OVERRIDES, Ablation, ExecutionSupervisor, MissionContext
from app.fleet.backend import FleetBackend
from app.fleet.emulator import MissionEmulator
from app.mission.grounding import delivery_lines, ground_mission
from app.perception.occupancy import semantic_to_grid
from app.services.backends import backends_for
from app.services.pipeline import build_grids, plan_tasks, planner_config, scene_mission, scene_semantic_map
from app.services.scenarios import load_scenario

VARIANTS: tuple[str | None, ...] = (None, "capability", "path", "residual")


async def execute_scenario(
    directory: str | Path, *, settings: Settings | None = None, ablation: Ablation | None = None,
    speedup: float | None = None, backend: FleetBackend | None = None, events: list[Event] | None = None,
) -> ExecutionReport:
    """Plan, execute with the scenario's scheduled events (or ``events``), and report: on the emulator, or
    on ``backend`` (e.g. a MAVSDK backend; its owner closes it)."""
    settings = settings or get_settings()
    if ablation is not None and ablation not in ABLATION_OVERRIDES:
        raise InputError(f"unknown ablation {ablation!r} (choose from {sorted(ABLATION_OVERRIDES)})")
    loaded = load_scenario(directory)
    scenario = loaded.scenario
    semantic_map = scene_semantic_map(loaded, settings)
    spec = scene_mission(loaded, settings, semantic_map)
    raw = semantic_to_grid(semantic_map, shape=loaded.grid_shape, meters_per_pixel=scenario.meters_per_pixel,
                           avoid=spec.avoid)
    grids = build_grids(raw, settings)
    grounded = ground_mission(spec, semantic_map, fleet=scenario.fleet, shape=loaded.grid_shape,
                              meters_per_pixel=scenario.meters_per_pixel, max_leaves=settings.max_leaf_tasks)
    overrides = dict(ABLATION_OVERRIDES.get(ablation or "", {}))
    try:
        outcome, violations = plan_tasks(name=scenario.name, fleet=scenario.fleet, tasks=grounded.tasks, grids=grids,
                                         settings=settings, config_overrides=overrides)
    except RuntimeError as exc:  # an ablated planner can produce unschedulable routes
        raise PlanningError(f"no executable plan: {exc}") from None
    gated = ablation not in ("capability", "path")
    if violations and gated:
        raise PlanningError("the planned routes failed validation: " + "; ".join(str(v) for v in violations[:5]))
    context = MissionContext(name=scenario.name, semantic_map=semantic_map, shape=loaded.grid_shape,
                             meters_per_pixel=scenario.meters_per_pixel, grids=grids, fleet=scenario.fleet,
                             tasks=list(grounded.tasks), planner=planner_config(settings),
                             interpreter=backends_for(settings).interpreter)
    backend = backend or MissionEmulator(scenario.fleet, step_s=settings.emulator_step_s,
                                         telemetry_period_s=settings.telemetry_period_s,
                                         speedup=settings.emulator_speedup if speedup is None else speedup)
    supervisor = ExecutionSupervisor(context, backend, settings=settings, ablation=ablation)
    report = await supervisor.run(outcome.plan, fleet=scenario.fleet, tasks=grounded.tasks,
                                  events=scenario.events if events is None else events)
    report.initial_plan_valid = not violations
    # a delivery of several things: how many of those asked were delivered, and what became of the others
    for line in delivery_lines(grounded.deliveries, Plan(), done=supervisor.state.completed, reasons=report.unfinished):
        report.notes.append(f"delivered {line['line']}")
    return report


def run_scenario(directory: str | Path, **kwargs: Any) -> ExecutionReport:
    """Synchronous :func:`execute_scenario` (CLI, benchmarks)."""
    return asyncio.run(execute_scenario(directory, **kwargs))


TABLE_COLUMNS = (
    ("tasks", lambda r: f"{r.tasks_completed}/{r.tasks_total}"),
    ("affected", lambda r: f"{r.affected_tasks_recovered}/{r.affected_tasks}" if r.affected_tasks else "--"),
    ("inserted", lambda r: f"{r.inserted_tasks_completed}/{r.inserted_tasks}" if r.inserted_tasks else "--"),
    ("home", lambda r: f"{r.operational_uavs_home}/{r.operational_uavs}"),
    ("violations", lambda r: str(r.constraint_violations)),
    ("plan ok", lambda r: "yes" if r.initial_plan_valid and not r.replans_rejected else "no"),
    ("repeated", lambda r: f"{r.repeated_work} ({r.repeated_work_pct:.0f}%)"),
    ("distance m", lambda r: f"{r.distance_m:.1f}"),
    ("recovery s", lambda r: f"{r.recovery_time_s:.1f}"),
    ("time s", lambda r: f"{r.mission_time_s:.1f}"),
    ("replan med/max s", lambda r: f"{r.replan_latency_median_s or 0:.3f}/{r.replan_latency_max_s or 0:.3f}"),
)


def ablation_rows(dirs: list[str], *, settings: Settings | None = None) -> list[ExecutionReport]:
    reports = []
    for directory in dirs:
        for variant in VARIANTS:
            try:
                reports.append(run_scenario(directory, settings=settings, ablation=variant))
            except PlanningError as exc:
                name = Path(directory).name
                reports.append(_failed_report(name, variant or "full", str(exc)))
    return reports


def _failed_report(name: str, variant: str, why: str) -> ExecutionReport:
    return ExecutionReport(name=name, variant=variant, tasks_completed=0, tasks_total=0, runtime_events=0,
                           affected_tasks_recovered=0, affected_tasks=0, inserted_tasks_completed=0, inserted_tasks=0,
                           mission_time_s=0, operational_uavs_home=0, operational_uavs=0, repeated_work=0,
                           repeated_work_pct=0, distance_m=0, recovery_time_s=0, constraint_violations=0,
                           replan_latency_s=[], initial_plan_valid=False, notes=[why])


def format_table(reports: list[ExecutionReport]) -> str:
    header = ["scenario", "variant", *(c for c, _ in TABLE_COLUMNS)]
    rows = [[r.name, r.variant, *(f(r) for _, f in TABLE_COLUMNS)] for r in reports]
    widths = [max(len(str(x)) for x in col) for col in zip(header, *rows)]
    line = lambda cells: "  ".join(str(c).ljust(w) for c, w in zip(cells, widths))
    return "\n".join([line(header), line(["-" * w for w in widths]), *(line(r) for r in rows)])


def format_report(report: ExecutionReport) -> str:
    lines = [f"{report.name} ({report.variant})"]
    for column, f in TABLE_COLUMNS:
        lines.append(f"  {column:<18} {f(report)}")
    rejected_events = [f"{e.get('type', 'event')} at t={e.get('applied_at_s', 0)}s: {e['rejected']}"
                       for e in report.events if e.get("rejected")]
    for title, items in (("rejected events", rejected_events), ("rejected replans", report.replans_rejected),
                         ("unfinished", [
            f"{t}: {why}" for t, why in report.unfinished.items()]), ("violations", report.violations),
            ("notes", report.notes)):
        if items:
            lines.append(f"  {title}:")
            lines.extend(f"    {x}" for x in items)
    return "\n".join(lines)


def main_run(args: argparse.Namespace) -> int:
    """CLI handler of ``agenticswarm run``."""
    if args.ablation_table:
        reports = ablation_rows(args.scenarios)
        print(json.dumps([r.model_dump(mode="json") for r in reports], indent=2) if args.json else format_table(reports))
        return 0
    if len(args.scenarios) != 1:
        raise InputError("run takes one scenario directory (or --ablation-table with several)")
    report = run_scenario(args.scenarios[0], ablation=args.ablate, speedup=args.speedup)
    print(json.dumps(report.model_dump(mode="json"), indent=2) if args.json else format_report(report))
    return 0
