"""Grounding: mission spec items -> executable leaf tasks on the semantic map (paper §III-C).

A class reference expands to one leaf per matching object; an area task on a region
(crop field, vegetation) decomposes into stable square patches whose ids depend only on
the object and the patch grid, so they survive replanning. Couplings pair leaves one to
one (a single first leaf is replicated per second leaf: one water collection per fire; with several
sources, each second leaf gets its nearest). Names and qualifiers narrow the matches (selection.py);
an entity the map lacks is reported in ``missing`` and, when a ``find_entity`` hook is given, looked
for by targeted grounding first. Standoff tasks get an approach hint toward the fleet.

A delivery of several things (``item_count`` n > 1: "five sandbags to the levee") is flown as n units, each a
pickup/delivery pair: the units go round the destinations, each takes its load from a thing of the carried class
the map shows, one of its own (the nearest to its destination first), and past what the map shows, or with no
source on the map, from the home pad nearest its destination (a depot: each trip loads there); a source the words
state (a pickup paired with the delivery) is taken to hold several. How many
units a UAV carries at once is the planner's payload bay (app/domain/load.py). The units expanded are capped by
what the fleet can carry in one mission and by ``max_leaves``; the cut is said in ``notes`` and ``deliveries``.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field, replace

import numpy as np

from app.domain.fleet import UAV, Fleet
from app.domain.load import bay, unit_load
from app.domain.masks import object_mask
from app.domain.mission import MissionSpec, TaskSpec
from app.domain.ontology import CLASS_PLANNING, Planning, normalise_label, planning_of
from app.domain.semantic import SemanticMap, SemanticObject
from app.domain.tasks import Task, TaskKind, TaskTarget
from app.errors import GroundingError
from app.mission.capabilities import infer_capabilities, service_defaults
from app.mission.lexicon import NUMBER_WORDS
from app.mission.selection import Selection, by_class_and_name, name_matches, nearest_first, select

AREA_KINDS = frozenset({TaskKind.scan, TaskKind.patrol})
DEFAULT_PATCH_M = 10.0
MIN_PATCH_COVER = 0.2
DEFAULT_NEAR_M = 10.0
#: units a mission's deliveries expand into at most when no leaf budget is given (two leaves each: the default
#: AGENTICSWARM_MAX_LEAF_TASKS of 300; a task_insert during a run is grounded with no budget of its own)
MAX_UNITS = 150

#: targeted grounding: a label -> objects perception found for it (the perception protocol's call)
FindEntity = Callable[[str], Sequence[SemanticObject]]


@dataclass
class GroundingResult:
    tasks: list[Task]
    #: spec id -> leaf ids
    leaves: dict[str, list[str]] = field(default_factory=dict)
    #: entities the map lacks: (spec id, what was asked)
    missing: list[tuple[str, str]] = field(default_factory=list)
    #: objects targeted grounding found and added (not in the semantic map handed in)
    discovered: list[SemanticObject] = field(default_factory=list)
    #: leaf id -> a point [m] at the task's standoff from its target, toward the fleet (a hint for the planner)
    standoff_hints: dict[str, tuple[float, float]] = field(default_factory=dict)
    #: what grounding decided that a person may want to know (filters it could not apply, ...)
    notes: list[str] = field(default_factory=list)
    #: pickups grounding added for deliveries whose words named no source (:func:`draft_pickups`)
    drafted: list[TaskSpec] = field(default_factory=list)
    #: each delivery of several things: what was asked and which units were expanded (:func:`delivery_lines`)
    deliveries: list[Delivery] = field(default_factory=list)


@dataclass
class Delivery:
    """A delivery of ``asked`` things flown as units: ``leaves`` are the delivery leaves of the units expanded (their
    pickups are paired with them); ``cut`` says why fewer than asked were expanded."""

    spec: str
    item: str
    destination: str
    asked: int
    leaves: list[str] = field(default_factory=list)
    cut: str | None = None


@dataclass(frozen=True)
class _Target:
    key: str  # object id or patch id, unique within the spec
    position: tuple[float, float]
    object_id: str | None
    patch_id: str | None
    label: str | None
    extent_m: float = 0.0


def object_position(obj: SemanticObject, meters_per_pixel: float) -> tuple[float, float]:
    """Reference point [m] of an object: its centroid, or the centre of its box."""
    if obj.centroid is not None:
        return (float(obj.centroid[0]), float(obj.centroid[1]))
    x0, y0, x1, y1 = obj.bbox
    return ((x0 + x1) / 2 * meters_per_pixel, (y0 + y1) / 2 * meters_per_pixel)


def region_patches(
    obj: SemanticObject, *, shape: tuple[int, int], meters_per_pixel: float, patch_size_m: float
) -> list[_Target]:
    """Square patches of ``patch_size_m`` covering a region's mask, each at its covered part's centroid."""
    mask = object_mask(obj, shape)
    side = max(int(round(patch_size_m / meters_per_pixel)), 1)
    rows, cols = np.nonzero(mask)
    if rows.size == 0:
        return []
    patches = []
    tile_r, tile_c = rows // side, cols // side
    for tr, tc in sorted(set(zip(tile_r.tolist(), tile_c.tolist()))):
        inside = (tile_r == tr) & (tile_c == tc)
        if inside.sum() < MIN_PATCH_COVER * side * side:
            continue
        cx = (cols[inside].mean() + 0.5) * meters_per_pixel
        cy = (rows[inside].mean() + 0.5) * meters_per_pixel
        patch_id = f"{obj.id}/r{tr}c{tc}"
        patches.append(_Target(patch_id, (float(cx), float(cy)), obj.id, patch_id, normalise_label(obj.label)))
    return patches


def _check_object_ids(spec: TaskSpec, semantic_map: SemanticMap) -> None:
    for oid in spec.object_ids or ():
        if semantic_map.get(oid) is None:
            raise GroundingError(f"object {oid!r} is not in the semantic map", where=f"tasks[{spec.id}].object_ids")


def _fleet_centre(fleet: Fleet) -> tuple[float, float]:
    operational = [u.position for u in fleet.uavs if u.operational] or [u.position for u in fleet.uavs]
    return (sum(p[0] for p in operational) / len(operational), sum(p[1] for p in operational) / len(operational))


def _targets(
    spec: TaskSpec, semantic_map: SemanticMap, shape: tuple[int, int], mpp: float, fleet: Fleet,
    near_m: float = DEFAULT_NEAR_M, notes: list[str] | None = None,
) -> list[_Target]:
    if spec.position is not None and spec.target_class is None and spec.object_ids is None:
        return [_Target("point", (float(spec.position[0]), float(spec.position[1])), None, None, None)]
    _check_object_ids(spec, semantic_map)
    chosen = select(spec, semantic_map, meters_per_pixel=mpp, near_m=near_m,
                    position_of=lambda o: object_position(o, mpp))
    if not chosen.objects and spec.kind == TaskKind.pickup:
        chosen = _at_the_source(spec, semantic_map, fleet, mpp)
    if notes is not None:
        notes.extend(chosen.notes)
    targets: list[_Target] = []
    for obj in chosen.objects:
        label = normalise_label(obj.label)
        if spec.kind in AREA_KINDS and planning_of(label) == Planning.free:
            targets.extend(
                region_patches(obj, shape=shape, meters_per_pixel=mpp, patch_size_m=spec.patch_size_m or DEFAULT_PATCH_M)
            )
        else:
            x0, y0, x1, y1 = obj.bbox
            extent = 0.5 * math.hypot(x1 - x0, y1 - y0) * mpp
            targets.append(_Target(obj.id, object_position(obj, mpp), obj.id, None, label, extent))
    if spec.count is not None and len(targets) > spec.count:
        if chosen.anchor_distance:  # "the box at the loading dock": nearest to the anchor
            targets.sort(key=lambda t: (chosen.anchor_distance.get(t.object_id or "", math.inf), t.key))
        else:
            cx, cy = _fleet_centre(fleet)
            targets.sort(key=lambda t: (math.hypot(t.position[0] - cx, t.position[1] - cy), t.key))
        targets = targets[: spec.count]
    return targets


def _at_the_source(spec: TaskSpec, semantic_map: SemanticMap, fleet: Fleet, mpp: float) -> Selection:
    """A pickup of a thing the map does not show, at a place the words name ("the stakes from the site office": a
    box near the office): flown at that place, the one called so or else the one nearest the fleet."""
    cx, cy = _fleet_centre(fleet)
    for qualifier in spec.qualifiers:
        relation, _, anchor = qualifier.partition(":")
        if not anchor or relation not in ("near", "at", "in", "on"):
            continue
        places = by_class_and_name(semantic_map, anchor, anchor)
        if places:
            first = nearest_first([(o.id, object_position(o, mpp)) for o in places], (cx, cy))[0]
            place = next(o for o in places if o.id == first)
            what = spec.name or spec.target_class or "the load"
            note = f"{spec.id}: no {what!r} on the map: picked up at {place.id!r} ('{qualifier}')"
            return Selection([place], notes=[note])
    return Selection([])


def _couple(first: list[_Target], second: list[_Target]) -> tuple[list[_Target], list[_Target]]:
    """Targets of a pair's two items, one to one: a single side is replicated; otherwise each second
    target meets its nearest first target (one water source per fire, the closest)."""
    if len(first) == len(second) or not first or not second:
        return first, second
    if len(first) == 1:
        return [first[0]] * len(second), second
    if len(second) == 1:
        return first, [second[0]] * len(first)

    return [_nearest(first, t) for t in second], second


def _nearest(candidates: list[_Target], t: _Target) -> _Target:
    """The candidate nearest to ``t``, ties by key."""
    return min(candidates, key=lambda f: (math.hypot(f.position[0] - t.position[0], f.position[1] - t.position[1]), f.key))


def _standoff_hint(target: _Target, standoff_m: float, toward: tuple[float, float]) -> tuple[float, float]:
    """A point at extent + standoff from the target, on the side facing ``toward`` [m]."""
    dx, dy = toward[0] - target.position[0], toward[1] - target.position[1]
    norm = math.hypot(dx, dy) or 1.0
    reach = target.extent_m + standoff_m
    return (round(target.position[0] + dx / norm * reach, 3), round(target.position[1] + dy / norm * reach, 3))


def carried_class(item: str | None) -> str | None:
    """The ontology class of what a delivery carries, when it is a thing one can pick up: a carried thing ('medical
    supplies', 'battery' -> box), a drone or an animal, or a thing outside the ontology ('radio'); never a person, a
    place or a region."""
    if not item or not item.strip():
        return None
    said = _said(item)  # 'five sandbags' is a sandbag: the number is the delivery's item_count
    cls = normalise_label(said)
    if cls not in CLASS_PLANNING:
        from app.mission.phrases import singular  # lemma tables: loaded only for a name outside the ontology

        words = said.split()
        cls = normalise_label(" ".join([*words[:-1], singular(words[-1].lower())]))
    if cls in CLASS_PLANNING and (CLASS_PLANNING[cls] != Planning.uncertain or cls == "person"):
        return None
    return cls


def _fresh_id(base: str, used: set[str]) -> str:
    """``base``, or ``base_2``, ``base_3`` ... the first that ``used`` does not hold; it is added to ``used``."""
    pid, c = base, 1
    while pid in used:
        c += 1
        pid = f"{base}_{c}"
    used.add(pid)
    return pid


def draft_pickups(spec: MissionSpec, semantic_map: SemanticMap, existing_ids: Sequence[str] = ()
                  ) -> tuple[MissionSpec, list[TaskSpec], list[str]]:
    """A delivery the words gave no source for (CONVENTIONS.md, session 7: no pickup paired) takes its load from the
    map: a pickup is drafted at the objects of the carried thing's class (those carrying its name, when any do), paired
    with the delivery and sharing its priority, order, capabilities and UAVs. With no such object on the map the
    delivery stays alone: the payload is loaded at home. Returns the spec with the pickups, the drafted pickups and a
    note for each delivery. A spec that lists a pickup no delivery pairs with is taken as written."""
    paired = {t.pair_with for t in spec.tasks if t.pair_with}
    if any(t.kind == TaskKind.pickup and t.id not in paired for t in spec.tasks):
        return spec, [], []
    used = {t.id for t in spec.tasks} | set(existing_ids)
    tasks, drafted, notes = list(spec.tasks), [], []
    for k, item in enumerate(spec.tasks):
        if item.kind != TaskKind.deliver or item.pair_with is not None:
            continue
        cls = carried_class(item.item)
        if cls is None:
            continue
        own = set(item.object_ids or ())
        sources = [o for o in semantic_map.objects if normalise_label(o.label) == cls and o.id not in own]
        sources = [o for o in sources if name_matches(o, item.item or "")] or sources
        if not sources:
            home = ("each trip loads at a home pad" if (item.item_count or 0) > 1 else "it is loaded at home")
            notes.append(f"{item.id}: no {item.item!r} on the map and no source stated: {home}")
            continue
        pid = _fresh_id(f"pickup_{cls}"[:80], used)
        pickup = TaskSpec(id=pid, kind=TaskKind.pickup, object_ids=[o.id for o in sources],
                          count=None,  # several things: each unit takes its own source (ground_mission)
                          capabilities=item.capabilities, priority=item.priority, required=item.required,
                          after=list(item.after), payload_kg=item.payload_kg, uavs=item.uavs, item=item.item,
                          source=item.source)
        drafted.append(pickup)
        tasks[k] = item.model_copy(update={"pair_with": pid})
        tasks.append(pickup)
        shown = ", ".join(o.id for o in sources[:5]) + (" ..." if len(sources) > 5 else "")
        notes.append(f"{item.id}: no source stated for {item.item!r}: picked up at the map's {cls} ({shown}), "
                     f"as {pid!r}")
    if not drafted:
        return spec, [], notes
    return spec.model_copy(update={"tasks": tasks}), drafted, notes


def _said(item: str | None) -> str:
    """What a delivery carries, without the number the words gave ('five sandbags' -> 'sandbags')."""
    words = (item or "").split()
    if len(words) > 1 and (words[0].isdigit() or words[0].lower() in NUMBER_WORDS):
        words = words[1:]
    if len(words) > 2 and words[0].lower() in ("a", "an") and words[1].lower() in ("couple", "few", "dozen", "pair") \
            and words[2].lower() == "of":
        words = words[3:]
    return " ".join(words) or "loads"


def _capable(fleet: Fleet, item: TaskSpec, caps: Iterable[str]) -> list[UAV]:
    """Operational UAVs that may fly a unit of ``item``: allowed, with the capabilities and the payload it needs."""
    need = set(caps)
    return [u for u in fleet.uavs if u.operational and (item.uavs is None or u.id in item.uavs)
            and need <= set(u.capabilities) and item.payload_kg <= u.payload_kg + 1e-9]


def _probe(item: TaskSpec) -> Task:
    return Task(id="unit", kind=TaskKind.deliver, target=TaskTarget(position=(0.0, 0.0)), payload_kg=item.payload_kg)


def _home_pads(uavs: Sequence[UAV]) -> list[_Target]:
    """The home pads of ``uavs``, one per place: where a load 'loaded at home' is taken on each trip."""
    pads: dict[tuple[float, float], _Target] = {}
    for uav in uavs:
        x, y = uav.home_point
        pads.setdefault((round(x, 2), round(y, 2)), _Target(f"home_{uav.id}", (float(x), float(y)), None, None, None))
    return list(pads.values())


def _fleet_units(uavs: Sequence[UAV], fleet: Fleet, item: TaskSpec, dests: Sequence[_Target],
                 sources: Sequence[_Target]) -> tuple[int | None, str]:
    """An upper bound on the units ``uavs`` can fly in one mission (None: no bound), and how it was reckoned: per UAV
    the units a trip carries (its bay over a unit's load) times the trips its battery above the reserve allows, a
    trip costing at least the two services' energy and the straight way from the nearest source to the nearest
    destination and back (never less than it costs, so the bound never cuts a unit that could fly)."""
    probe = _probe(item)
    d_min = min(math.hypot(a.position[0] - b.position[0], a.position[1] - b.position[1]) for a in dests for b in sources)
    service = sum(spec_energy if spec_energy is not None else service_defaults(kind)[1]
                  for kind, spec_energy in ((TaskKind.pickup, None), (TaskKind.deliver, item.service_energy)))
    total, per_trip = 0, []
    for uav in uavs:
        carry = max(bay(uav) // max(unit_load(uav, probe), 1), 1)
        per_trip.append(carry)
        cycle = service + 2 * d_min * uav.energy_per_m
        if cycle <= 0:
            return None, ""
        left = uav.battery - fleet.reserve_of(uav)
        total += carry * (math.floor(left / cycle) + 1 if left > 0 else 0)
    carries = f"{min(per_trip)}" if min(per_trip) == max(per_trip) else f"{min(per_trip)}-{max(per_trip)}"
    return total, (f"the fleet can carry at most {total} in one mission ({len(uavs)} capable UAV{'s' if len(uavs) > 1 else ''}, {carries} a trip, "
                   f"the trips their batteries allow)")


def _spread(dests: Sequence[_Target], n: int) -> list[_Target]:
    """``n`` units over the destinations in turn (the first ones get one more when n does not divide), numbered
    u1..un: each unit is a target of its own."""
    k = len(dests)
    shares = [n // k + (1 if i < n % k else 0) for i in range(k)]
    units, u = [], 0
    for dest, share in zip(dests, shares):
        for _ in range(share):
            u += 1
            units.append(replace(dest, key=f"{dest.key}.u{u}"))
    return units


def _unit_sources(sources: Sequence[_Target], units: Sequence[_Target], *, distinct: bool = True
                  ) -> tuple[list[_Target], int]:
    """Each unit's source: one of its own while the map has enough, the nearest to its destination first, then
    the nearest again (a source shown fewer times than asked is taken to hold several); not ``distinct`` (home
    pads, which hold the whole load): always the nearest. Keys follow the units' numbers. Returns the sources and
    how many units took a source again."""
    free, out, again = (list(sources) if distinct else []), [], 0
    for unit in units:
        src = _nearest(free or list(sources), unit)
        if free:
            free.remove(src)
        else:
            again += 1
        out.append(replace(src, key=f"{src.key}.{unit.key.rsplit('.', 1)[-1]}"))
    return out, again


def _expand_units(spec: MissionSpec, targets: dict[str, list[_Target]], fleet: Fleet, result: GroundingResult,
                  max_leaves: int | None, used: set[str],
                  capability_table: Mapping[tuple[str, str], Sequence[str]] | None) -> tuple[MissionSpec, set[str]]:
    """Deliveries of several things as units (module doc): rewrites ``targets`` of each such delivery and its pickup
    (drafting a pickup at the home pads when the load has no source on the map). Returns the spec with those pickups
    and the ids whose targets are already paired unit to unit."""
    several = [d for d in spec.tasks if d.kind == TaskKind.deliver and (d.item_count or 0) > 1 and targets[d.id]]
    if not several:
        return spec, set()
    by_id = {t.id: t for t in spec.tasks}
    drafted = {p.id for p in result.drafted}
    own = {d.id for d in several} | {d.pair_with for d in several if d.pair_with}
    others = sum(len(targets[t.id]) for t in spec.tasks if t.id not in own)
    budget = MAX_UNITS if max_leaves is None else max((max_leaves - others) // 2, 0)
    tasks, handled = list(spec.tasks), set()
    for d in several:
        n, dests = int(d.item_count or 1), targets[d.id]
        pickup = by_id.get(d.pair_with) if d.pair_with else None
        caps = d.capabilities if d.capabilities is not None else infer_capabilities(d.kind, dests[0].label or d.target_class,
                                                                                   capability_table)
        uavs = _capable(fleet, d, caps)
        if pickup is not None:
            sources = targets[pickup.id]
            if not sources:
                continue  # the pairing says its pickup found nothing
        elif uavs:
            sources = _home_pads(uavs)
        else:
            continue  # no UAV can fly it: one leaf a destination, deferred with its reason by the planner
        reach = [*sources, *(_home_pads(uavs) if pickup is not None and pickup.id in drafted else [])]
        bound, how = _fleet_units(uavs, fleet, d, dests, reach) if uavs else (0, "no capable UAV")
        limit = min(n, budget if bound is None else min(bound, budget))
        cut = None
        if limit < n:
            cut = how if bound is not None and bound <= budget else (
                f"the mission's leaf budget ({max_leaves} leaf tasks) leaves room for {budget}" if max_leaves is not None
                else f"at most {MAX_UNITS} units are expanded in one mission")
            result.notes.append(f"{d.id}: {limit} of {n} {_said(d.item)} expanded into units: {cut}")
        budget -= limit
        units = _spread(dests, limit) if limit else []
        stated = pickup is not None
        if pickup is None:
            pid = _fresh_id(f"load_{d.id}"[:90], used)
            pickup = TaskSpec(id=pid, kind=TaskKind.pickup, capabilities=d.capabilities, priority=d.priority,
                              required=d.required, after=list(d.after), payload_kg=d.payload_kg, uavs=d.uavs,
                              item=d.item, source=d.source)
            tasks.append(pickup)
            tasks[tasks.index(by_id[d.id])] = d.model_copy(update={"pair_with": pid})
            result.drafted.append(pickup)
            pads = ", ".join(t.key for t in sources[:5]) + (" ..." if len(sources) > 5 else "")
            result.notes.append(f"{d.id}: {_said(d.item)} are loaded at the home pad nearest each destination "
                                f"({pads}), one trip after another, as {pid!r}")
        if stated and pickup.id in drafted and len(sources) < len(units) and uavs:
            # the map's things of the carried class are one a unit: the rest is loaded at the home pads
            pads = _home_pads(uavs)
            picks = _unit_sources(sources, units[: len(sources)])[0] + _unit_sources(pads, units[len(sources):],
                                                                                     distinct=False)[0]
            result.notes.append(f"{d.id}: the map shows {len(sources)} {_said(d.item)} for {len(units)} units: "
                                f"{len(units) - len(sources)} are loaded at the home pad nearest their destination")
        else:
            picks, again = _unit_sources(sources, units, distinct=stated)
            if again and stated:
                result.notes.append(f"{d.id}: {again} of {len(units)} units are taken again at a source already used "
                                    f"(the words name {len(sources)}; a stated source is taken to hold several)")
        targets[d.id], targets[pickup.id] = units, picks
        handled |= {d.id, pickup.id}
        where = d.name or d.target_class or ",".join(d.object_ids or []) or "the point"
        result.deliveries.append(Delivery(d.id, _said(d.item), where, n, cut=cut))
    return spec.model_copy(update={"tasks": tasks}), handled


def delivery_lines(deliveries: Sequence[Delivery], plan, done: Iterable[str] = (),
                   reasons: Mapping[str, str] | None = None) -> list[dict]:
    """Per delivery of several things: how many of those asked the plan flies, and why the others are not
    ("deliver_levee: 5 of 5 sandbags to levee"). ``done``: units already delivered (a replan keeps them);
    ``reasons``: why a unit is not (a run's unfinished statuses), over the plan's deferral reasons."""
    planned = {t for r in plan.routes for t in r.tasks} | set(done)
    reason = {d.task: d.reason.value for d in plan.deferred} | dict(reasons or {})
    out = []
    for d in deliveries:
        flown = [leaf for leaf in d.leaves if leaf in planned]
        left = [leaf for leaf in d.leaves if leaf not in planned]
        line = f"{d.spec}: {len(flown)} of {d.asked} {d.item} to {d.destination}"
        why = []
        if left:
            counts: dict[str, int] = {}
            for leaf in left:
                counts[reason.get(leaf, "not planned")] = counts.get(reason.get(leaf, "not planned"), 0) + 1
            why.append(f"{len(left)} deferred (" + ", ".join(f"{r}: {c}" for r, c in counts.items()) + ")")
        if len(d.leaves) < d.asked:
            why.append(f"{d.asked - len(d.leaves)} not expanded: {d.cut}")
        out.append({"task": d.spec, "item": d.item, "to": d.destination, "asked": d.asked, "expanded": len(d.leaves),
                    "planned": len(flown), "unplanned": left, "line": line + ("; " + "; ".join(why) if why else "")})
    return out


def ground_mission(
    spec: MissionSpec,
    semantic_map: SemanticMap,
    *,
    fleet: Fleet,
    shape: tuple[int, int],
    meters_per_pixel: float,
    existing_ids: Sequence[str] = (),
    find_entity: FindEntity | None = None,
    near_m: float = DEFAULT_NEAR_M,
    capability_table: Mapping[tuple[str, str], Sequence[str]] | None = None,
    max_leaves: int | None = None,
) -> GroundingResult:
    """Expand every spec item into leaf tasks; relations are mapped leaf to leaf.

    ``find_entity(label)`` is targeted grounding: asked for each entity the map lacks, its objects
    join the map for this mission (``discovered``). ``near_m`` [m] bounds 'near:' qualifiers.
    ``max_leaves`` bounds the leaves deliveries of several things expand into (module doc).
    """
    spec_ids = {s.id for s in spec.tasks}
    for item in spec.tasks:
        for ref in [*item.after, *([item.pair_with] if item.pair_with else [])]:
            if ref not in spec_ids and ref not in existing_ids:
                raise GroundingError(f"refers to unknown mission task {ref!r}", where=f"tasks[{item.id}]")

    spec, drafted, drafting_notes = draft_pickups(spec, semantic_map, existing_ids)
    result = GroundingResult(tasks=[], notes=drafting_notes, drafted=drafted)
    working = semantic_map

    def targets_of(item: TaskSpec) -> list[_Target]:
        return _targets(item, working, shape, meters_per_pixel, fleet, near_m, result.notes)

    targets = {s.id: targets_of(s) for s in spec.tasks}
    if find_entity is not None:
        for item in spec.tasks:
            if targets[item.id] or item.object_ids is not None or item.target_class is None:
                continue
            known = {o.id for o in working.objects}
            found = [o for o in find_entity(item.name or item.target_class) if o.id not in known]
            if found:
                result.discovered.extend(found)
                working = working.model_copy(update={"objects": [*working.objects, *found]})
                targets[item.id] = targets_of(item)
    used = {t.id for t in spec.tasks} | set(existing_ids)
    spec, units = _expand_units(spec, targets, fleet, result, max_leaves, used, capability_table)
    for item in spec.tasks:
        what = item.target_class or ",".join(item.object_ids or []) or "a position"
        if not targets[item.id] and item.id not in units:
            result.missing.append((item.id, item.name or what))
        elif item.id in units:
            continue  # a unit's source may serve several (noted), its destinations were counted as asked
        elif item.count is not None and len({t.object_id for t in targets[item.id]}) < item.count:
            found = len({t.object_id for t in targets[item.id]})
            result.missing.append((item.id, f"{item.count - found} more {item.name or what} ({item.count} asked)"))

    # Pairs one to one: a single side is replicated; unequal sides meet their nearest.
    seconds = [s for s in spec.tasks if s.pair_with and s.pair_with in targets and s.id not in units]
    nearest_sources = {d.id for d in drafted if d.count is None}  # one each, from the nearest (no count stated)
    unpaired: set[str] = set()
    for item in seconds:
        first, second = targets[item.pair_with], targets[item.id]
        if second and not first:
            result.notes.append(f"{item.id}: its pair {item.pair_with!r} has no target, so it is not grounded")
            result.missing.append((item.id, f"a target for {item.pair_with!r}"))
            unpaired.add(item.id)
            continue
        if item.pair_with in nearest_sources and len(first) > 1:
            # a load taken from the map: each delivery from the source nearest to it
            targets[item.pair_with] = [_nearest(first, t) for t in second]
            continue
        targets[item.pair_with], targets[item.id] = _couple(first, second)
    for item_id in unpaired:
        targets[item_id] = []

    def leaf_id(item_id: str, index: int, target: _Target) -> str:
        replicated = len({t.key for t in targets[item_id]}) < len(targets[item_id])
        return f"{item_id}.{index}" if replicated or target.key == "point" else f"{item_id}.{target.key}"

    for item in spec.tasks:
        result.leaves[item.id] = [leaf_id(item.id, k, t) for k, t in enumerate(targets[item.id])]
    for delivery in result.deliveries:
        delivery.leaves = list(result.leaves[delivery.spec])

    centre = _fleet_centre(fleet)
    for item in spec.tasks:
        time_s, energy = service_defaults(item.kind)
        paired_first = item.pair_with if item.pair_with in result.leaves else None
        for k, target in enumerate(targets[item.id]):
            leaf = result.leaves[item.id][k]
            after: list[str] = []
            for ref in item.after:
                after.extend(result.leaves.get(ref, [ref]))
            caps = item.capabilities
            if caps is None:
                caps = infer_capabilities(item.kind, target.label or item.target_class, capability_table)
            pair = result.leaves[paired_first][k] if paired_first else None
            if item.standoff_m is not None and target.key != "point":
                result.standoff_hints[leaf] = _standoff_hint(target, item.standoff_m, centre)
            result.tasks.append(
                Task(
                    id=leaf,
                    parent=item.id,
                    kind=item.kind,
                    target=TaskTarget(object_id=target.object_id, patch_id=target.patch_id, position=target.position,
                                      extent_m=round(target.extent_m, 3)),
                    capabilities=caps,
                    priority=item.priority,
                    required=item.required,
                    service_time_s=item.service_time_s if item.service_time_s is not None else time_s,
                    service_energy=item.service_energy if item.service_energy is not None else energy,
                    after=[a for a in after if a != pair],
                    pair=pair,
                    standoff_m=item.standoff_m,
                    payload_kg=item.payload_kg,
                    uavs=item.uavs,
                )
            )
    return result
