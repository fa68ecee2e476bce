"""The vocabulary of mission language the rules interpreter understands, as data.

Verbs and their synonyms map to task kinds; capability words map to UAV capabilities;
connectors map to ordering relations. Multi-word entries are tuples of words. Adding a
phrase here is all it takes to teach the interpreter a new way of saying something.
"""

from __future__ import annotations

import re

from app.domain.tasks import TaskKind

K = TaskKind

#: task verbs: the one table of verb phrases (base form) -> task kind, for both readers (inflections are generated;
#: irregular forms are listed): the strict grammar reads all of it, the tolerant reader (``reader_vocab.TASK_VERBS``)
#: all but :data:`STRICT_ONLY_VERBS`
VERBS: dict[str, TaskKind] = {
    # visit
    "visit": K.visit, "check on": K.visit, "fly to": K.visit, "go to": K.visit, "head to": K.visit,
    "travel to": K.visit, "reach": K.visit, "approach": K.visit, "attend to": K.visit, "assist": K.visit,
    "locate": K.visit, "find": K.visit, "drop by": K.visit, "stop by": K.visit, "fly over to": K.visit,
    "go and see": K.visit, "check up on": K.visit, "look in on": K.visit, "mark": K.visit,
    # inspect
    "inspect": K.inspect, "check": K.inspect, "examine": K.inspect, "assess": K.inspect, "evaluate": K.inspect,
    "look at": K.inspect, "look over": K.inspect, "investigate": K.inspect, "audit": K.inspect, "review": K.inspect,
    "check out": K.inspect, "read": K.inspect, "look closely at": K.inspect, "look": K.inspect,
    **{f"{verb} a {adj}look {prep}": K.inspect for verb in ("take", "have", "get") for adj in (
        "", "quick ", "close ", "closer ", "good ", "careful ", "proper ", "detailed ") for prep in ("at", "over")},
    **{f"{verb} a {adj}{noun} at": K.inspect for verb in ("take", "have", "get") for adj in ("", "quick ", "good ")
       for noun in ("peek", "squiz", "gander", "peep")},  # what new writers write (bank8, bank12: "have a peek at")
    "peek at": K.inspect, "eyeball": K.inspect,
    **{f"{verb} a {adj}{noun} {prep}": K.scan for verb in ("have", "do", "take") for adj in ("", "quick ", "good ")
       for noun in ("search", "scan", "sweep") for prep in ("of", "round", "around", "across")},  # bank13: "have a search of"
    # photograph
    "photograph": K.photograph, "image": K.photograph, "take pictures of": K.photograph,
    "take photos of": K.photograph, "take photographs of": K.photograph, "take images of": K.photograph,
    "take a picture of": K.photograph, "take a photo of": K.photograph, "snap": K.photograph,
    "capture images of": K.photograph, "film": K.photograph, "picture": K.photograph, "shoot": K.photograph,
    "record": K.photograph, "capture": K.photograph, "video": K.photograph, "photo": K.photograph,
    "take some photos of": K.photograph, "take some pictures of": K.photograph, "take a few photos of": K.photograph,
    "take a couple of photos of": K.photograph, "take some shots of": K.photograph, "get some shots of": K.photograph,
    "get photos of": K.photograph, "get pictures of": K.photograph, "get some photos of": K.photograph,
    "snap some photos of": K.photograph, "snap photos of": K.photograph, "take close up photos of": K.photograph,
    "take a few careful photos of": K.photograph, "take some aerial photos of": K.photograph,
    "take aerial photos of": K.photograph, "take some thermal pictures of": K.photograph,
    "take thermal photos of": K.photograph, "take thermal pictures of": K.photograph,
    "take thermal images of": K.photograph,
    **{f"{verb} {what} of": K.photograph for verb in ("take", "grab", "get") for what in (
        "a snap", "some snaps", "a shot", "a quick shot", "some footage", "footage", "a photo", "some pics", "a pic")},
    # scan
    "scan": K.scan, "survey": K.scan, "reconnoitre": K.scan, "reconnoiter": K.scan, "search": K.scan,
    "search for": K.scan, "look for": K.scan, "map": K.scan, "sweep": K.scan, "fly over": K.scan, "overfly": K.scan,
    "cover": K.scan, "explore": K.scan, "scout": K.scan, "recon": K.scan, "hunt for": K.scan, "comb": K.scan,
    "lidar": K.scan, "count": K.scan,
    # patrol
    "patrol": K.patrol, "monitor": K.patrol, "guard": K.patrol, "circle": K.patrol, "watch": K.patrol,
    "keep watch over": K.patrol, "keep an eye on": K.patrol, "observe": K.patrol, "overwatch": K.patrol,
    "keep watch along": K.patrol, "keep watch on": K.patrol,
    # clean
    "clean": K.clean, "wash": K.clean, "wipe": K.clean, "dust": K.clean, "scrub": K.clean, "clean up": K.clean,
    "rinse": K.clean,
    # pickup
    "pick up": K.pickup, "collect": K.pickup, "fetch": K.pickup, "grab": K.pickup, "retrieve": K.pickup,
    "get": K.pickup, "lift": K.pickup, "load": K.pickup, "pick": K.pickup,
    # deliver
    "deliver": K.deliver, "drop off": K.deliver, "bring": K.deliver, "transfer": K.deliver, "carry": K.deliver,
    "transport": K.deliver, "take": K.deliver, "drop": K.deliver, "supply": K.deliver, "give": K.deliver,
    "hand": K.deliver, "distribute": K.deliver, "ferry": K.deliver, "move": K.deliver, "airdrop": K.deliver,
    "send": K.deliver, "provide": K.deliver, "drop supplies to": K.deliver, "winch": K.deliver, "lower": K.deliver,
    "fly": K.deliver,
    # suppress
    "suppress": K.suppress, "put out": K.suppress, "extinguish": K.suppress, "fight": K.suppress, "douse": K.suppress,
    "quench": K.suppress, "spray": K.suppress, "tackle": K.suppress, "combat": K.suppress, "dampen": K.suppress,
    "hit": K.suppress, "water bomb": K.suppress, "knock down": K.suppress,
    # collect water
    "refill": K.collect_water, "collect water": K.collect_water, "fill up": K.collect_water,
    "get water": K.collect_water, "draw water": K.collect_water, "load water": K.collect_water,
    "fetch water": K.collect_water, "scoop water": K.collect_water, "take on water": K.collect_water,
    "gather water": K.collect_water, "pick up water": K.collect_water, "refill water": K.collect_water,
    "refill the water tank": K.collect_water, "refill the water tanks": K.collect_water,
    "refill water tanks": K.collect_water, "fill the water tanks": K.collect_water, "fill the tanks": K.collect_water,
    "fill up with water": K.collect_water, "refill with water": K.collect_water,
    "refill their tanks": K.collect_water, "refill its tank": K.collect_water, "tank up": K.collect_water,
    "take water": K.collect_water, "draw water from": K.collect_water, "collect some water": K.collect_water,
    "top up": K.collect_water, "fill": K.collect_water, "grab water": K.collect_water,
}
#: verbs the tolerant reader does not take as a task verb: words more often a noun before another noun ("dust
#: storm", "dust readings", "lift hill section"), which the tolerant reader, skipping what it cannot place, would
#: take for the action; the strict grammar, which must account for every word, reads "dust the panels"
STRICT_ONLY_VERBS = frozenset({"dust", "lift"})

