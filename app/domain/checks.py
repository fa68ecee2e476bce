"""Whole-input checks no single model can do: ids that must exist, positions on the map,
precedence without cycles, and couplings resolved into ordered (first, second) pairs."""

from __future__ import annotations

from collections.abc import Sequence

from app.domain.fleet import Fleet
from app.domain.tasks import FIRST_OF_PAIR_KINDS, Task
from app.errors import InputError


def check_positions(fleet: Fleet, tasks: Sequence[Task], map_size_m: tuple[float, float]) -> None:
    """Every UAV position, home and task target lies on the map."""
    width, height = map_size_m

    def on_map(point: tuple[float, float]) -> bool:
        return 0.0 <= point[0] <= width and 0.0 <= point[1] <= height

    for i, uav in enumerate(fleet.uavs):
        for field in ("position", "home"):
            point = getattr(uav, field)
            if not on_map(point):
                raise InputError(
                    f"{field} {list(point)} of UAV {uav.id!r} is off the map (0..{width:g} x 0..{height:g} m)",
                    where=f"fleet.uavs[{i}].{field}",
                )
    for task in tasks:
        if not on_map(task.target.position):
            raise InputError(
                f"target {list(task.target.position)} is off the map (0..{width:g} x 0..{height:g} m)",
                where=f"tasks[{task.id}].target.position",
            )


def coupled_pairs(tasks: Sequence[Task]) -> list[tuple[str, str]]:
    """Resolve ``pair`` links into ordered (first, second) tuples, each coupling once.

    Order: the task the other lists in ``after`` goes first; else a pickup / collect_water
    kind goes first; else the task that names the pair goes second.
    """
    by_id = {t.id: t for t in tasks}
    pairs: dict[frozenset[str], tuple[str, str]] = {}
    partner_of: dict[str, str] = {}
    for task in tasks:
        if task.pair is None:
            continue
        other = by_id[task.pair]
        key = frozenset((task.id, other.id))
        for member, mate in ((task.id, other.id), (other.id, task.id)):
            if partner_of.setdefault(member, mate) != mate:
                raise InputError(
                    f"task {member!r} is coupled to both {partner_of[member]!r} and {mate!r}; a task has at most one pair",
                    where=f"tasks[{member}].pair",
                )
        if key in pairs:
            continue
        if other.id in task.after:
            pairs[key] = (other.id, task.id)
        elif task.id in other.after:
            pairs[key] = (task.id, other.id)
        elif other.kind in FIRST_OF_PAIR_KINDS and task.kind not in FIRST_OF_PAIR_KINDS:
            pairs[key] = (other.id, task.id)
        elif task.kind in FIRST_OF_PAIR_KINDS and other.kind not in FIRST_OF_PAIR_KINDS:
            pairs[key] = (task.id, other.id)
        else:
            pairs[key] = (other.id, task.id)
    return list(pairs.values())


def check_tasks(fleet: Fleet, tasks: Sequence[Task], completed: Sequence[str] = ()) -> None:
    """Ids unique and known, couplings consistent, precedence acyclic.

    ``completed`` are ids of tasks already done (residual replanning): they may be named
    in ``after`` without being in ``tasks``.
    """
    ids: set[str] = set()
    for task in tasks:
        if task.id in ids:
            raise InputError(f"task id {task.id!r} appears twice", where=f"tasks[{task.id}]")
        ids.add(task.id)
    known = ids | set(completed)
    fleet_ids = set(fleet.ids)
    for task in tasks:
        for pred in task.after:
            if pred not in known:
                raise InputError(f"'after' names unknown task {pred!r}", where=f"tasks[{task.id}].after")
            if pred == task.id:
                raise InputError("a task cannot come after itself", where=f"tasks[{task.id}].after")
        if task.pair is not None:
            if task.pair not in ids:
                raise InputError(f"'pair' names unknown task {task.pair!r}", where=f"tasks[{task.id}].pair")
            if task.pair == task.id:
                raise InputError("a task cannot be paired with itself", where=f"tasks[{task.id}].pair")
        for uav_id in task.uavs or ():
            if uav_id not in fleet_ids:
                raise InputError(f"unknown UAV {uav_id!r} (fleet has {sorted(fleet_ids)})", where=f"tasks[{task.id}].uavs")
    pairs = coupled_pairs(tasks)
    _check_acyclic(tasks, pairs)


def precedence_edges(tasks: Sequence[Task], pairs: Sequence[tuple[str, str]] | None = None) -> list[tuple[str, str]]:
    """All (before, after) edges among ``tasks``: explicit ``after`` plus the order inside couplings."""
    ids = {t.id for t in tasks}
    edges = {(p, t.id) for t in tasks for p in t.after if p in ids}
    edges.update(pairs if pairs is not None else coupled_pairs(tasks))
    return sorted(edges)


def _check_acyclic(tasks: Sequence[Task], pairs: Sequence[tuple[str, str]]) -> None:
    successors: dict[str, list[str]] = {t.id: [] for t in tasks}
    for before, after in precedence_edges(tasks, pairs):
        successors[before].append(after)
    state: dict[str, int] = {}  # 1 = on stack, 2 = done
    for root, children in successors.items():
        if root in state:
            continue
        stack = [(root, iter(children))]
        path = [root]
        state[root] = 1
        while stack:
            node, children = stack[-1]
            child = next(children, None)
            if child is None:
                state[node] = 2
                stack.pop()
                path.pop()
            elif state.get(child) == 1:
                cycle = path[path.index(child) :] + [child]
                raise InputError(
                    "precedence cycle: " + " -> ".join(cycle) + " (each must end before the next starts)",
                    where=f"tasks[{child}].after",
                )
            elif child not in state:
                state[child] = 1
                stack.append((child, iter(successors[child])))
                path.append(child)
