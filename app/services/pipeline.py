"""The planning pipeline end to end (paper Algorithm 1, lines 1-11):
semantic map -> Phi -> inflated grids -> grounding -> feasibility -> allocation -> routes -> validation."""

from __future__ import annotations

import json
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import cv2
import numpy as np

from app.config import Settings, get_settings
from app.domain.fleet import Fleet
from app.domain.grid import OccupancyGrid
from app.domain.mission import MissionSpec
from app.domain.plan import Plan
from app.domain.scenario import GeoReference
from app.domain.semantic import SemanticMap
from app.domain.tasks import Task
from app.errors import InputError, PlanningError
from app.mission.graph import build_mission_graph
from app.mission.grounding import delivery_lines, ground_mission
from app.perception.occupancy import semantic_to_grid
from app.perception.reduction import reduction_warning
from app.planner.planner import PlanOutcome
from app.planner.problem import PlannerConfig
from app.planner.session import Grids, inflate_and_coarsen, plan_and_validate
from app.planner.validator import Violation
from app.services.backends import backends_for
from app.services.scenarios import LoadedScenario, load_scenario


def planner_config(settings: Settings, **overrides: Any) -> PlannerConfig:
    """The planner's tunables from settings."""
    values = dict(
        uncertain_cost=settings.uncertain_cost,
        default_standoff_m=settings.default_standoff_m,
        start_snap_m=settings.start_snap_m,
        weight_makespan=settings.weight_makespan,
        balance_routes=settings.balance_routes,
        weight_route=settings.weight_route,
        weight_reassign=settings.weight_reassign,
        weight_unsatisfied=settings.weight_unsatisfied,
        penalty_required=settings.penalty_required,
        penalty_optional_base=settings.penalty_optional_base,
        penalty_optional_per_priority=settings.penalty_optional_per_priority,
        max_route_duration_s=settings.max_route_duration_s,
        makespan_span_cost_max_tasks=settings.makespan_span_cost_max_tasks,
        stop=settings.solver_stop,
        solution_limit=settings.solver_solution_limit,
        pyvrp_iterations=settings.solver_pyvrp_iterations,
        safety_time_limit_s=settings.solver_safety_time_limit_s,
        group_tasks=settings.solver_group_tasks,
        time_limit_s=settings.solver_time_limit_s,
        time_per_task_s=settings.solver_time_per_task_s,
        metaheuristic=settings.solver_metaheuristic,
        pyvrp_min_tasks=settings.solver_pyvrp_min_tasks,
        pyvrp_share=settings.solver_pyvrp_share,
        idle_uavs=settings.planner_idle_uavs,
        deterministic=settings.solver_deterministic,
        deconfliction=settings.deconfliction,
        altitude_layer_spacing_m=settings.altitude_layer_spacing_m,
        min_separation_m=settings.min_separation_m,
    )
    values.update(overrides)
    return PlannerConfig(**values)


def build_grids(raw: OccupancyGrid, settings: Settings) -> Grids:
    """Inflate by UAV radius + safety margin, then coarsen to the planning cell size."""
    return inflate_and_coarsen(raw, clearance_m=settings.uav_radius_m + settings.safety_margin_m,
                               cell_m=settings.planning_cell_m, max_cells=settings.max_planning_cells)


@dataclass
class PlannedMission:
    """What ``plan`` produces: the grounded mission, its grids and its validated plan."""

    name: str
    semantic_map: SemanticMap
    mission: MissionSpec
    tasks: list[Task]
    fleet: Fleet
    grids: Grids
    plan: Plan
    outcome: PlanOutcome
    violations: list[Violation]
    meters_per_pixel: float
    timings: dict[str, float] = field(default_factory=dict)
    missing: list[tuple[str, str]] = field(default_factory=list)
    graph: dict[str, Any] = field(default_factory=dict)
    notes: list[str] = field(default_factory=list)
    #: each delivery of several things: asked, expanded, planned, and a line saying so (grounding.delivery_lines)
    deliveries: list[dict[str, Any]] = field(default_factory=list)
    georef: GeoReference | None = None  # the scene's geodetic pose: exports read it from plan.json

    def to_json(self) -> dict[str, Any]:
        return {
            "name": self.name,
            "semantic_map": self.semantic_map.model_dump(mode="json", exclude={"objects": {"__all__": {"mask_rle"}}}),
            "mission": self.mission.model_dump(mode="json"),
            "tasks": [t.model_dump(mode="json") for t in self.tasks],
            "fleet": self.fleet.model_dump(mode="json"),
            "plan": self.plan.model_dump(mode="json"),
            "occupancy": {
                "resolution_m": self.grids.fine.resolution_m,
                "shape": list(self.grids.fine.shape),
                "planning_resolution_m": self.grids.planning.resolution_m,
            },
            "graph": self.graph,
            "grounding": {"missing": [{"task": t, "entity": e} for t, e in self.missing], "notes": self.notes,
                          "deliveries": self.deliveries},
            "validation": {"violations": [str(v) for v in self.violations]},
            "timings": {k: round(v, 4) for k, v in self.timings.items()},
            # what exports need besides the plan (agenticswarm export --plan plan.json): never a re-plan
            "inputs": {"georef": self.georef.model_dump(mode="json") if self.georef else None,
                       "meters_per_pixel": self.meters_per_pixel},
        }


