"""What a UAV carries along its route: the payload bay as a capacity (issue 12: a delivery of five things).

A pickup puts its load on board, the delivery paired with it takes it off; a delivery with no pickup in the
route (loaded at home, or picked up before a replan) is on board from the start. A unit of known weight
(``payload_kg`` > 0) on a UAV of known capacity takes that many grams of its bay; a unit of unknown weight, or
any unit on a UAV that states no capacity, takes the whole bay: one such unit a trip, the safe reading.
The planner (a capacity dimension) and the independent validator both apply this rule; each computes the
loads itself.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

from app.domain.fleet import UAV
from app.domain.tasks import Task, TaskKind

#: kinds that move a load on or off a UAV
LOAD_KINDS = frozenset({TaskKind.pickup, TaskKind.deliver})


def bay(uav: UAV) -> int:
    """A UAV's payload capacity in integer units: grams, or one unit when it states no capacity."""
    grams = int(round(uav.payload_kg * 1000))
    return grams if grams > 0 else 1


def unit_load(uav: UAV, task: Task) -> int:
    """How much of ``uav``'s bay one unit of ``task``'s load takes (0 for a task that carries nothing)."""
    if task.kind not in LOAD_KINDS:
        return 0
    grams = int(round(task.payload_kg * 1000))
    if grams <= 0 or uav.payload_kg <= 0:
        return bay(uav)
    return grams


def pair_load(uav: UAV, first: Task, second: Task | None) -> int:
    """The load a coupled pickup/delivery keeps on board between them: the heavier of the two halves' weights."""
    load = unit_load(uav, first)
    return max(load, unit_load(uav, second)) if second is not None else load


def load_transits(uav: UAV, tasks: Sequence[Task], partner: Mapping[str, str]) -> list[int]:
    """Per task, the change of the load on board when ``uav`` serves it: + at a pickup, - at a delivery
    (``partner``: task -> the other half of its coupling, among the tasks planned)."""
    by_id = {t.id: t for t in tasks}
    out = []
    for task in tasks:
        other = by_id.get(partner.get(task.id, ""))
        if task.kind == TaskKind.pickup:
            out.append(pair_load(uav, task, other))
        elif task.kind == TaskKind.deliver:
            out.append(-(pair_load(uav, other, task) if other is not None and other.kind == TaskKind.pickup
                         else unit_load(uav, task)))
        else:
            out.append(0)
    return out


def route_loads(uav: UAV, order: Sequence[Task], partner: Mapping[str, str]) -> tuple[int, list[int]]:
    """(load on board at take-off, load after each task) of ``uav`` flying ``order``: a delivery whose pickup
    is not before it on this route is carried from the start."""
    seen: set[str] = set()
    start = 0
    for task in order:
        if task.kind == TaskKind.deliver:
            first = partner.get(task.id)
            if first is None or first not in seen:
                start += unit_load(uav, task)
        seen.add(task.id)
    loads, load, seen = [], start, set()
    by_id = {t.id: t for t in order}
    for task in order:
        first = partner.get(task.id)
        other = by_id.get(first) if first else None
        if task.kind == TaskKind.pickup:
            load += pair_load(uav, task, other)
        elif task.kind == TaskKind.deliver:
            if other is not None and other.kind == TaskKind.pickup and other.id in seen:
                load -= pair_load(uav, other, task)
            else:
                load -= unit_load(uav, task)
        seen.add(task.id)
        loads.append(load)
    return start, loads


def over_capacity(uav: UAV, order: Sequence[Task], partner: Mapping[str, str]) -> int | None:
    """Index in ``order`` of the first task after which ``uav`` carries more than its bay (-1: already at
    take-off), or None when the route never does."""
    cap = bay(uav)
    start, loads = route_loads(uav, order, partner)
    if start > cap:
        return -1
    return next((k for k, load in enumerate(loads) if load > cap), None)


class BayProfile:
    """The load on board along one route, for asking cheaply where a block of tasks fits its bay: ``levels[k]`` is
    the load before the route's k-th task (``levels[0]`` at take-off, ``levels[-1]`` after the last)."""

    def __init__(self, uav: UAV, order: Sequence[Task], partner: Mapping[str, str]) -> None:
        self.uav, self.cap = uav, bay(uav)
        start, loads = route_loads(uav, order, partner)
        self.levels = [start, *loads]
        self.prefix_max = list(self.levels)
        for k in range(1, len(self.levels)):
            self.prefix_max[k] = max(self.prefix_max[k - 1], self.levels[k])
        self.suffix_max = list(self.levels)
        for k in range(len(self.levels) - 2, -1, -1):
            self.suffix_max[k] = max(self.suffix_max[k + 1], self.levels[k])

    def fits(self, block: Sequence[Task], k: int, partner: Mapping[str, str]) -> bool:
        """Whether ``block`` (a coupled pickup and delivery in order, or one task) inserted before the route's
        k-th task keeps the bay: a pair adds its load between its halves only, a delivery carried from take-off
        adds it up to k, a pickup from k on."""
        if not any(t.kind in LOAD_KINDS for t in block):
            return self.prefix_max[-1] <= self.cap
        if len(block) == 2 and block[0].kind == TaskKind.pickup and partner.get(block[0].id) == block[1].id:
            return self.levels[k] + pair_load(self.uav, block[0], block[1]) <= self.cap and self.prefix_max[-1] <= self.cap
        (task,) = [t for t in block if t.kind in LOAD_KINDS][:1]
        w = unit_load(self.uav, task)
        if task.kind == TaskKind.deliver:
            return self.prefix_max[k] + w <= self.cap and self.suffix_max[k] <= self.cap
        return self.suffix_max[k] + w <= self.cap and self.prefix_max[k] <= self.cap

    def fits_anywhere(self, block: Sequence[Task], partner: Mapping[str, str]) -> bool:
        return any(self.fits(block, k, partner) for k in range(len(self.levels)))
