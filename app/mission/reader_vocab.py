"""Word tables of the tolerant reader (:mod:`.reader`): task triggers, adjunct markers, instruments,
home and avoid phrases, and the modifiers a class name drops. Data only; multi-word entries are strings.
"""

from __future__ import annotations

import re

from app.domain.tasks import TaskKind
from app.mission import lexicon

K = TaskKind

#: verb phrase (base form) -> task kind: the one table (lexicon.VERBS), less the verbs only the strict grammar reads
TASK_VERBS: dict[str, TaskKind] = {p: k for p, k in lexicon.VERBS.items() if p not in lexicon.STRICT_ONLY_VERBS}
#: nouns that act as a task ("thermal imagery of ...", "lidar scan of ...") -> kind
TASK_NOUNS: dict[str, TaskKind] = dict(lexicon.NOMINALS)  # the one table (lexicon.TASK_NOUNS), and the gerunds below


def gerund(verb: str) -> str:
    """'monitor' -> 'monitoring', 'survey' -> 'surveying', 'scan' -> 'scanning', 'image' -> 'imaging'."""
    if verb.endswith("e") and not verb.endswith("ee"):
        return verb[:-1] + "ing"
    syllables = len(re.findall(r"[aeiouy]+", verb))
    if (syllables == 1 or verb.endswith("rol")) and verb[-1] not in "aeiouwxy" and verb[-2] in "aeiou" and (
            verb[-3] not in "aeiou"):
        return verb + verb[-1] + "ing"  # one short syllable, or a stressed last one: scanning, patrolling
    return verb + "ing"


#: the gerund of a one-word task verb is a task noun too ("continuous monitoring of junction 12", "filming of")
GERUND_NOUNS: dict[str, TaskKind] = {g: kind for verb, kind in TASK_VERBS.items() if " " not in verb and kind in {
    K.inspect, K.photograph, K.scan, K.patrol, K.clean} and (g := gerund(verb)) not in TASK_NOUNS and g not in {
    "reading", "recording", "covering", "looking", "checking", "observing", "circling"} and verb not in {
    "lidar", "photo", "recon", "video", "image", "snap", "shoot", "capture"}}
TASK_NOUNS.update(GERUND_NOUNS)  # a gerund is a task noun only before 'of' (reader_phrases.noun_trigger)
#: a task noun right after these words is a noun phrase head, not a task ("the survey markers")
NOUN_TASK_BLOCKERS = frozenset({"survey", "check", "run", "watch", "drop", "map", "capture", "visual", "search"})

#: instrument words -> the sensing capability they name (replacing the kind's default)
INSTRUMENTS = lexicon.INSTRUMENTS  # the one table of instrument words (lexicon.py)
SENSING_KINDS = frozenset({K.visit, K.inspect, K.photograph, K.scan, K.patrol})

#: sentence openers that chain it after the previous sentence's tasks
SEQUENCE_OPENERS = (
    "then", "and then", "after that", "afterwards", "afterward", "next", "finally", "lastly", "once that is done",
    "once that's done", "once done", "when done", "when that is done", "when finished", "once finished",
    "after this", "following that", "subsequently", "once complete", "when complete", "after which",
)
#: in-sentence connectors that start a new ordered group
SEQUENCE_CONNECTORS = (
    "and then", "then", "after that", "afterwards", "and afterwards", "followed by", "next", "and next",
    "and finally", "finally", "and lastly", "lastly", "after which", "and after that", "before moving on to",
)
#: words opening a subordinate clause (time, condition, purpose): never a task of its own
SUBORDINATORS = ("once", "when", "after", "before", "until", "till", "while", "as soon as", "whenever", "so that",
                 *(f"so {who}" for who in ("we", "i", "they", "you", "he", "she", "the", "our", "everyone", "people")),
                 "so", "because", "since", "as", "in case", "unless", "whilst", "as long as", "if", "provided")
#: verbs of subordinate clauses that refer to earlier tasks ("once you find her", "once the fire is out")
REFERENCE_VERBS: dict[str, tuple[TaskKind, ...]] = {
    "find": (K.scan, K.visit), "spot": (K.scan, K.visit), "locate": (K.scan, K.visit), "found": (K.scan, K.visit),
    "spotted": (K.scan, K.visit), "located": (K.scan, K.visit), "out": (K.suppress,), "extinguished": (K.suppress,),
    "suppressed": (K.suppress,),
}

#: optionality phrases: the one table's optional ones (lexicon.OPTIONAL_PHRASES)
OPTIONAL_PHRASES = tuple(p for p, required in lexicon.OPTIONAL_PHRASES.items() if not required)
#: priority phrases: the one table (lexicon.PRIORITY_PHRASES), less those only the strict grammar reads
PRIORITY_PHRASES: dict[str, int] = {p: v for p, v in lexicon.PRIORITY_PHRASES.items()
                                    if p not in lexicon.STRICT_ONLY_PRIORITY}