def plan_tasks(
    *,
    name: str,
    fleet: Fleet,
    tasks: list[Task],
    grids: Grids,
    settings: Settings,
    completed: set[str] | None = None,
    previous_assignment: dict[str, str] | None = None,
    initial_routes: dict[str, list[str]] | None = None,
    mission_time_s: float = 0.0,
    config_overrides: dict[str, Any] | None = None,
) -> tuple[PlanOutcome, list[Violation]]:
    """Check inputs, plan with the settings' planner configuration (plus overrides), validate independently."""
    return plan_and_validate(
        fleet=fleet, tasks=tasks, grids=grids, config=planner_config(settings, **(config_overrides or {})),
        completed=completed, previous_assignment=previous_assignment, initial_routes=initial_routes,
        mission_time_s=mission_time_s,
    )


def plan_scenario(directory: str | Path, *, settings: Settings | None = None) -> PlannedMission:
    """Plan a scenario directory: its semantic.json (or perception of image.png), its structured
    tasks (or the interpretation of its instruction)."""
    settings = settings or get_settings()
    t0 = time.perf_counter()
    loaded = load_scenario(directory)
    timings: dict[str, float] = {}
    t = time.perf_counter()
    semantic_map = scene_semantic_map(loaded, settings)
    timings["perception_s"] = time.perf_counter() - t
    t = time.perf_counter()
    spec = scene_mission(loaded, settings, semantic_map)
    notes = []
    unknown = sorted({oid for task in spec.tasks for oid in task.object_ids or []}
                     - {obj.id for obj in semantic_map.objects})
    if loaded.semantic_map is None and unknown and loaded.scenario.instruction:
        # the structured tasks name objects of a semantic map this scenario does not ship; the map
        # was perceived from the image, so the mission is grounded from its instruction instead
        scenario = loaded.scenario
        spec = backends_for(settings).interpret(scenario.instruction, semantic_map=semantic_map,
                                                avoid=scenario.avoid, return_home=scenario.return_home)
        notes.append(f"no semantic.json: the structured tasks name objects the perceived map does not have "
                     f"({', '.join(unknown[:5])}{', ...' if len(unknown) > 5 else ''}); the instruction was "
                     f"grounded on the perceived map instead")
    timings["interpretation_s"] = time.perf_counter() - t
    mission = plan_semantic(
        name=loaded.scenario.name, semantic_map=semantic_map, spec=spec, fleet=loaded.scenario.fleet,
        shape=loaded.grid_shape, meters_per_pixel=loaded.scenario.meters_per_pixel, settings=settings,
        started=t0, find_entity=targeted_finder(loaded, settings),
    )
    mission.timings.update(timings)
    mission.georef = loaded.scenario.georef
    mission.plan.timings.update({k: round(v, 4) for k, v in timings.items()})
    mission.notes[:0] = notes
    mission.plan.warnings[:0] = notes
    return mission


def scene_semantic_map(loaded: LoadedScenario, settings: Settings | None = None) -> SemanticMap:
    """semantic.json when the scenario has one, else perception of its image."""
    if loaded.semantic_map is not None:
        return loaded.semantic_map
    if loaded.image_path is None:
        raise InputError("needs semantic.json or an image.png to perceive", where=str(loaded.directory))
    scenario = loaded.scenario
    spec = MissionSpec(tasks=scenario.tasks) if scenario.tasks else None
    return backends_for(settings or get_settings()).perceive(
        loaded.load_image(), meters_per_pixel=scenario.meters_per_pixel, instruction=scenario.instruction,
        scene_profile=scenario.scene_profile, spec=spec,
        homes=[tuple(u.home_point) for u in scenario.fleet.uavs],  # each UAV stands on its pad
    )