#: task nouns: the one table of nouns that name a task ("thermal imagery of", "lidar scan of", "antenna audit", "pix
#: of", "a quick look"), for every reader: the strict grammar's light-verb nouns (:data:`NOMINALS`, "acquire
#: imagery of"), the tolerant reader's noun triggers (``reader_vocab.TASK_NOUNS``, which adds the gerunds of the task
#: verbs) and the verbless telegraphic items (``telegraphic``)
TASK_NOUNS: dict[str, TaskKind] = {
    **dict.fromkeys((
        "imagery", "images", "image", "pictures", "picture", "photos", "photo", "photographs", "photograph",
        "photography", "footage", "video", "shots", "shot", "snapshots", "snaps", "stills", "pix", "pics", "pic",
        "imaging", "closeups", "capture"), K.photograph),
    **dict.fromkeys(("inspection", "inspections", "insp", "check", "checks", "assessment", "examination", "audit",
                     "visual", "thermography"), K.inspect),
    **dict.fromkeys(("survey", "scan", "scans", "sweep", "search", "reconnaissance", "recon", "coverage", "mapping",
                     "map", "count", "census", "run", "orthomosaic", "mosaic", "photogrammetry", "flyover",
                     "overflight", "pass", "passes"), K.scan),
    **dict.fromkeys(("patrol", "patrols", "overwatch", "watch", "isr", "surveillance"), K.patrol),
    "visit": K.visit, "visits": K.visit,
    "delivery": K.deliver, "deliveries": K.deliver, "transfer": K.deliver, "drop": K.deliver,
    "pickup": K.pickup, "pick-up": K.pickup, "cleaning": K.clean, "clean": K.clean, "wash": K.clean,
}
#: task nouns only a verbless item reads ("Cattle count, north paddock.", "Culvert insp"): a reading with a verb
#: would take them for part of its object ("the cattle count")
VERBLESS_ONLY = frozenset({"pix", "pic", "insp", "count", "census", "audit", "shot"})
#: a light verb ("acquire", "carry out") + optional modifiers + a task noun acts as a verb
NOMINALS: dict[str, TaskKind] = {w: kind for w, kind in TASK_NOUNS.items() if w not in VERBLESS_ONLY}
LIGHT_VERBS = (
    "acquire", "capture", "take", "get", "collect", "gather", "obtain", "grab", "record", "conduct", "perform",
    "carry out", "do", "make", "run", "complete", "undertake", "execute", "provide", "fly", "produce", "shoot",
    "deliver", "ensure",
)

