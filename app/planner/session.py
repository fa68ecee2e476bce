"""One planning pass on prepared grids: check the inputs, plan, validate independently.

The single entry point the mission pipeline (services) and residual replanning (execution)
share; both hand it a :class:`PlannerConfig` built once from settings at the composition root.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from app.domain.checks import check_positions, check_tasks
from app.domain.energy import default_energy_model
from app.domain.fleet import Fleet
from app.domain.grid import OccupancyGrid
from app.domain.tasks import Task
from app.planner.planner import PlanOutcome, plan_mission
from app.planner.problem import PlannerConfig, PlanningProblem, with_route_overheads
from app.planner.validator import Violation, validate_plan


@dataclass
class Grids:
    raw: OccupancyGrid  # Phi at image resolution, uninflated
    fine: OccupancyGrid  # inflated, image resolution: routes must be free here
    planning: OccupancyGrid  # coarse max-pool of ``fine``: paths are searched here


def inflate_and_coarsen(raw: OccupancyGrid, *, clearance_m: float, cell_m: float, max_cells: int) -> Grids:
    """Inflate by ``clearance_m`` [m] (UAV radius + safety margin), then max-pool to about ``cell_m`` [m],
    coarser where the grid would exceed ``max_cells`` cells."""
    fine = raw.inflated(clearance_m)
    factor = max(int(round(cell_m / raw.resolution_m)), 1)
    while (math.ceil(raw.shape[0] / factor) * math.ceil(raw.shape[1] / factor)) > max_cells:
        factor += 1
    return Grids(raw, fine, fine.coarsened(factor))


def plan_and_validate(
    *,
    fleet: Fleet,
    tasks: list[Task],
    grids: Grids,
    config: PlannerConfig,
    completed: set[str] | None = None,
    previous_assignment: dict[str, str] | None = None,
    initial_routes: dict[str, list[str]] | None = None,
    mission_time_s: float = 0.0,
    ready_s: dict[str, float] | None = None,
    release_s: dict[str, float] | None = None,
) -> tuple[PlanOutcome, list[Violation]]:
    """Check inputs (raises InputError), plan, and validate the plan independently of the allocator.

    ``ready_s`` / ``release_s`` carry the services a replan lets finish (see
    :func:`app.planner.residual.residual_mission`); the validator checks the routes against them."""
    check_positions(fleet, tasks, grids.raw.size_m)
    check_tasks(fleet, tasks, completed=sorted(completed or ()))
    model = default_energy_model()
    problem = PlanningProblem(
        fleet=with_route_overheads(fleet, model, mission_time_s=mission_time_s), tasks=tasks, grid=grids.planning, fine=grids.fine, raw=grids.raw,
        completed=set(completed or ()), previous_assignment=dict(previous_assignment or {}),
        initial_routes=dict(initial_routes or {}), mission_time_s=mission_time_s, energy_model=model,
        ready_s=dict(ready_s or {}), release_s=dict(release_s or {}),
    )
    outcome = plan_mission(problem, config)
    violations = validate_plan(
        outcome.plan, fleet=fleet, tasks=tasks, fine=grids.fine, raw=grids.raw, completed=problem.completed,
        completed_end_s=problem.release_s, ready_s=problem.ready_s,
        max_route_duration_s=config.max_route_duration_s, default_standoff_m=config.default_standoff_m,
        check_capabilities=not config.ignore_capabilities, energy_model=model, accounted=True,
    )
    return outcome, violations
