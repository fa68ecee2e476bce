"""The planning problem: everything allocation needs, and the planner's tunables."""

from __future__ import annotations

from dataclasses import dataclass, field

from app.domain.energy import EnergyModel, default_energy_model, route_overhead, starts_airborne
from app.domain.fleet import Fleet
from app.domain.grid import OccupancyGrid
from app.domain.tasks import Task


@dataclass(frozen=True)
class PlannerConfig:
    """Planner tunables (filled from Settings by the services layer). Units in brackets."""

    uncertain_cost: float = 1.0
    default_standoff_m: float = 2.0
    start_snap_m: float = 1.5
    weight_makespan: float = 20.0  # metres-equivalent per second of makespan
    balance_routes: bool = True  # squared route spans as well: use the whole fleet
    weight_route: float = 1.0  # per metre
    weight_reassign: float = 500.0  # metres-equivalent per moved task
    weight_unsatisfied: float = 1.0
    penalty_required: float = 10_000_000  # metres-equivalent
    penalty_optional_base: float = 2_000
    penalty_optional_per_priority: float = 1_000
    max_route_duration_s: float = 3_600.0
    makespan_span_cost_max_tasks: int = 150
    stop: str = "count"  # count: solution / iteration limits (reproducible); time: the wall-time limit
    solution_limit: int = 25  # OR-Tools solutions per search (stop = count)
    pyvrp_iterations: int = 60  # PyVRP iterations per home group (stop = count; cap steps get a quarter)
    safety_time_limit_s: float = 120.0  # wall-time net behind the counts [s]
    time_limit_s: float = 2.0  # stop = time
    time_per_task_s: float = 0.01  # stop = time: effective limit min(time_limit_s, 0.1 + this x tasks)
    metaheuristic: str = "guided_local_search"
    pyvrp_min_tasks: int = 1  # from this many tasks PyVRP seeds, makespan as a cap (0 = never)
    pyvrp_share: float = 0.7  # share of the time limit PyVRP may use
    group_tasks: int = 150  # tasks per home group in the PyVRP seed
    deterministic: bool = False
    deconfliction: str = "none"  # none | altitude_layers | separation_check
    altitude_layer_spacing_m: float = 2.0
    min_separation_m: float = 2.0
    idle_uavs: str = "makespan"  # makespan | objective | off: what a UAV idle in a first plan takes work for (rebalance.py)
    sweep_full_max_tasks: int = 300  # up to this many task anchors every path sweep is complete
    sweep_neighbours: int = 60  # beyond it, a task's sweep reaches about this many other tasks (0 = complete)
    sweep_landmarks: int = 64  # task anchors swept in full, through which longer legs go
    straight_line_costs: bool = False  # ablation: allocate on Euclidean distances
    ignore_capabilities: bool = False  # ablation: no capability / dependency reasoning


@dataclass
class PlanningProblem:
    """Fleet, leaf tasks and the grids they are planned on.

    ``grid`` is the coarse inflated planning grid that paths are searched on; ``fine`` the
    inflated grid at image resolution that routes must be free on; ``raw`` the uninflated
    image-resolution grid (only the first leg out of, and the last into, an inflated start
    or home may touch inflation, never an obstacle).
    """

    fleet: Fleet
    tasks: list[Task]
    grid: OccupancyGrid
    fine: OccupancyGrid
    raw: OccupancyGrid
    completed: set[str] = field(default_factory=set)
    previous_assignment: dict[str, str] = field(default_factory=dict)
    initial_routes: dict[str, list[str]] = field(default_factory=dict)
    mission_time_s: float = 0.0
    # Residual replanning: a UAV finishing a service is free from ready_s[uav]; a committed task
    # (completed for planning) ends at release_s[task], so its successors wait for it [s, mission time].
    ready_s: dict[str, float] = field(default_factory=dict)
    release_s: dict[str, float] = field(default_factory=dict)
    energy_model: EnergyModel = field(default_factory=default_energy_model)

    def task(self, task_id: str) -> Task:
        return self._by_id()[task_id]

    def _by_id(self) -> dict[str, Task]:
        cache = getattr(self, "_task_index", None)
        if cache is None or len(cache) != len(self.tasks):
            cache = {t.id: t for t in self.tasks}
            object.__setattr__(self, "_task_index", cache)
        return cache


def with_route_overheads(fleet: Fleet, model: EnergyModel, *, mission_time_s: float) -> Fleet:
    """The fleet as allocation sees it: each UAV's reserve raised by its route's fixed cost (take-off
    unless airborne, landing), so every budget ``battery - reserve`` in feasibility, allocation, seeding
    and insertion leaves room for them. Validation uses the real fleet and the whole timeline."""
    uavs = []
    for uav in fleet.uavs:
        fixed = route_overhead(model, uav, airborne=starts_airborne(uav, mission_time_s))[1]
        uavs.append(uav.model_copy(update={"reserve": min(fleet.reserve_of(uav) + fixed, 0.999999)}))
    return fleet.model_copy(update={"uavs": uavs})