#: nominal modifiers allowed between a light verb and its noun ("number-plate imagery")
NOMINAL_MODIFIERS_MAX = 4

#: instrument words -> the sensing capability they name (replacing the kind's default): the one table, for the
#: tolerant reader (``reader_vocab.INSTRUMENTS``), the verbless items ("Thermal on strings 7 to 9"), the words a class
#: name never holds (``tidy``) and the UAV phrases (:data:`CAPABILITY_WORDS`)
INSTRUMENTS: dict[str, str] = {
    "hyperspectral": "scanner", "nir": "scanner",
    "ir": "thermal_camera", "infrared": "thermal_camera", "infared": "thermal_camera", "thermal": "thermal_camera",
    "flir": "thermal_camera", "heat": "thermal_camera",
    "lidar": "scanner", "laser": "scanner", "multispectral": "scanner", "ndvi": "scanner", "scanner": "scanner",
    "zoom": "camera", "camera": "camera", "video": "camera", "visual": "camera", "eo": "camera", "rgb": "camera",
    "optical": "camera", "cam": "camera", "camera's": "camera",
}


#: word -> capabilities it names in a UAV phrase ("the camera-and-indicator UAVs")
CAPABILITY_WORDS: dict[str, tuple[str, ...]] = {
    "camera": ("camera",), "cameras": ("camera",), "imaging": ("camera",), "photo": ("camera",),
    "inspection": ("camera",), "inspector": ("camera",), "photography": ("camera",), "vision": ("camera",),
    "indicator": ("indicator",), "indicators": ("indicator",), "marker": ("indicator",), "beacon": ("indicator",),
    "led": ("indicator",), "signalling": ("indicator",), "signaling": ("indicator",),
    "scanner": ("scanner",), "scanning": ("scanner",), "lidar": ("scanner",), "survey": ("scanner",),
    "heavy": ("payload",), "heavy-lift": ("payload",), "payload": ("payload",), "cargo": ("payload",),
    "delivery": ("payload",), "carrier": ("payload",), "lift": ("payload",), "gripper": ("payload",),
    "water": ("water_tank",), "tank": ("water_tank",), "water-tank": ("water_tank",), "firefighting": ("water_tank",),
    "fire-fighting": ("water_tank",), "firefighter": ("water_tank",), "sprayer": ("water_tank",),
    "fire": ("water_tank",), "fighting": ("water_tank",), "bomber": ("water_tank",),
    "cleaning": ("cleaning_kit",), "cleaner": ("cleaning_kit",), "washing": ("cleaning_kit",),
    "thermal": ("thermal_camera",), "infrared": ("thermal_camera",), "ir": ("thermal_camera",),
}
CAPABILITY_WORDS = {**{w: (cap,) for w, cap in INSTRUMENTS.items()}, **CAPABILITY_WORDS}
#: words allowed in a UAV phrase that name no capability
UAV_PHRASE_NEUTRAL = frozenset({
    "the", "our", "a", "an", "all", "any", "available", "capable", "equipped", "small", "big", "large", "light",
    "and", ",", "spare", "free", "idle", "other", "two", "both", "each", "every", "some", "of",
    "remaining", "suitable", "appropriate", "right", "dedicated", "kit", "kits", "lifting", "fitted",
})
UAV_NOUNS = frozenset({
    "uav", "uavs", "drone", "drones", "quadcopter", "quadcopters", "copter", "copters", "multirotor",
    "multirotors", "aircraft", "robot", "robots", "quads", "quad", "uas", "vehicles-in-the-air",
})
UAV_PHRASE_LEAD = frozenset({"with", "using", "use", "by", "via", "have", "send", "let", "assign", "task",
                             "deploy", "dispatch", "get", "employ", "utilise", "utilize", "on"})
UAV_PHRASE_TAIL = (("should",), ("must",), ("will",), ("shall",), ("can",), ("need", "to"), ("needs", "to"),
                   ("has", "to"), ("have", "to"), ("to",), ("only",))