#: no-return and return phrases: the one tables (lexicon.NO_RETURN_TABLE, RETURN_TABLE), less those only the strict
#: grammar reads
NO_RETURN_PHRASES = tuple(p for p in lexicon.NO_RETURN_TABLE if p not in lexicon.STRICT_ONLY_RETURN)
HOME_WORDS = frozenset({"home", "base", "launch", "start", "landing pad", "home pad", "the start", "takeoff",
                        "take off", "launch point", "where you started", "the launch point", "home base"})
RETURN_PHRASES = tuple(p for p in lexicon.RETURN_TABLE if p not in lexicon.STRICT_ONLY_RETURN)
#: avoid phrases: the one table (lexicon.AVOID_PHRASES), less those only the strict grammar reads
AVOID_PHRASES = tuple(p for p in lexicon.AVOID_PHRASES if p not in lexicon.STRICT_ONLY_AVOID)
#: leading motion / light verbs: adjuncts, never a task ("head over to the woods and look for them")
MOTION_PHRASES = (
    "fly round", "fly around", "fly along", "fly to", "fly over to", "head over to", "head over", "head to",
    "go to", "go over to", "pop over to", "pop over", "nip over to", "get over to", "make your way to", "move to",
    "do a quick pass over", "do a pass over", "do a quick pass", "do me a favour and", "do me a favor and",
    "fly the", "go out to", "go and", "come and", "use", "using", "take care", "fly up", "fly out to",
)
EXCEPTIONS = ("except for", "except", "apart from", "but not", "but", "bar", "other than", "excluding", "save for",
              "aside from", "not including")

#: modifiers a class name drops (adjectives, directions, materials): "the old chapel" is a chapel
_DROP_MODIFIERS_WORDS = """
main north south east west northern southern eastern western upper lower inner outer far near old new oldest
newest big small large little tall tallest short temporary burnt burned flooded submerged fallen abandoned
gravel ore aggregate active whole entire spare nearby local central first second third last top bottom front
back left right overhead aerial high low quick close careful few several some many various other remaining
rogue stray missing lost overdue injured stranded trapped parked dirty dusty damaged collapsed broken
destroyed burning reachable accessible individual separate different current existing visible suspicious
dark black white red blue green yellow orange grey gray brown pink purple silver golden ground underground
indoor outdoor public private wooden metal concrete tiny huge giant nearest closest adjacent surrounding
cracked same
"""
DROP_MODIFIERS = frozenset(_DROP_MODIFIERS_WORDS.split())
#: measure / part words: a phrase headed by them names the class of what they measure or belong to
MEASURE_HEADS = frozenset({"rest", "remainder", "end", "ends", "whole", "length", "middle", "centre", "center",
                           "row", "rows", "block", "blocks", "section", "sections", "bay", "bays", "array",
                           "arrays", "strip", "strips", "line", "lines", "area", "areas", "zone", "zones", "part",
                           "parts", "side", "sides", "edge", "edges", "exterior", "surface", "top", "back",
                           "underside", "rear", "stretch", "stretches", "segment", "segments", "portion", "portions",
                           "foot", "cracks", "crack", "damage", "condition", "state",
                           "contents", "face",
                           # (a part is a thing of its own, CONVENTIONS.md "X of Y names X": blade, base, plate,
                           # tyre, facade, window are not here; an edge, side or top is where on the thing)
                           # collective nouns: "the queue of vehicles", "a pile of pallets" name their members
                           "queue", "queues", "group", "groups", "herd", "herds", "flock", "flocks", "pod", "pods",
                           "crowd", "crowds", "fleet", "convoy", "pile", "piles", "stack", "stacks", "cluster",
                           "clusters", "bunch", "swarm", "heap", "heaps", "set", "sets", "pair", "pairs",
                           "load", "loads", "batch", "batches", "collection", "string", "strings"})
