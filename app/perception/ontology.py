"""The mission ontology: classes, their planning semantics for Phi, and label normalisation.

One module holds it all (DESIGN.md). Free-form labels from people, models and
ground truth normalise to these classes before grounding, Phi and evaluation.
"""

from __future__ import annotations

import re
from enum import StrEnum


class Planning(StrEnum):
    free = "free"
    uncertain = "uncertain"
    occupied = "occupied"
    no_fly = "no_fly"


#: class -> planning semantics (the 2D grid assumes vertical clearance only over free classes)
CLASS_PLANNING: dict[str, Planning] = {
    **{c: Planning.occupied for c in (
        "building", "roof", "wall", "pillar", "rack", "table", "tree", "solar_panel",
        "vehicle", "debris", "damaged_structure", "shed", "fence", "container", "tank",
    )},
    **{c: Planning.no_fly for c in ("fire", "smoke")},
    **{c: Planning.uncertain for c in ("person", "box", "animal", "uav")},
    **{c: Planning.free for c in (
        "road", "water", "crop_field", "vegetation", "bridge", "landing_pad", "floor",
        "parking_lot", "grass", "soil", "helipad", "loading_dock",
    )},
}

MISSION_CRITICAL: frozenset[str] = frozenset(
    {"person", "vehicle", "damaged_structure", "debris", "fire", "smoke"}
)

#: free-form name -> ontology class
SYNONYMS: dict[str, str] = {
    "car": "vehicle", "cars": "vehicle", "truck": "vehicle", "van": "vehicle", "bus": "vehicle",
    "automobile": "vehicle", "forklift": "vehicle", "suv": "vehicle", "pickup truck": "vehicle",
    "pedestrian": "person", "people": "person", "human": "person", "man": "person", "woman": "person",
    "victim": "person", "survivor": "person", "worker": "person", "casualty": "person",
    "rubble": "debris", "wreckage": "debris", "fragment": "debris",
    "collapsed building": "damaged_structure", "damaged building": "damaged_structure",
    "ruin": "damaged_structure", "damaged house": "damaged_structure",
    "house": "building", "structure": "building", "office": "building", "warehouse": "building",
    "rooftop": "roof",
    "solar panel": "solar_panel", "solar panels": "solar_panel", "panel": "solar_panel",
    "solar array": "solar_panel", "pv panel": "solar_panel",
    "shelf": "rack", "shelving": "rack", "storage rack": "rack", "pallet rack": "rack",
    "column": "pillar", "post": "pillar",
    "desk": "table",
    "bush": "vegetation", "shrub": "vegetation", "hedge": "vegetation",
    "crop": "crop_field", "crops": "crop_field", "field": "crop_field", "farmland": "crop_field",
    "street": "road", "asphalt": "road", "path": "road", "driveway": "road",
    "pond": "water", "lake": "water", "river": "water", "pool": "water", "reservoir": "water",
    "flame": "fire", "flames": "fire", "blaze": "fire", "wildfire": "fire",
    "crate": "box", "package": "box", "parcel": "box", "payload": "box", "battery": "box",
    "helipad": "landing_pad", "landing pad": "landing_pad", "home pad": "landing_pad",
    "barn": "shed", "hut": "shed",
    "drone": "uav", "multirotor": "uav", "quadcopter": "uav",
}


def normalise_label(label: str) -> str:
    """Map a free-form label to an ontology class; unknown labels come back cleaned, unchanged."""
    key = re.sub(r"[\s\-]+", " ", label.strip().lower())
    key = re.sub(r"_\d+$", "", key)  # "tree_3" -> "tree"
    if key.replace(" ", "_") in CLASS_PLANNING:
        return key.replace(" ", "_")
    if key in SYNONYMS:
        return SYNONYMS[key]
    if key.endswith("es") and key[:-2] in SYNONYMS:
        return SYNONYMS[key[:-2]]
    if key.endswith("s"):
        singular = key[:-1]
        if singular.replace(" ", "_") in CLASS_PLANNING:
            return singular.replace(" ", "_")
        if singular in SYNONYMS:
            return SYNONYMS[singular]
    return key.replace(" ", "_")


def planning_of(label: str) -> Planning:
    """Planning semantics of a label; unknown classes are treated as occupied (the safe choice)."""
    return CLASS_PLANNING.get(normalise_label(label), Planning.occupied)