#: connector phrase -> relation of the next unit to the previous group
SEQ, REV, AND = "seq", "rev", "and"
CONNECTORS: dict[tuple[str, ...], str] = {
    ("then",): SEQ, ("and", "then"): SEQ, ("after", "that"): SEQ, ("afterwards",): SEQ, ("afterward",): SEQ,
    ("next",): SEQ, ("followed", "by"): SEQ, ("subsequently",): SEQ, ("finally",): SEQ, ("lastly",): SEQ,
    ("before",): SEQ, ("and", "finally"): SEQ, ("and", "lastly"): SEQ, ("and", "afterwards"): SEQ,
    ("once", "done"): SEQ, ("when", "done"): SEQ, ("when", "finished"): SEQ, ("once", "finished"): SEQ,
    ("and", "after", "that"): SEQ, ("then", "also"): SEQ, ("prior", "to"): SEQ, ("and", "only", "then"): SEQ,
    ("only", "then"): SEQ, ("after", "which"): SEQ, ("before", "you"): SEQ, ("and", "next"): SEQ,
    ("after",): REV, ("once",): REV, ("when",): REV, ("having",): REV, ("after", "you"): REV,
    ("once", "you", "have"): REV, ("after", "you", "have"): REV, ("but", "first"): REV, ("but", "before", "that"): REV,
    ("before", "that"): REV, ("first",): AND,
    ("and",): AND, (",",): AND, ("also",): AND, ("as", "well", "as"): AND, ("plus",): AND, ("and", "also"): AND,
    ("while",): AND, ("but",): AND, ("along", "with"): AND, ("together", "with"): AND, ("in", "addition"): AND,
    ("additionally",): AND, ("meanwhile",): AND, ("and", "please"): AND, ("or",): AND,
}

#: phrases dropped wherever they appear (politeness, subjects, modal verbs)
FILLERS: tuple[tuple[str, ...], ...] = tuple(tuple(f.split()) for f in (
    "please", "kindly", "could you", "can you", "would you", "will you", "could you please", "i need you to",
    "i want you to", "i would like you to", "i'd like you to", "id like you to", "we need to", "we need you to",
    "we want to", "you should", "you must", "you need to", "the swarm should", "the team should", "the swarm must",
    "the fleet should", "the swarm", "the fleet", "the team", "let's", "lets", "go and", "go ahead and", "make sure to",
    "make sure you", "be sure to", "thanks", "thank you", "thx", "ok", "okay", "alright", "hey", "hi", "team",
    "now", "then please", "also please", "should", "must", "need to", "needs to", "have to", "has to",
    "i'd like", "we'd like", "the mission is to", "your mission is to", "mission:", "task:", "your task is to",
    "try to", "attempt to", "proceed to", "be able to", "and please", "everyone", "guys", "folks",
    "we also need to", "also need to", "it is necessary to", "remember to", "don't forget to", "do not forget to",
    "independently", "separately", "individually", "each of", "one by one", "as well", "too", "pls", "plz", "possibly",
    "if you could", "if you would", "i'd appreciate it if you could", "i would appreciate it if you could",
    "would it be possible to", "is it possible to", "would you be so kind as to", "would you mind",
))
#: modal verbs that open a polite request at the start of a clause ("Could the team please ...")
POLITE_MODALS = frozenset({"could", "would", "can", "will", "may", "might", "shall"})
#: what may follow such a modal before the task verb ("Could you ...", "May I ask you to ...")
POLITE_SUBJECTS: tuple[tuple[str, ...], ...] = tuple(tuple(f.split()) for f in (
    "you", "you all", "you guys", "we", "i ask you to", "i ask the team to", "i get you to", "we get you to",
    "you possibly", "you please", "we please", "u", "ya", "y'all",
))