#: two-word names whose head would otherwise map to another class ("valve house" is not a building)
COMPOUNDS = {
    "valve house": "valve_house", "marker post": "marker_post", "lamp post": "lamp_post", "sign post": "sign_post",
    "gate post": "gate_post", "lamppost": "lamp_post", "fence post": "fence_post", "ferry lane": "ferry_lane", "fire door": "fire_door",
    "pump house": "pump_house", "boiler house": "boiler_house", "power line": "power_line", "lifeguard hut":
    "lifeguard_hut", "site office": "site_office", "guard house": "guard_house", "control building": "building",
    "weather station": "weather_station", "lifeguard tower": "lifeguard_tower", "bell tower": "bell_tower",
    "water tower": "water_tower", "water trough": "water_trough", "water intake": "water_intake",
    "car park": "parking_lot", "car parks": "parking_lot", "parking lot": "parking_lot", "loading bay": "loading_dock",
    "loading dock": "loading_dock", "solar panel": "solar_panel", "panel row": "solar_panel",
    "panel rows": "solar_panel", "met mast": "met_mast", "town square": "town_square", "wind turbine": "wind_turbine",
    "fire road": "road", "access road": "road", "main road": "road", "high street": "road", "main street": "road",
    "gas pipeline": "pipeline", "fence line": "fence", "burn area": "burn_area", "crash site": "crash_site",
    "pallet rack": "rack", "storage rack": "rack", "fishing boat": "boat", "container ship": "boat",
    "wheat field": "crop_field", "corn field": "crop_field", "hay meadow": "grass", "sea surface": "water",
    "flood water": "water", "landing pad": "landing_pad", "cable corridor": "cable_corridor",
}
#: words after which a noun is read as a noun, never as a task verb
NOUN_CONTEXT = frozenset({"the", "a", "an", "this", "that", "these", "those", "its", "their", "our", "your", "my",
                          "his", "her", "of", "every", "each", "all", "any", "some", "no", "both"})
PREPOSITIONS = frozenset({
    "with", "from", "in", "on", "at", "near", "by", "for", "to", "of", "along", "around", "beside", "behind",
    "above", "over", "under", "below", "beneath", "except", "into", "onto", "across", "through", "via", "using",
    "inside", "outside", "within", "beyond", "between", "past", "off", "towards", "toward", "against", "next",
    "close", "round", "underneath", "opposite", "atop", "up", "down", "apart", "bar", "upon", "nearest", "closest",
    "among", "amongst", "like", "without", "during", "per", "about",
})
SPATIAL = {" ".join(p): rel for p, rel in lexicon.SPATIAL.items()} | {"nearest": "near"}  # the one table
#: anchors that only say where in a place, never a qualifier ("on the west side", "in sector 7")
NON_ANCHORS = frozenset({"side", "edge", "end", "sector", "level", "zone", "block", "part", "area", "corner",
                         "row", "bay", "lot", "plot", "grid", "square", "time", "night", "day", "morning",
                         "evening", "afternoon", "completion", "way", "moment", "minute", "battery", "standoff",
                         "trouble", "distress", "danger", "difficulty", "difficulties", "general", "particular",
                         # times of day and calendar words: "at dawn" says when, not where
                         "dawn", "dusk", "sunrise", "sunset", "noon", "midday", "midnight", "daybreak", "nightfall",
                         "twilight", "first light", "last light", "tonight", "today", "tomorrow", "weekend",
                         "hour", "hours", "week", "month", "shift", "lunchtime", "o'clock", "oclock", "once",
                         "monday", "tuesday", "wednesday", "thursday", "friday", "saturday", "sunday", "low tide",
                         "high tide", "tide",
                         # what a person wears: "a man in dark clothing" is no place
                         "clothing", "clothes", "jacket", "coat", "shirt", "hoodie", "uniform", "vest", "jumper",
                         "trousers", "jeans", "dress", "helmet", "wetsuit", "hat", "raincoat", "overalls"})
#: nouns ending in -ing (never a participle that ends a noun phrase)
ING_NOUNS = frozenset({"clothing", "ceiling", "railing", "railings", "housing", "crossing", "scaffolding", "flooring",
                       "wiring", "piping", "fencing", "decking", "signage", "cladding", "siding", "roofing",
                       "casing", "coupling", "bearing", "bearings", "fitting", "fittings", "mooring", "moorings",
                       "opening", "openings", "painting", "planting", "clearing", "clearings", "landing", "parking",
                       "building", "buildings", "lighting", "footing", "footings", "tubing", "grating"})
PRONOUNS_PERSON = frozenset({"him", "her", "them", "they", "each one", "everyone", "each of them", "all of them"})
PRONOUNS_THING = frozenset({"it", "its", "this", "that", "those", "these", "them", "one", "ones", "both", "there"})
_FILLER_WORDS_WORDS = """
please kindly could would can will you we i us me our hey hi hello hiya morning evening afternoon good
thanks thank cheers thx pls plz sorry ok okay alright team folks guys all everyone just quickly also too
really mind possibly maybe perhaps like want need needs should must shall might may lads again quick favour
"""
FILLER_WORDS = frozenset(_FILLER_WORDS_WORDS.split())
#: synonyms too short or too general to name the class of a closed compound ending in them ('towpath', 'airway')
NOT_COMPOUND_HEADS = frozenset({"path", "way", "lot", "bay", "dock", "kit", "bag", "man", "men", "car", "pad"})