def scene_mission(
    loaded: LoadedScenario, settings: Settings | None = None, semantic_map: SemanticMap | None = None
) -> MissionSpec:
    """The structured tasks of scenario.json when present, else the interpretation of its instruction."""
    scenario = loaded.scenario
    if scenario.tasks is not None:
        return MissionSpec(tasks=scenario.tasks, avoid=scenario.avoid, return_home=scenario.return_home)
    if not scenario.instruction:
        raise InputError("scenario.json needs structured 'tasks' or an 'instruction'",
                         where=str(loaded.directory / "scenario.json"))
    return backends_for(settings or get_settings()).interpret(
        scenario.instruction, semantic_map=semantic_map or SemanticMap(), avoid=scenario.avoid,
        return_home=scenario.return_home,
    )


def targeted_finder(loaded: LoadedScenario, settings: Settings):
    """Targeted grounding on the scenario's image for entities the semantic map lacks (None without an image)."""
    if loaded.image_path is None:
        return None
    image: list[np.ndarray] = []
    mpp = loaded.scenario.meters_per_pixel

    def find(label: str):
        if not image:
            image.append(loaded.load_image())
        return backends_for(settings).find(image[0], label, meters_per_pixel=mpp)

    return find


def plan_semantic(
    *,
    name: str,
    semantic_map: SemanticMap,
    spec: MissionSpec,
    fleet: Fleet,
    shape: tuple[int, int],
    meters_per_pixel: float,
    settings: Settings,
    started: float | None = None,
    find_entity: Any = None,
) -> PlannedMission:
    """Phi, grounding, planning and validation for a ready semantic map."""
    t0 = started if started is not None else time.perf_counter()
    t_grid = time.perf_counter()
    raw = semantic_to_grid(semantic_map, shape=shape, meters_per_pixel=meters_per_pixel, avoid=spec.avoid)
    grids = build_grids(raw, settings)
    timings = {"occupancy_s": time.perf_counter() - t_grid}
    t_ground = time.perf_counter()
    grounded = ground_mission(spec, semantic_map, fleet=fleet, shape=shape, meters_per_pixel=meters_per_pixel,
                              find_entity=find_entity, near_m=settings.grounding_near_m,
                              max_leaves=settings.max_leaf_tasks)
    timings["grounding_s"] = time.perf_counter() - t_ground
    outcome, violations = plan_tasks(name=name, fleet=fleet, tasks=grounded.tasks, grids=grids, settings=settings)
    if violations:
        raise PlanningError("the planned routes failed validation and were not returned: "
                            + "; ".join(str(v) for v in violations[:5]))
    reduced = reduction_warning(semantic_map)
    if reduced:  # the image was perceived downsampled to bound memory (issue 13)
        outcome.plan.warnings.insert(0, reduced)
    timings.update(outcome.timings)
    timings["total_s"] = time.perf_counter() - t0
    outcome.plan.timings.update({k: round(v, 4) for k, v in timings.items()})
    outcome.plan.warnings.extend(fleet.capability_warnings())
    deliveries = delivery_lines(grounded.deliveries, outcome.plan)
    # a delivery of several things the plan does not carry in full says so, and which units and why
    outcome.plan.warnings.extend(d["line"] for d in deliveries if d["planned"] < d["asked"])
    if grounded.discovered:
        semantic_map = semantic_map.model_copy(update={"objects": [*semantic_map.objects, *grounded.discovered]})
    feas = outcome.feasibility
    graph = build_mission_graph(grounded.tasks, fleet, semantic_map=semantic_map,
                                feasibility=dict(feas.pair_reason))
    return PlannedMission(
        name=name, semantic_map=semantic_map, mission=spec, tasks=grounded.tasks, fleet=fleet, grids=grids,
        plan=outcome.plan, outcome=outcome, violations=violations, meters_per_pixel=meters_per_pixel,
        timings=timings, missing=grounded.missing, graph=graph.to_json(), notes=grounded.notes, deliveries=deliveries,
    )


def occupancy_png(grid: OccupancyGrid) -> np.ndarray:
    """DESIGN.md's occupancy image: 0 free, 128 uncertain, 255 occupied or no-fly."""
    lut = np.array([0, 128, 255, 255], dtype=np.uint8)
    return lut[grid.cells]


def write_plan_outputs(mission: PlannedMission, out: Path) -> None:
    """OUT/plan.json, OUT/semantic.json and OUT/occupancy.png (DESIGN.md)."""
    out.mkdir(parents=True, exist_ok=True)
    (out / "plan.json").write_text(json.dumps(mission.to_json(), indent=2))
    (out / "semantic.json").write_text(json.dumps(mission.semantic_map.model_dump(mode="json"), indent=2))
    cv2.imwrite(str(out / "occupancy.png"), occupancy_png(mission.grids.fine))