#: adjectives that say an object is on the map, and carry no filter
MAP_ADJECTIVES = frozenset({
    "grounded", "detected", "identified", "visible", "known", "mapped", "found", "observed", "located",
    "spotted", "listed", "marked", "recognised", "recognized", "individual", "different", "various", "separate",
    "distinct", "existing", "present", "current", "respective", "relevant", "other", "remaining", "given",
})
#: states and colours that say which objects (CONVENTIONS.md, "Other adjectives that filter which objects"); the
#: ones CONVENTIONS.md renames (damaged, reachable) are mapped in QUALIFIER_WORDS
FILTER_ADJECTIVES = frozenset({
    "missing", "lost", "overdue", "injured", "hurt", "wounded", "unconscious", "unwell", "sick", "stranded",
    "trapped", "stuck", "parked", "dirty", "dusty", "loose", "leaking", "queued", "flooded", "submerged", "fallen",
    "abandoned", "capsized", "cracked", "burnt", "burned", "suspicious", "tangled", "stalled", "overturned",
    "red", "blue", "green", "yellow", "orange", "white", "black", "grey", "gray", "brown", "silver",
    # the session-9 ruling's states the list lacked (CONVENTIONS.md), and its example "temporary signals"
    "unburnt", "leaning", "open", "waiting", "soiled", "hot", "wet", "empty", "new", "temporary",
})
#: the states CONVENTIONS.md's session-9 ruling lists by name (a first word of a class that is one is a filter)
RULED_STATES = frozenset({
    "damaged", "cracked", "burnt", "unburnt", "flooded", "submerged", "trapped", "missing", "lost", "stuck", "stranded",
    "injured", "leaning", "fallen", "loose", "open", "parked", "waiting", "soiled", "dirty", "hot", "wet", "empty", "new",
})
#: adjectives that are filters and become qualifiers
QUALIFIER_WORDS: dict[str, str] = {
    "reachable": "reachable", "accessible": "reachable", "reachable,": "reachable",
    "damaged": "damaged", "collapsed": "damaged", "destroyed": "damaged", "broken": "damaged",
    "burning": "burning", "injured": "injured", "stranded": "stranded", "trapped": "trapped",
    "parked": "parked", "dirty": "dirty", "dusty": "dusty", "nearest": "nearest", "closest": "nearest",
    "nearby": "nearest",
    # CONVENTIONS.md: other adjectives that filter which objects are qualifiers as the bare word
    **{w: w for w in FILTER_ADJECTIVES},
}
#: (adjective, class) -> class it turns into
QUALIFIED_CLASSES: dict[tuple[str, str], str] = {
    ("damaged", "building"): "damaged_structure", ("damaged", "roof"): "damaged_structure",
    ("damaged", "structure"): "damaged_structure",
}
#: preposition -> spatial relation of a qualifier ("near:water")
#: where a task's objects are, by the preposition (CONVENTIONS.md, session 9 ruling): the one table for both readers
#: (the tolerant reader's ``reader_vocab.SPATIAL`` is this one with its words joined)
SPATIAL_RULING: dict[str, tuple[str, ...]] = {
    "in": ("in", "inside", "within", "across", "throughout", "in the middle of"),
    # "at the barn": the bank writes it ``in:`` (so does the scorer); grounding reads ``at:`` as in or beside the place
    "at": ("at",),
    "on": ("on", "on top of", "onto", "along", "atop"),
    "near": ("near", "by", "next to", "beside", "close to", "outside", "behind", "in front of", "under", "below",
             "beneath", "above", "over", "opposite", "alongside", "around", "round", "adjacent to", "by the side of",
             "nearest to", "closest to",
             *(f"{d} of" for d in ("north", "south", "east", "west", "northeast", "northwest", "southeast",
                                    "southwest"))),
}
SPATIAL: dict[tuple[str, ...], str] = {tuple(p.split()): rel for rel, ps in SPATIAL_RULING.items() for p in ps}
#: the strict grammar also parses "from X" after an object ("water from the pond", "from 25 m"): the passes after it
#: read the source or the distance from that qualifier; the tolerant reader takes neither as a place
STRICT_SPATIAL: dict[tuple[str, ...], str] = {**SPATIAL, ("from",): "near"}


#: object determiners and quantifiers; value is the count they imply (None: all, 0: singular cue)
DETERMINERS: dict[str, int | None] = {
    "the": 0, "a": 1, "an": 1, "all": None, "every": None, "each": None, "any": None, "some": None,
    "our": 0, "those": None, "these": None, "its": 0, "their": 0, "this": 0, "that": 0, "of": None,
    "single": 1, "one": 1, "both": 2,
}
NUMBER_WORDS: dict[str, int] = {
    "one": 1, "two": 2, "three": 3, "four": 4, "five": 5, "six": 6, "seven": 7, "eight": 8, "nine": 9, "ten": 10,
    "eleven": 11, "twelve": 12, "thirteen": 13, "fourteen": 14, "fifteen": 15, "sixteen": 16, "seventeen": 17,
    "eighteen": 18, "nineteen": 19, "twenty": 20, "thirty": 30, "forty": 40, "fifty": 50, "both": 2,
    "couple": 2, "pair": 2, "dozen": 12, "single": 1,
}
#: words that refer back to the object of the previous clause
PRONOUNS = frozenset({"it", "them", "they", "these", "those", "that", "this", "one", "ones", "the same"})

#: nouns that are not countable (a singular "the" does not mean one)
MASS_NOUNS = frozenset({
    "debris", "rubble", "wreckage", "vegetation", "water", "smoke", "fire", "crop_field", "grass", "soil",
    "floor", "road", "equipment", "supplies", "area", "terrain", "ground", "parking_lot", "forest", "woodland",
})

