"""The grounded mission graph G = (V_U ∪ V_T ∪ V_O ∪ V_H, E) of paper §III-D, serialisable to JSON.

Nodes: UAVs, executable (leaf) tasks, grounded objects / recon patches, homes. Edges:
capability eligibility (eq. 10: C_req ⊆ C_i), semantic association (task -> object/patch),
precedence (``after``) and coupling (``pair``), home (UAV -> home), and reachability when a
feasibility table (from the planner) is supplied. Built from domain models only; no planning here.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass, field
from typing import Any

from app.domain.fleet import Fleet
from app.domain.semantic import SemanticMap
from app.domain.tasks import Task

#: (uav id, task id) -> None when feasible, else the planner's reason ("unreachable", "insufficient_energy", ...)
FeasibilityTable = Mapping[tuple[str, str], str | None]


@dataclass
class Node:
    id: str
    type: str  # uav | task | object | patch | home
    attrs: dict[str, Any] = field(default_factory=dict)


@dataclass
class Edge:
    source: str
    target: str
    type: str  # capability | association | precedence | pair | home | reachability
    attrs: dict[str, Any] = field(default_factory=dict)


@dataclass
class MissionGraph:
    nodes: list[Node]
    edges: list[Edge]

    def to_json(self) -> dict[str, Any]:
        return {"nodes": [asdict(n) for n in self.nodes], "edges": [asdict(e) for e in self.edges]}

    def edges_of(self, type_: str) -> list[Edge]:
        return [e for e in self.edges if e.type == type_]

    def eligible_uavs(self, task_id: str) -> list[str]:
        """UAVs whose capabilities cover the task (eq. 10)."""
        node = f"task:{task_id}"
        return [e.source.removeprefix("uav:") for e in self.edges
                if e.type == "capability" and e.target == node and e.attrs["eligible"]]


def build_mission_graph(
    tasks: Sequence[Task],
    fleet: Fleet,
    *,
    semantic_map: SemanticMap | None = None,
    feasibility: FeasibilityTable | None = None,
    include_ineligible: bool = False,
) -> MissionGraph:
    """G for a set of leaf tasks. Capability edges are listed for eligible pairs (and, with
    ``include_ineligible``, for the rest with the capabilities they miss)."""
    nodes: list[Node] = []
    edges: list[Edge] = []
    for uav in fleet.uavs:
        nodes.append(Node(f"uav:{uav.id}", "uav", {
            "capabilities": uav.capabilities, "position": list(uav.position), "battery": uav.battery,
            "state": uav.state.value, "payload_kg": uav.payload_kg}))
        nodes.append(Node(f"home:{uav.id}", "home", {"position": list(uav.home_point)}))
        edges.append(Edge(f"uav:{uav.id}", f"home:{uav.id}", "home"))
    objects: dict[str, Node] = {}
    for task in tasks:
        nodes.append(Node(f"task:{task.id}", "task", {
            "parent": task.parent, "kind": task.kind.value, "capabilities": task.capabilities,
            "priority": task.priority, "required": task.required, "position": list(task.target.position),
            "standoff_m": task.standoff_m, "inserted": task.inserted}))
        target = task.target
        if target.patch_id is not None:
            key, kind = f"patch:{target.patch_id}", "patch"
        elif target.object_id is not None:
            key, kind = f"object:{target.object_id}", "object"
        else:
            key, kind = None, None
        if key is not None and key not in objects:
            attrs: dict[str, Any] = {"position": list(target.position)}
            obj = semantic_map.get(target.object_id) if semantic_map and target.object_id else None
            if obj is not None:
                attrs.update(label=obj.label, bbox=list(obj.bbox))
            if kind == "patch":
                attrs["object_id"] = target.object_id
            objects[key] = Node(key, kind, attrs)
        if key is not None:
            edges.append(Edge(f"task:{task.id}", key, "association"))
        for before in task.after:
            edges.append(Edge(f"task:{before}", f"task:{task.id}", "precedence"))
        if task.pair:
            edges.append(Edge(f"task:{task.pair}", f"task:{task.id}", "pair", {"same_uav": True}))
        required = set(task.capabilities)
        for uav in fleet.uavs:
            missing = sorted(required - set(uav.capabilities))
            allowed = task.uavs is None or uav.id in task.uavs
            eligible = not missing and allowed and uav.operational
            if eligible or include_ineligible:
                edges.append(Edge(f"uav:{uav.id}", f"task:{task.id}", "capability", {
                    "eligible": eligible, "missing": missing, "allowed": allowed, "operational": uav.operational}))
            if feasibility is not None and (uav.id, task.id) in feasibility:
                reason = feasibility[(uav.id, task.id)]
                edges.append(Edge(f"uav:{uav.id}", f"task:{task.id}", "reachability",
                                  {"feasible": reason is None, "reason": reason}))
    nodes.extend(objects.values())
    return MissionGraph(nodes, edges)
