"""Verbless telegraphic tasks, read as the imperative they abbreviate.

Operators write tasks without a verb: "Lifejackets to the stranded family", "Parcel from mailroom to dorm C",
"Pix of the crashed cars", "Weld seam insp on block 17", "Waterbird count, south lagoon", "Beach sweep for
swimmers", "Thermal on strings 7 to 9". Each shape has one reading: a thing sent to a recipient is a delivery
(with its pickup when a source is named), a task noun names the task and the words around it its object, an
instrument on a thing is a scan with that instrument. Only the first clause of a sentence is rewritten, and
only when it holds no task verb; the rest of the sentence (its items: "zoom cam", "100 m off", "asap") follows
unchanged, for the readers to place or report.
"""

from __future__ import annotations

import re

from app.mission import nouns
from app.mission.lexicon import INSTRUMENTS as LEXICON_INSTRUMENTS
from app.mission.lexicon import NOMINALS
from app.mission.lexicon import OPTIONAL_PHRASES as LEXICON_OPTIONAL
from app.mission.lexicon import TASK_NOUNS as LEXICON_TASK_NOUNS
from app.mission.lexicon import VERBS as LEXICON_VERBS
from app.mission.segmentation import match_unit
from app.mission.tokens import tokenize

#: task nouns (and their abbreviations) -> the verb whose task they name
TASK_NOUNS: dict[str, str] = {w: kind.value for w, kind in LEXICON_TASK_NOUNS.items()}  # the one table
#: "sweep" and "search" name what is sought after "for": a scan for it
_SEEKING = frozenset({"sweep", "search", "scan", "recon"})
#: instruments that, put on a thing, make a scan with them ("Thermal on strings 7 to 9")
_SENSOR_NAMES = {"thermal_camera": "the thermal camera", "scanner": "the lidar", "camera": "the camera"}
INSTRUMENTS: dict[str, str] = {w: _SENSOR_NAMES[cap] for w, cap in LEXICON_INSTRUMENTS.items()}  # the one table
_WORD = r"[A-Za-z][\w'-]*"


def _has_task_verb(clause: str) -> bool:
    words = [t.word for t in tokenize(clause)]
    for i in range(len(words)):
        unit = match_unit(words, i)
        # a task noun after another word heads a noun phrase ("antenna audit", "dune sweep for walkers")
        if unit and not (i and words[i] in TASK_NOUNS) and not (
                unit.end - 1 > unit.start and words[unit.end - 1] in NOMINALS):
            return True
    return False


def _np(words: str) -> str:
    """A bare noun phrase with an article ("mailroom" -> "the mailroom"); one that has one keeps it."""
    words = words.strip()
    if re.match(r"(?i)(the|a|an|all|every|each|both|some|any|his|her|their|our|my|\d+|one|two|three|four|five)\b",
                words):
        return words
    return f"the {words}"