#: priority phrases -> priority level: the one table for both readers (the strict grammar reads all of it as word
#: tuples, PRIORITY; the tolerant reader, ``reader_vocab.PRIORITY_PHRASES``, all but :data:`STRICT_ONLY_PRIORITY`)
PRIORITY_PHRASES: dict[str, int] = {
    "urgent": 8, "urgently": 8, "immediately": 8, "asap": 8, "as soon as possible": 8, "as soon as you can": 8,
    "with high priority": 8, "high priority": 8, "high-priority": 8, "top priority": 9, "highest priority": 9,
    "as a priority": 7, "as a matter of priority": 7, "critical": 8, "critically": 8, "with priority": 7,
    "priority": 7, "first": 5, "first of all": 5, "before anything else": 6, "right away": 8, "straight away": 8,
    "quickly": 3, "most importantly": 7, "importantly": 5, "with low priority": 1, "low priority": 1,
    "low-priority": 1, "no rush": 1, "last": 0, "at the end": 0, "high": 8, "emergency": 9, "sos": 10, "mayday": 10,
    "alert": 8,
}
#: priority phrases only the strict grammar reads (it reads a priority at a clause's edge; the tolerant reader reads one
#: anywhere in a clause, where these words are more often something else; each measured on every bank, s7-tables):
#: "high", "first", "last", "at the end", "emergency", "alert" are part of a noun phrase or say where or when ("from
#: high up", "high ground", "the first aid kit", "the first row", "last night", "at the end of pier 3", "the
#: emergency exit", "a stowaway alert"; with them bank_dev vineyard-010 and bank4 flood-07 were lost); a bare
#: "priority" would set 7 over the level said after it ("priority 8", "priority high", "Priority is low"); "quickly"
#: is a manner ("thanks for getting up so quickly", "fly to her quickly")
STRICT_ONLY_PRIORITY: frozenset[str] = frozenset({
    "high", "first", "last", "at the end", "emergency", "alert", "priority", "quickly"})
PRIORITY: dict[tuple[str, ...], int] = {tuple(p.split()): v for p, v in PRIORITY_PHRASES.items()}
#: "if you get a chance", "when you have the chance", "if you've got a chance": optional
CHANCE_PHRASES = tuple(f"{conj} you {verb} {art} chance" for conj in ("if", "when") for verb in (
    "get", "have", "have got", "got", "'ve got") for art in ("a", "the"))
#: optionality phrases -> required flag: the one table for both readers (the tolerant reader reads the optional ones,
#: ``reader_vocab.OPTIONAL_PHRASES``)
OPTIONAL_PHRASES: dict[str, bool] = {
    "if possible": False, "if you can": False, "where possible": False, "when possible": False,
    "if time permits": False, "time permitting": False, "optionally": False, "optional": False,
    "if there is time": False, "if there's time": False, "if energy allows": False, "if battery allows": False,
    "if there is enough battery": False, "if feasible": False, "where feasible": False, "if you have time": False,
    "if you got time": False, "if you have got time": False, "if you get time": False, "if you have a minute": False,
    "if you got a minute": False, "(optional)": False, **dict.fromkeys(CHANCE_PHRASES, False),
    "is optional": False, "this is optional": False, "not required": False, "nice to have": False,
    "mandatory": True, "required": True, "without fail": True, "no matter what": True, "is required": True,
    "this is required": True, "is mandatory": True,
}
OPTIONAL: dict[tuple[str, ...], bool] = {tuple(p.split()): v for p, v in OPTIONAL_PHRASES.items()}
#: "in order" phrases: chain the units of the sentence
IN_ORDER = tuple(tuple(p.split()) for p in (
    "in order", "in this order", "in that order", "in sequence", "sequentially", "one after another",
    "one after the other", "in the order given", "in the given order", "in the order listed",
))
#: manner adverbs that change nothing the planner uses
MANNER = frozenset({
    "carefully", "thoroughly", "closely", "safely", "again", "fully", "completely", "properly", "efficiently",
    "quickly", "gently", "systematically", "entirely", "precisely", "promptly", "swiftly",
})
ORDERED_ADJECTIVES = frozenset({"ordered", "sequential", "coupled", "paired", "linked"})

