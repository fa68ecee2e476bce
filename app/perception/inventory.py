"""The open inventory: which classes perception looks for in a scene (paper §III-B).

The paper's VLM proposes an open semantic inventory guided by the scene profile. Here the
inventory is the union of a profile prior (keywords of ``Scenario.scene_profile`` mapped to
the classes such scenes hold), the nouns the mission names (instruction text and structured
task targets, normalised to the ontology) and the classes Phi must always see to keep the
grid safe, and the fleet's own UAVs and landing pads. It is a prior, not a closed vocabulary: an unknown profile falls back to every class.
"""

from __future__ import annotations

import re
from collections.abc import Iterable, Sequence

from app.domain.ontology import CLASS_PLANNING, normalise_label

#: profile keyword -> classes such scenes usually hold
PROFILE_PRIORS: dict[str, tuple[str, ...]] = {
    "agricultur": ("crop_field", "tree", "vegetation", "building", "shed", "road", "water", "vehicle", "person"),
    "farm": ("crop_field", "tree", "vegetation", "building", "shed", "road", "water", "vehicle", "person"),
    "urban": ("building", "roof", "road", "tree", "vegetation", "vehicle", "person", "water", "landing_pad"),
    "city": ("building", "roof", "road", "tree", "vegetation", "vehicle", "person", "water", "landing_pad"),
    "neighbo": ("building", "roof", "road", "tree", "vegetation", "vehicle", "person", "water"),
    "warehouse": ("rack", "box", "pillar", "wall", "vehicle", "person", "floor", "landing_pad", "table"),
    "indoor": ("rack", "box", "pillar", "wall", "table", "person", "floor"),
    "earthquake": ("damaged_structure", "debris", "building", "wall", "pillar", "table", "person", "vehicle", "road"),
    "office": ("building", "wall", "pillar", "table", "debris", "damaged_structure", "person", "box"),
    "disaster": ("damaged_structure", "debris", "building", "person", "vehicle", "fire", "smoke", "road"),
    "fire": ("fire", "smoke", "tree", "vegetation", "building", "vehicle", "person", "water", "road"),
    "rescue": ("person", "fire", "smoke", "vehicle", "debris", "tree", "vegetation", "water", "road"),
    "solar": ("solar_panel", "building", "road", "vegetation", "vehicle", "person"),
    "forest": ("tree", "vegetation", "road", "water", "fire", "smoke", "person"),
}

#: classes always looked for: missing them would put obstacles or hazards on free cells
SAFETY_CLASSES: tuple[str, ...] = ("building", "tree", "vehicle", "person", "fire", "smoke", "debris")

#: classes of the mission's own fleet, in view wherever it operates: the UAVs stand on their pads
FLEET_CLASSES: tuple[str, ...] = ("landing_pad", "uav")

_WORD = re.compile(r"[a-z][a-z\-]*")


def mission_nouns(text: str | None) -> list[str]:
    """Ontology classes named in free text, single words and two-word names ("solar panel")."""
    if not text:
        return []
    words = _WORD.findall(text.lower())
    found: list[str] = []
    candidates = [" ".join(words[i : i + 2]) for i in range(len(words) - 1)] + words
    for phrase in candidates:
        label = normalise_label(phrase)
        if label in CLASS_PLANNING and label not in found:
            found.append(label)
    return found


def open_inventory(
    *, scene_profile: str | None = None, instruction: str | None = None, targets: Iterable[str] = ()
) -> list[str]:
    """Classes to look for: profile prior + mission nouns + safety classes, in a stable order."""
    classes: list[str] = []

    def add(names: Sequence[str]) -> None:
        for name in names:
            label = normalise_label(name)
            if label in CLASS_PLANNING and label not in classes:
                classes.append(label)

    profile = (scene_profile or "").lower()
    matched = [prior for key, prior in PROFILE_PRIORS.items() if key in profile]
    for prior in matched:
        add(prior)
    add(mission_nouns(instruction))
    add(list(targets))
    add(mission_nouns(scene_profile))
    if not matched:
        add(list(CLASS_PLANNING))
    add(SAFETY_CLASSES)
    add(FLEET_CLASSES)
    return classes