def as_imperative(sentence: str) -> str | None:
    """The imperative a verbless telegraphic task abbreviates, or None when ``sentence`` is not one."""
    text = sentence.strip()
    end = re.search(r"[.!?;]+$", text)
    mark = end.group(0) if end else ""
    text = text[: len(text) - len(mark)].strip()
    head, comma, rest = text.partition(",")
    head = head.strip()
    if not head or _has_task_verb(head):
        return None
    if head[:1].isupper() and head[1:2].islower():  # "Antenna audit": a capital for the sentence, not a name
        head = head[0].lower() + head[1:]
    tail = f"{comma}{rest}{mark}"
    words = head.split()
    # "Insp rollercoaster track": a task noun first is the verb
    first = words[0].lower()
    if first in TASK_NOUNS and len(words) > 1 and words[1].lower() not in ("of", "for", "on"):
        return f"{TASK_NOUNS[first].capitalize()} {_np(' '.join(words[1:]))}{tail}"
    # "Thermal on strings 7 to 9", "IR on the roof": a scan with the instrument
    if len(words) > 2 and first in INSTRUMENTS and words[1].lower() in ("on", "of", "over"):
        return f"Scan {_np(' '.join(words[2:]))} with {INSTRUMENTS[first]}{tail}"
    # "<modifiers> <task noun> of/on <object>": "Pix of the crashed cars", "Tracking shot of the chase car"
    for k, w in enumerate(words):
        noun = w.lower()
        if noun in TASK_NOUNS and k + 1 < len(words) and words[k + 1].lower() in ("of", "on", "at"):
            if words[k + 1].lower() != "of" and any(m.lower() not in INSTRUMENTS for m in words[:k]):
                break  # "Weld seam insp on block 17": the object comes first, "on" says where
            instruments = [INSTRUMENTS[m.lower()] for m in words[:k] if m.lower() in INSTRUMENTS]
            using = f" with {instruments[0]}" if instruments else ""
            return f"{TASK_NOUNS[noun].capitalize()} {_np(' '.join(words[k + 2 :]))}{using}{tail}"
    # "Vine rows 1-15, photos.", "Avalanche debris, IR sweep, asap.": the object first, the task as the next item
    items = [i.strip() for i in rest.split(",")] if comma else []
    # "Underside of the deck, spans 2-4, photos": the task as the last item
    if items and not any(w.lower() in TASK_NOUNS for w in words):
        for j in (0, *range(len(items) - 1, 0, -1)):
            task = items[j].split()
            if task and task[-1].lower() in TASK_NOUNS and all(m.lower() in INSTRUMENTS for m in task[:-1]):
                instruments = [INSTRUMENTS[m.lower()] for m in task[:-1]]
                using = f" with {instruments[0]}" if instruments else ""
                more = "".join(f", {i}" for k, i in enumerate(items) if k != j)
                return f"{TASK_NOUNS[task[-1].lower()].capitalize()} {_np(head)}{using}{more}{mark}"
    # "<object> <task noun> [for <sought>] [adjuncts]": "Weld seam insp on block 17", "Beach sweep for swimmers"
    for k, w in enumerate(words):
        noun = w.lower()
        if noun in TASK_NOUNS and k > 0:
            obj = [m for m in words[:k] if m.lower() not in INSTRUMENTS]
            if obj and len(obj) == 1 and not nouns.concrete(obj[0].lower()) and items and items[0] and not (
                    items[0].split()[0].lower() in INSTRUMENTS or items[0].split()[0].lower() in TASK_NOUNS):
                # "FOD sweep, runway 27L", "Volume survey, ROM stockpile": what is measured first, the thing next
                obj, tail = items[0].split(), "".join(f", {i}" for i in items[1:]) + mark
            instruments = [INSTRUMENTS[m.lower()] for m in words[:k] if m.lower() in INSTRUMENTS]
            after = " ".join(words[k + 1 :])
            using = f" with {instruments[0]}" if instruments else ""
            if not obj:
                return None
            if noun in _SEEKING and after.lower().startswith("for "):
                return f"Search {_np(' '.join(obj))} {after}{using}{tail}"
            if noun in ("count", "census"):
                return f"Scan {_np(' '.join(obj))}{' ' + after if after else ''}{using}{tail}"
            return f"{TASK_NOUNS[noun].capitalize()} {_np(' '.join(obj))}{' ' + after if after else ''}{using}{tail}"
    # "Lifejackets to the stranded family", "Parcel from mailroom to dorm C reception": a delivery
    m = re.fullmatch(rf"(?P<thing>{_WORD}(?:\s+{_WORD}){{0,4}}?)(?:\s+from\s+(?P<src>.+?))?\s+to\s+(?P<dst>.+)", head,
                     re.IGNORECASE)
    if m and not re.match(r"(?i)(from|to|for|with|in|on|at|by|and|then|so)\b", m.group("thing")):
        thing, dst = _np(m.group("thing")), _np(m.group("dst"))
        if m.group("src"):
            return f"Pick up {thing} from {_np(m.group('src'))} and deliver it to {dst}{tail}"
        return f"Deliver {thing} to {dst}{tail}"
    return None


#: task nouns that may stand for their task in an elliptical clause ("Then a quick look at the mast."): the one table,
#: less those that as often name other things ("a run of pipes", "a pass over", "a drop of oil", "the watch")
_ELLIPTICAL_NOUNS: dict[str, str] = {
    **{w: kind for w, kind in TASK_NOUNS.items() if kind not in {"deliver", "pickup", "visit", "clean"}
       and w not in {"run", "pass", "passes", "capture", "watch", "visual", "map", "mapping", "coverage", "drop"}},
    "look": "inspect", "peek": "inspect", "close-up": "photograph", "close-ups": "photograph"}
#: what may open an elliptical clause: connectors, and the optional phrases of the one table (lexicon.OPTIONAL_PHRASES)
_CONNECTORS = ("oh", "and", "then", "also", "plus", "finally", "lastly", "after that", "afterwards",
               "while you're there", "while you're up there",
               *(p for p, required in LEXICON_OPTIONAL.items() if not required and p[0].isalpha()))
_ELLIPSIS = re.compile(
    r"(?P<lead>(?:^|(?<=[.;!?])\s+|,\s*|\b(?:and|then|plus|also)\s+))"
    r"(?P<conn>(?:(?:" + "|".join(re.escape(c) for c in sorted(_CONNECTORS, key=len, reverse=True)) + r")\s*,?\s+)*)"
    r"(?P<det>(?:a|an|some|one|another|a few|a couple of)\s+)(?P<adj>(?:[A-Za-z-]+\s+){0,2}?)"
    r"(?P<noun>[A-Za-z-]+)\s+(?:of|at|on|over)\s+(?=[A-Za-z0-9])", re.IGNORECASE)