#: return phrases: the one table for both readers (the strict grammar matches them as word tuples, RETURN_PHRASES,
#: all but :data:`TOLERANT_ONLY_RETURN`; the tolerant reader, ``reader_vocab.RETURN_PHRASES``, all but
#: :data:`STRICT_ONLY_RETURN`)
RETURN_TABLE: tuple[str, ...] = (
    "return home", "return to base", "return to the base", "return to home", "return to their homes",
    "return to their home", "return to launch", "return to the launch point", "return to the start",
    "return to the landing pads", "return to the landing pad", "return to their landing pads", "return",
    "come back", "come back home", "come home", "go home", "go back home", "go back to base", "go back",
    "fly back", "fly home", "fly back home", "fly back to base", "head home", "head back", "head back home",
    "head back to base", "rtb", "land at home", "land at base", "land back at base", "get back home",
    "get back to base", "return safely", "return home safely", "back to base", "back home", "returning home",
    "returning to base", "end at home", "finish at home", "end at base", "return to their start positions",
    "return to the home positions", "return to their home positions", "return to your homes", "all return home",
    "come back to base", "come back to the base", "head back to the base", "fly home afterwards", "rth",
    "return home afterwards", "return to base afterwards", "land", "land safely", "and land",
    "land where you took off", "land where you started", "land back where you took off",
    # the tolerant reader's own
    "come straight back", "rtl", "come bak", "get back", "recover home", "land back", "home",
    "back where you took off", "back to where you took off",
    *(f"{verb} back" for verb in ("pop", "nip", "zip", "hop", "scoot", "make your way", "make it")),
)
#: no-return phrases: the one table for both readers, derived as the return phrases
NO_RETURN_TABLE: tuple[str, ...] = (
    "do not return", "don't return", "dont return", "do not return home", "don't return home",
    "stay on station", "stay airborne", "no return", "without returning",
    # the tolerant reader's own
    "stay overhead", "stay above", "stay up", "stay out there", "stay aloft", "stay there", "remain on station",
    "remain overhead", "remain airborne", "hold position", "hold station", "hold", "hover", "loiter", "orbit",
    "no rtb", "do not rtb", "do not come back", "stay on scene", "stay over", "stay with", "remain over",
    "remain with", "keep station", "shut down", "recover to", "recover at", "land at", "land on", "land by",
    "land in", "land near", "touch down at", "park at", "wait at", "wait over", "wait above", "stay until",
    "remain until", "stand by", "until relieved", "till relieved", "until you are relieved", "until further notice",
    "until told", "park on", "park in", "park by", "park near", "settle on", "perch on",
    *(f"{neg} {verb}" for neg in ("do not bother", "no need to", "there is no need to") for verb in (
        "come back", "coming back", "return", "returning", "come home", "coming home", "fly back", "flying back")),
    *(f"until {who} {say}" for who in ("we", "i", "someone", "control", "the team") for say in (
        "say so", "says so", "tell you", "tells you", "call you back", "call you in", "stand you down", "recall you")),
)
#: return phrases only the strict grammar reads: a bare "land" (the tolerant reader's clause checks look at return
#: phrases of up to 3 words, and with "land" it ends a clause at "then land where you took off": bank3 dam-002 +1,
#: held back so that merging the tables changes no reading)
STRICT_ONLY_RETURN: frozenset[str] = frozenset({"land"})
#: return / no-return phrases only the tolerant reader reads: the strict grammar matches them before task verbs and
#: cuts a clause there, where they are a task or part of one: "hold overhead", "Hover over the crash site" (bank5
#: mountain-10 refused), "stay over him until ...", "stay there until the helicopter arrives", "then land on the
#: pilot station helipad" (a landing elsewhere; bank_dev port-013 lost a qualifier), "... to the post office on the
#: hill and come straight back" (bank4 island-03 read as a pickup); a bare "home" is a noun ("hasn't come home")
TOLERANT_ONLY_RETURN: frozenset[str] = frozenset({
    "hold", "hover", "stay over", "stay there", "land on", "come straight back", "home"})
RETURN_PHRASES = tuple(tuple(p.split()) for p in RETURN_TABLE if p not in TOLERANT_ONLY_RETURN)
NO_RETURN_PHRASES = tuple(tuple(p.split()) for p in NO_RETURN_TABLE if p not in TOLERANT_ONLY_RETURN)
STANDOFF_WORDS = frozenset({"standoff", "stand-off", "distance", "afar", "away"})
LENGTH_UNITS = {"m": 1.0, "meter": 1.0, "meters": 1.0, "metre": 1.0, "metres": 1.0, "ft": 0.3048, "feet": 0.3048}

#: words that introduce the target of a delivery, and of other verbs that take a destination
DESTINATION_PREPS = frozenset({"to", "onto", "into", "towards", "toward"})
OBJECT_PREPS = frozenset({"of", "for", "on", "over", "to", "at", "across", "around", "along", "in"})

