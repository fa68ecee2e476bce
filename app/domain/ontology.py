"""The mission ontology: classes, their planning semantics for Phi, and label normalisation.

One module holds it all (DESIGN.md). Free-form labels from people, models and
ground truth normalise to these classes before grounding, Phi and evaluation.
"""

from __future__ import annotations

import re
from enum import StrEnum
from functools import lru_cache


class Planning(StrEnum):
    free = "free"
    uncertain = "uncertain"
    occupied = "occupied"
    no_fly = "no_fly"


#: class -> planning semantics (the 2D grid assumes vertical clearance only over free classes)
CLASS_PLANNING: dict[str, Planning] = {
    **{c: Planning.occupied for c in (
        "building", "roof", "wall", "pillar", "rack", "table", "tree", "solar_panel",
        "vehicle", "debris", "damaged_structure", "shed", "fence", "container", "tank", "boat",
    )},
    **{c: Planning.no_fly for c in ("fire", "smoke")},
    **{c: Planning.uncertain for c in ("person", "box", "animal", "uav")},
    **{c: Planning.free for c in (
        "road", "water", "crop_field", "vegetation", "bridge", "landing_pad", "floor",
        "parking_lot", "grass", "soil", "helipad", "loading_dock", "pier",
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
    "street": "road", "asphalt": "road", "driveway": "road",
    "pond": "water", "lake": "water", "river": "water", "pool": "water", "reservoir": "water",
    "flame": "fire", "flames": "fire", "blaze": "fire", "wildfire": "fire",
    "crate": "box", "package": "box", "parcel": "box", "payload": "box", "battery": "box",
    "helipad": "landing_pad", "landing pad": "landing_pad", "home pad": "landing_pad",
    "barn": "shed", "hut": "shed",
    "drone": "uav", "multirotor": "uav", "quadcopter": "uav",
    # wider coverage for model and annotator vocabularies
    "lorry": "vehicle", "pickup": "vehicle", "jeep": "vehicle", "tractor": "vehicle", "motorcycle": "vehicle",
    "fire truck": "vehicle", "fire engine": "vehicle", "ambulance": "vehicle",
    "excavator": "vehicle", "trailer": "vehicle", "burning car": "vehicle", "burning vehicle": "vehicle",
    "persons": "person", "child": "person", "firefighter": "person", "injured person": "person",
    "debris pile": "debris", "rubble pile": "debris", "concrete debris": "debris", "fallen debris": "debris",
    "broken concrete": "debris", "building debris": "debris", "scrap": "debris",
    "collapsed structure": "damaged_structure", "destroyed building": "damaged_structure",
    "collapsed wall": "damaged_structure", "damaged roof": "damaged_structure", "damaged wall": "damaged_structure",
    "smoke plume": "smoke", "plume": "smoke", "haze": "smoke",
    "fire zone": "fire", "burning area": "fire", "burning vegetation": "fire",
    "building roof": "roof", "roof top": "roof",
    "solar": "solar_panel", "solar module": "solar_panel", "photovoltaic panel": "solar_panel",
    "rack row": "rack", "shelves": "rack", "storage shelf": "rack",
    "pallet": "box", "cardboard box": "box", "carton": "box", "supply box": "box", "crates": "box",
    "conifer": "tree", "palm": "tree", "tree canopy": "tree", "canopy": "tree",
    "grassland": "grass", "lawn": "grass", "meadow": "grass", "orchard": "vegetation", "forest": "vegetation",
    "woods": "vegetation", "scrub": "vegetation", "garden": "vegetation",
    "wheat field": "crop_field", "corn field": "crop_field", "cornfield": "crop_field", "crop row": "crop_field",
    "crop rows": "crop_field", "farm field": "crop_field", "plantation": "vegetation",
    "sidewalk": "road", "pavement": "road", "lane": "road", "highway": "road", "dirt road": "road",
    "canal": "water", "stream": "water", "creek": "water", "water tank": "tank", "water body": "water",
    "car park": "parking_lot", "parking": "parking_lot", "parking area": "parking_lot",
    "landing zone": "landing_pad", "launch pad": "landing_pad", "base": "landing_pad",
    "shipping container": "container",
    "ground": "soil", "dirt": "soil", "bare soil": "soil", "sand": "soil",
    "indoor floor": "floor", "concrete floor": "floor",
    "partition": "wall",
    # --- mission language (issue 5): plurals the suffix rules miss, phrasings operators use ---
    "medical supplies": "box", "medical supply": "box", "medical kit": "box", "medical kits": "box",
    "medkit": "box", "medkits": "box", "first aid kit": "box", "first aid kits": "box", "aid kit": "box",
    "aid kits": "box", "supplies": "box", "supply": "box", "med kit": "box", "medicine": "box",
    "boxes": "box", "packages": "box", "parcels": "box", "batteries": "box", "pallets": "box", "men": "person",
    "women": "person", "children": "person", "survivors": "person", "victims": "person", "casualties": "person",
    "humans": "person", "individuals": "person", "civilian": "person", "civilians": "person", "patient": "person",
    "patients": "person", "resident": "person", "residents": "person", "storage shelves": "rack",
    "shelving unit": "rack", "storage racks": "rack", "damaged structure": "damaged_structure",
    "damaged structures": "damaged_structure", "damaged buildings": "damaged_structure",
    "collapsed buildings": "damaged_structure", "ruins": "damaged_structure", "damaged houses": "damaged_structure",
    "collapsed structures": "damaged_structure", "structures": "building", "houses": "building", "homes": "building",
    "offices": "building", "warehouses": "building", "dwelling": "building", "dwellings": "building",
    "rooftops": "roof", "roofs": "roof", "pv": "solar_panel", "pv array": "solar_panel", "solar row": "solar_panel",
    "photovoltaic": "solar_panel", "cropland": "crop_field", "crop field": "crop_field", "paddock": "crop_field",
    "crop fields": "crop_field", "greenery": "vegetation", "bushes": "vegetation", "shrubs": "vegetation",
    "hedges": "vegetation", "undergrowth": "vegetation", "shrubbery": "vegetation", "brush": "vegetation",
    "ponds": "water", "lakes": "water", "rivers": "water", "water source": "water", "waterbody": "water",
    "fires": "fire", "blazes": "fire", "hotspot": "fire", "hotspots": "fire", "plumes": "smoke",
    "smoke cloud": "smoke", "smoke plumes": "smoke", "wreck": "debris", "autos": "vehicle", "parked car": "vehicle",
    "lorries": "vehicle", "parked cars": "vehicle", "pedestrians": "person", "workers": "person", "roadway": "road",
    "overpass": "bridge", "footbridge": "bridge", "flyover": "bridge", "viaduct": "bridge",
    "loading bay": "loading_dock", "dock": "loading_dock", "loading area": "loading_dock",
    "loading zone": "loading_dock", "support column": "pillar", "workbench": "table",

    # --- hyponyms operators use (issue 12; benchmarks/language/CONVENTIONS.md) ---
    **{w: "person" for w in (
        "hiker", "cyclist", "swimmer", "climber", "kayaker", "paddleboarder", "student", "steward", "passenger",
        "technician", "engineer", "foreman", "medic", "crew", "picker", "spectator", "teenager", "kid", "suspect",
        "burglar", "fisherman", "fishermen", "orienteer", "walker", "dog walker", "sailor", "adult", "family",
        "ppl", "anyone", "someone", "anybody", "somebody", "male", "female", "boy", "girl", "lad", "runner",
        "surfer", "rider", "driver", "diver", "motorist", "crowd", "visitor", "officer", "responder",
        "rescuer", "ranger", "farmer", "pilot", "casualty", "evacuee", "occupant", "intruder", "trespasser",
        "shopper", "resident", "tourist", "skier", "camper", "attendee", "scout", "canoeist", "jogger", "angler", "lifeguard", "paramedic", "marshal", "steward", "volunteer", "protester", "marcher", "staff",
    )},
    # people by role, sport and situation: a systematic group (as WordNet's person.n.01 hyponyms), not a bank's words
    **{w: "person" for w in (
        "porter", "caver", "potholer", "poacher", "hunter", "biker", "mountain biker", "motorcyclist", "rambler",
        "trekker", "mountaineer", "snowboarder", "bather", "sunbather", "beachgoer", "snorkeller", "windsurfer",
        "paddler", "rower", "fisher", "skipper", "mariner", "deckhand", "crew member", "crewman",
        "security guard", "nurse", "doctor", "teacher", "pupil", "schoolchild", "labourer", "laborer",
        "contractor", "inspector", "surveyor", "builder", "electrician", "miner", "logger", "forester",
        "gamekeeper", "shepherd", "herder", "farmhand", "gardener", "groundskeeper", "caretaker", "janitor",
        "cleaner", "commuter", "witness", "offender", "thief", "robber", "vandal", "fugitive", "escapee",
        "prisoner", "inmate", "rioter", "looter", "demonstrator", "squatter", "refugee", "migrant", "villager",
        "neighbour", "neighbor", "pensioner", "toddler", "baby", "infant", "youth", "supporter",
        "participant", "competitor", "athlete", "referee", "guest", "customer", "employee",
        "colleague", "team", "rescue team", "ground team", "search team", "crews", "police", "policeman",
        "policewoman", "firefighters", "soldier", "instructor", "lifeguards", "bystander", "onlooker",
        "pilgrim", "missing person", "persons", "teammate", "partygoer", "festivalgoer", "concertgoer",
        "elderly man", "elderly woman", "mother", "father", "son", "daughter", "husband", "wife", "friend",
        "stranger", "person in water", "piw", "mob", "group of people", "hikers", "swimmers",
    )},
    **{w: "boat" for w in (
        "ship", "yacht", "kayak", "ferry", "dinghy", "canoe", "lifeboat", "vessel", "trawler", "tug", "tugboat",
        "barge", "container ship", "fishing boat", "sailboat", "speedboat", "jet ski", "dredger", "tanker ship",
    )},
    **{w: "pier" for w in ("quay", "jetty", "wharf", "quayside", "pontoon", "landing stage", "mooring")},
    **{w: "vegetation" for w in (
        "vineyard", "vine", "vines", "wood", "woodland", "copse", "hedgerow", "thicket", "grove", "olive grove",
        "pine plantation", "treeline", "tree line", "scrubland", "heath", "moor", "moorland",
    )},
    **{w: "crop_field" for w in ("wheat", "corn", "maize", "barley", "paddocks", "crop", "arable field", "rice field")},
    **{w: "water" for w in ("sea", "harbour", "harbor", "bay water", "estuary", "lagoon", "sea surface", "ocean",
                             "quarry lake", "irrigation pond", "dam water", "floodwater", "flood water")},
    **{w: "animal" for w in (
        "dog", "cattle", "herd", "deer", "seal", "cow", "sheep", "horse", "bird", "livestock", "goat", "pig",
        "dairy herd", "stray dog", "calf", "fox", "wildlife",
    )},
    # animals and vehicles as systematic groups (wild, farm, birds, sea; road, farm, site, emergency)
    **{w: "animal" for w in (
        "bear", "wolf", "boar", "wild boar", "elk", "moose", "badger", "otter", "hare", "rabbit", "squirrel", "bat",
        "gull", "seagull", "heron", "swan", "goose", "geese", "duck", "eagle", "owl", "hawk", "crow", "pigeon",
        "whale", "dolphin", "porpoise", "shark", "turtle", "flock", "lamb", "ewe", "bull", "ox", "oxen", "donkey",
        "mule", "alpaca", "llama", "poultry", "chicken", "hen", "camel", "stag", "doe", "pony", "foal", "cattle herd",
        "wildfowl", "seabird", "creature", "mammal", "reptile", "pup", "cub", "chick", "puppy", "kitten", "fawn",
    )},
    **{w: "vehicle" for w in (
        "tractor", "trailer", "forklift", "excavator", "dumper", "loader", "fire engine", "fire truck",
        "police car", "patrol car", "squad car", "jeep", "suv", "pickup truck", "camper van", "caravan", "moped",
        "scooter", "motorcycle", "lorry", "articulated lorry", "hgv", "tanker truck", "combine harvester",
        "harvester", "atv", "golf cart", "tram", "train",
    )},
    **{w: "vehicle" for w in ("taxi", "motorbike", "dump truck", "haul truck", "coach", "minibus", "limo",
                               "car transporter", "digger", "bulldozer", "quad bike")},
    **{w: "building" for w in (
        "school", "hospital", "shop", "mall", "library", "church", "chapel", "farmhouse", "cabin",
        "residence hall", "bungalow", "factory", "hangar", "hotel", "apartment", "cottage", "store",
        "supermarket", "station building", "clinic", "museum", "gym", "stadium building", "terminal",
    )},
    # buildings by use (shops, services, halls): a systematic group, as WordNet's building.n.01 hyponyms
    **{w: "building" for w in (
        "bakery", "pharmacy", "chemist", "pub", "cafe", "restaurant", "sports hall", "town hall",
        "village hall", "church hall", "community centre", "leisure centre", "sports centre", "post office",
        "police station", "fire station", "dormitory", "dorm", "boathouse", "clubhouse", "pavilion", "mosque",
        "temple", "synagogue", "cathedral", "courthouse", "prison", "nursing home", "care home", "kindergarten",
        "nursery school", "college", "university building", "lecture hall", "workshop", "garage", "outbuilding",
    )},
    **{w: "road" for w in ("bypass", "freeway", "expressway", "interstate", "autobahn", "tollway", "turnpike",
                           "service road", "access road", "haul road", "farm track", "ringway")},
    **{w: "vegetation" for w in ("planting", "new planting", "sapling", "saplings", "seedling", "seedlings",
                                 "young trees", "regrowth", "coppice")},
    "smoke column": "smoke", "column of smoke": "smoke", "smoke columns": "smoke",
    # groups named by a collective noun are their members; more people and PV words
    **{w: "animal" for w in ("colony", "seal colony", "pod", "swarm", "herd of cattle", "gaggle", "brood")},
    **{w: "person" for w in ("couple", "elderly couple", "winemaker", "vintner", "whoever", "anyone else",
                             "everyone", "everybody", "group", "party", "search party", "hiking party")},
    **{w: "solar_panel" for w in ("module", "pv module", "solar module", "pv modules", "solar modules",
                                  "photovoltaic panel", "pv string")},
    "oak": "tree", "pine": "tree", "birch": "tree", "willow": "tree", "fencing": "fence", "fence line": "fence",
    "racking": "rack", "motorway": "road", "avenue": "road", "boulevard": "road", "carriageway": "road",
    "parking garage": "parking_lot", "lot": "parking_lot", "kit": "box", "sample": "box", "toolbox": "box",
    "first-aid kit": "box", "bag": "box",
}


@lru_cache(maxsize=4096)
def normalise_label(label: str) -> str:
    """Map a free-form label to an ontology class; unknown labels come back cleaned, unchanged. Memoised: a
    pure function of the string, called for every candidate instance (about 60 us a call)."""
    key = re.sub(r"[\s\-]+", " ", label.strip().lower().strip(".,;:"))
    key = re.sub(r"[_ ]\d+$", "", key)  # "tree_3", "tree 3" -> "tree"
    key = re.sub(r"^(a|an|the) ", "", key).replace("_", " ").strip()
    if key.replace(" ", "_") in CLASS_PLANNING:
        return key.replace(" ", "_")
    if key in SYNONYMS:
        return SYNONYMS[key]
    if key.endswith("es") and key[:-2].replace(" ", "_") in CLASS_PLANNING:
        return key[:-2].replace(" ", "_")
    if key.endswith("es") and key[:-2] in SYNONYMS:
        return SYNONYMS[key[:-2]]
    if key.endswith("s"):
        singular = key[:-1]
        if singular.replace(" ", "_") in CLASS_PLANNING:
            return singular.replace(" ", "_")
        if singular in SYNONYMS:
            return SYNONYMS[singular]
    if " " in key:
        # "red car", "burning vehicles", "small white building": the head noun decides.
        head = normalise_label(key.rsplit(" ", 1)[1])
        if head in CLASS_PLANNING:
            return head
    return key.replace(" ", "_")


def planning_of(label: str) -> Planning:
    """Planning semantics of a label; unknown classes are treated as occupied (the safe choice)."""
    return CLASS_PLANNING.get(normalise_label(label), Planning.occupied)


def is_obstacle(label: str) -> bool:
    """True for the classes Phi makes occupied or no-fly (unknown classes included)."""
    return planning_of(label) in (Planning.occupied, Planning.no_fly)