def elliptical_tasks(text: str) -> str:
    """"Then a quick look at the anemometer.", "And, if possible, a few photos of the pole.", "Oh, and time
    permitting a pic of the guy wires.": a clause that is only a task noun and its object, after a clause break or
    a connector, is the task ("Then inspect the anemometer."). Not when a verb comes before it in its clause (then
    it is that verb's object), nor when an instrument is among its adjectives (the readers place those)."""
    def task(m: re.Match) -> str:
        kind = _ELLIPTICAL_NOUNS.get(m.group("noun").lower())
        adjectives = m.group("adj").lower().split()
        if kind is None or any(a in LEXICON_INSTRUMENTS or a in TASK_NOUNS for a in adjectives):
            return m.group(0)
        return f"{m.group('lead')}{m.group('conn')}{kind} "
    return _ELLIPSIS.sub(task, text)


#: a request said in the passive: "The evacuation route must be checked too.", "All hatches should be photographed."
_PASSIVE = re.compile(r"(?P<lead>(?:^|(?<=[.!?;])\s+))(?P<np>(?:the|all|every|both|these|those|this|that|our|each)\s+"
                      r"[^.;!?,]{1,60}?)\s+(?:must|should|needs?\s+to|has\s+to|have\s+to|ought\s+to|will\s+need\s+to)"
                      r"\s+(?:also\s+)?be\s+(?:also\s+)?(?P<pp>[a-z]+ed|swept|shot)\b(?P<rest>[^.;!?]*)", re.IGNORECASE)
_IRREGULAR_PARTICIPLES = {"swept": "sweep", "shot": "shoot"}


def _base_verb(participle: str) -> str | None:
    """The task verb a past participle is of ("checked" -> "check", "mapped" -> "map", "surveyed" -> "survey")."""
    word = participle.lower()
    for base in (_IRREGULAR_PARTICIPLES.get(word), word[:-2], word[:-1], word[:-3]):
        if base and base in LEXICON_VERBS:
            return base
    return None


def passive_requests(text: str) -> str:
    """"The evacuation route must be checked too." -> "Check the evacuation route too.": a modal passive whose
    participle is a task verb's, at the start of a sentence, is the request it words."""
    def active(m: re.Match) -> str:
        verb = _base_verb(m.group("pp"))
        if verb is None:
            return m.group(0)
        np = m.group("np")
        return f"{m.group('lead')}{verb.capitalize()} {np[0].lower()}{np[1:]}{m.group('rest')}"
    return _PASSIVE.sub(active, text)


#: "take a few photos of each", "photograph each one, then ...": "each" standing for the things named before it
_EACH_ALONE = re.compile(r"\b(?P<pre>of|to|for|" + "|".join(sorted((re.escape(v) for v in LEXICON_VERBS if " " not in v),
                                                              key=len, reverse=True)) + r")\s+each(?:\s+one)?"
                         r"(?=\s*(?:[,.;!?)]|$|\band\b|\bthen\b|\bwith\b|\bif\b|\bplease\b))", re.IGNORECASE)


def each_as_them(text: str) -> str:
    """"assess the damaged structures and take a few photos of each" -> "... photos of them": a bare "each" after
    a task verb or "of" / "to" is the pronoun of the things before it, which the readers resolve."""
    return _EACH_ALONE.sub(lambda m: f"{m.group('pre')} them", text)


#: a search whose place comes first: "search under the panels for nests", "scan beneath the pier for the diver"
_PLACE_FIRST = re.compile(r"\b(?P<verb>search|scan|sweep|survey|check|look|hunt)\s+(?P<prep>under(?:neath)?|beneath|below|"
                          r"behind|inside|among|amongst|between|around)\s+(?P<place>(?:the|a|an|all|any|each|every|those|"
                          r"these)\s+[^,.;:!?]{1,50}?)\s+for\s+(?P<sought>[^,.;:!?]{1,50}?)(?=\s*(?:[,.;:!?]|$|\band\b|"
                          r"\bthen\b|\bwith\b|\busing\b))", re.IGNORECASE)


def place_first_searches(text: str) -> str:
    """"scan under the solar arrays for nests" -> "scan for nests under the solar arrays": the place of a search
    said before what it seeks is moved after it, where the readers read it as the search's place."""
    return _PLACE_FIRST.sub(lambda m: f"{m.group('verb')} for {m.group('sought')} {m.group('prep')} {m.group('place')}",
                            text)


#: "no. 14" (a number, not a sentence end), "till the 14:10 passes" (a train or bus by its time, not a clause end)
_NUMBER_ABBREVIATION = re.compile(r"\b(?P<no>no)\.\s*(?=\d)", re.IGNORECASE)
_TIMED_THING = re.compile(r"\b(?P<lead>(?:till|until|til)\s+the)\s+(?P<h>\d{1,2}):(?P<m>\d{2})\b", re.IGNORECASE)


def written_numbers(text: str) -> str:
    """"the roof of no. 14" -> "the roof of number 14"; "till the 14:10 passes" -> "till the 1410 passes": the
    marks inside them are not where a sentence or a clause ends."""
    text = _NUMBER_ABBREVIATION.sub("number ", text)
    return _TIMED_THING.sub(lambda m: f"{m.group('lead')} {m.group('h')}{m.group('m')}", text)