#: avoid phrases: the one table for both readers (the strict grammar matches them as word tuples, AVOID_VERBS; the
#: tolerant reader reads ``reader_vocab.AVOID_PHRASES``)
AVOID_PHRASES: tuple[str, ...] = tuple(dict.fromkeys((
    "avoid", "avoiding", "avoids", "stay away from", "staying away from", "keep away from", "keeping away from",
    "keep clear of", "keeping clear of", "steer clear of", "stay clear of", "stay out of", "keep out of",
    "do not fly over", "don't fly over", "dont fly over", "do not fly through", "don't fly through",
    "do not fly into", "don't fly into", "do not fly near", "don't fly near", "never fly over", "never fly through",
    "without flying over", "without flying through", "without entering", "do not enter", "don't enter",
    "never enter", "fly around", "flying around", "route around", "go around", "bypass", "circumvent",
    "keep a safe distance from", "keep your distance from", "no flying over", "no flying through",
    "treat as no-fly", "treat as no fly", "stay well away from", "keep well away from", "steering clear of",
    "avoid flying over", "avoid flying through", "avoid flying near", "avoid flying into", "avoid entering",
    "avoid the area around", "avoid going near", "avoid going through", "stay clear from",
    *(f"{neg} fly {prep}" for neg in ("do not", "don't", "dont", "never") for prep in ("under", "underneath", "beneath")),
    # more ways to say it: how far, how politely, what not to do
    "keep well clear of", "stay well clear of", "do not fly above", "do not overfly", "no overflight of",
    "no overflight", "no entry beyond", "no entry into", "no entry to", "do not go out over", "do not go over",
    "do not go near", "keep off", "do not cross", "no fly over", "not over", "stay off", "do not approach",
    "keep distance from", "do not go into", "steer well clear of", "do not fly", "no entry", "no go", "no-go",
    "keep out of the way of", "stay out of the way of", "do not go anywhere near", "do not fly anywhere near",
    "never go anywhere near", "stay well out of the way of",
    # the systematic rest: a negation, a verb or noun of flying, entering or touching, and its preposition
    *(f"{neg} {act} {prep}" for neg in ("no", "do not", "never") for act in (
        "fly", "flying", "flight", "flights", "overflight", "entry", "entering", "enter", "go", "going", "contact",
        "touch", "touching", "landing", "drone", "drones", "uav", "uavs")
      for prep in ("over", "into", "near", "above", "through", "with", "beyond", "to", "across", "within", "in",
                   "under", "underneath", "beneath")),
    "do not touch", "no contact", "never touch", "mind the", "watch out for", "look out for the",
)))
#: avoid phrases only the strict grammar reads: "fly around X" avoids X there, while the tolerant reader takes "fly
#: around" for motion ("could you fly around the older halls and ...", reader_vocab.MOTION_PHRASES); "bypass" is also
#: a road ("Crash on the bypass"), which the tolerant reader, skipping words it cannot place, would take for the verb
STRICT_ONLY_AVOID = frozenset({"fly around", "flying around", "go around", "route around", "bypass"})
AVOID_VERBS = tuple(tuple(p.split()) for p in AVOID_PHRASES)

#: words that can never be an object's name
CONNECTOR_WORDS = frozenset(w for phrase in CONNECTORS for w in phrase) | {"to", "from", "with", "should", "must"}

_ORDINAL_WORDS = ("first", "second", "third", "fourth", "fifth", "sixth", "seventh", "eighth", "ninth", "tenth",
                  "eleventh", "twelfth", "thirteenth", "fourteenth", "fifteenth", "sixteenth", "seventeenth",
                  "eighteenth", "nineteenth", "twentieth")
#: "the third row" -> index:3 (CONVENTIONS.md: ordinal selections); "3rd" is read as "third"
ORDINALS: dict[str, int] = {w: k for k, w in enumerate(_ORDINAL_WORDS, start=1)}
ORDINAL_NAMES: dict[int, str] = {k: w for w, k in ORDINALS.items()}


_TENS = {"twenty": 20, "thirty": 30, "forty": 40, "fifty": 50, "sixty": 60, "seventy": 70, "eighty": 80, "ninety": 90}
_UNITS = {w: v for w, v in NUMBER_WORDS.items() if v < 20 and w not in {"both", "couple", "pair", "single"}}
_MEASURE_NUMBER = re.compile(
    r"\b(?:(" + "|".join(_TENS) + r")(?:[- ](" + "|".join(k for k, v in _UNITS.items() if v < 10) + r"))?|("
    + "|".join(sorted(_UNITS, key=len, reverse=True)) + r")|(a hundred|one hundred|hundred))"
    r"(?=\s*(?:m|metres?|meters?|ft|feet|foot|km|kilometres?|kilometers?|yards?)\b)", re.IGNORECASE)


def measures_in_digits(text: str) -> str:
    """'from at least twenty metres' -> 'from at least 20 metres': a number in words before a unit of length."""
    def value(m: re.Match) -> str:
        tens, unit, single, hundred = m.groups()
        if hundred:
            return "100"
        if single:
            return str(_UNITS[single.lower()])
        return str(_TENS[tens.lower()] + (_UNITS[unit.lower()] if unit else 0))

    return _MEASURE_NUMBER.sub(value, text)


#: the abbreviations of work orders and radio notation for things on the map, read as the words they shorten:
#: "PATROL HWY 12", "SCAN TWY B", "AVOID RWY 27", "REACTOR BLDG", "INSPECT XFMR T3", "Compressor Stn 2", "Kings Rd"
ABBREVIATIONS = {
    "hwy": "highway", "twy": "taxiway", "twys": "taxiways", "rwy": "runway", "rwys": "runways", "bldg": "building",
    "bldgs": "buildings", "xfmr": "transformer", "xfmrs": "transformers", "stn": "station", "rd": "road",
    "ave": "avenue", "whse": "warehouse", "twr": "tower", "pwr": "power",
}
