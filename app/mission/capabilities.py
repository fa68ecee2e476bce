"""Capability inference (verb + object -> required capabilities) and per-kind service defaults.

One table, in one place; ``extra`` rules from configuration are consulted first. A JSON file
(``AGENTICSWARM_CAPABILITY_TABLE_PATH``) adds or overrides rows::

    {"rules": [{"kind": "inspect", "target": "solar_panel", "capabilities": ["thermal_camera"]},
               {"kind": "photograph", "target": "*", "capabilities": ["camera"]}]}
"""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from pathlib import Path

from app.domain.ontology import normalise_label
from app.domain.tasks import TaskKind
from app.errors import InputError

#: (kind, object class or "*") -> capabilities. Specific rows win over "*" rows.
CAPABILITY_TABLE: dict[tuple[str, str], tuple[str, ...]] = {
    ("visit", "*"): ("camera",),
    ("visit", "person"): ("camera", "indicator"),
    ("inspect", "*"): ("camera",),
    ("inspect", "rack"): ("camera",),
    ("inspect", "debris"): ("scanner",),
    ("inspect", "damaged_structure"): ("camera",),
    ("visit", "survivor"): ("camera", "indicator"),
    ("photograph", "vehicle"): ("camera",),  # number-plate imagery
    ("photograph", "roof"): ("camera",),
    ("scan", "person"): ("camera",),  # searching for people is looking, not lidar
    ("patrol", "road"): ("camera",),
    ("photograph", "*"): ("camera",),
    ("scan", "*"): ("scanner",),
    ("patrol", "*"): ("camera",),
    ("clean", "*"): ("cleaning_kit",),
    ("pickup", "*"): ("payload",),
    ("deliver", "*"): ("payload",),
    ("suppress", "*"): ("water_tank",),
    ("collect_water", "*"): ("water_tank",),
}

#: kind -> (service time [s], service energy [battery fraction])
KIND_DEFAULTS: dict[str, tuple[float, float]] = {
    "visit": (2.0, 0.002),
    "inspect": (4.0, 0.004),
    "photograph": (3.0, 0.003),
    "scan": (3.0, 0.003),
    "patrol": (2.0, 0.002),
    "clean": (8.0, 0.01),
    "pickup": (4.0, 0.004),
    "deliver": (4.0, 0.004),
    "suppress": (6.0, 0.01),
    "collect_water": (5.0, 0.006),
}


def infer_capabilities(
    kind: TaskKind | str,
    target_class: str | None,
    extra: Mapping[tuple[str, str], Sequence[str]] | None = None,
) -> list[str]:
    """Capabilities a task of ``kind`` on ``target_class`` needs."""
    kind = str(kind)
    cls = normalise_label(target_class) if target_class else "*"
    for table in (extra or {}, CAPABILITY_TABLE):
        for key in ((kind, cls), (kind, "*")):
            if key in table:
                return sorted(set(table[key]))
    return []


def service_defaults(kind: TaskKind | str) -> tuple[float, float]:
    """(service time [s], service energy) for a kind when the mission gives none."""
    return KIND_DEFAULTS.get(str(kind), (2.0, 0.002))


def load_capability_table(path: str | Path) -> dict[tuple[str, str], tuple[str, ...]]:
    """Rows of a capability-table JSON file (see the module docstring); raises :class:`InputError`."""
    path = Path(path)
    try:
        data = json.loads(path.read_text())
        rows = data["rules"] if isinstance(data, dict) else data
        table = {}
        for k, row in enumerate(rows):
            kind = str(TaskKind(row["kind"]))
            target = "*" if row.get("target", "*") == "*" else normalise_label(row["target"])
            caps = row["capabilities"]
            if not isinstance(caps, list) or not all(isinstance(c, str) for c in caps):
                raise InputError("capabilities must be a list of names", where=f"{path}: rules[{k}]")
            table[(kind, target)] = tuple(sorted({c.strip().lower() for c in caps}))
        return table
    except (OSError, json.JSONDecodeError, KeyError, TypeError, ValueError) as exc:
        raise InputError(f"unreadable capability table: {exc}", where=str(path)) from None
