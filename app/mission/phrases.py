"""Noun phrases of mission language: targets with counts and qualifiers (UAV phrases and standoffs
are in :mod:`.uav_phrases`).

Pure functions over token lists (lower-case words). Each parser consumes what it
understands and reports the rest as :class:`Unparsed`, so nothing is dropped silently.
"""

from __future__ import annotations

import re
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

from app.mission import lexicon, nouns
from app.mission.lexicon import ORDINALS
from app.mission.naming import (  # the one singular (re-exported: the readers import it from here)
    IRREGULAR_PLURALS,
    is_plural,
    normalise_label,
    own_compound,
    singular,
)
from app.mission.wordclass import (
    noun_only,
    verb_form_set,
    verb_inflections,
    verb_lemmas,
    verb_only,
    word_classes,
)

#: head nouns that measure a class rather than name one ("solar-panel rows", "crop-field area")
MEASURE_WORDS = frozenset({
    "row", "rows", "array", "arrays", "strip", "strips", "unit", "units", "area", "areas", "zone", "zones",
    "section", "sections", "patch", "patches", "line", "lines", "block", "blocks", "plot", "plots", "part", "parts",
    "region", "regions", "site", "sites", "location", "locations", "spot", "spots", "cluster", "clusters",
    "group", "groups", "target", "targets", "object", "objects", "instances", "instance", "plume", "plumes",
    "contents", "content", "top", "tops", "surface", "surfaces", "stretch", "stretches", "length", "lengths",
    "portion", "portions", "segment", "segments", "span", "spans",
})
#: collective nouns before "of" that name a class ("every row of solar panels", "a stack of boxes"):
#: the class is the target, the collective word drops; "pair" still counts two
PARTITIVE_WORDS = MEASURE_WORDS | frozenset({
    "stack", "stacks", "pile", "piles", "heap", "heaps", "pair", "pairs", "set", "sets", "bunch", "bunches",
    "batch", "batches", "collection", "collections", "bank", "banks", "crowd", "crowds", "cluster", "clusters",
    "range", "ranges", "string", "strings", "column", "columns", "fleet", "series", "tier", "tiers", "bay", "bays",
})
RELATIVE_STARTS = frozenset({"that", "which", "who", "where", "if", "when", "you", "we", "they"})
RELATIVE_WORDS = frozenset({"are", "is", "were", "was", "still", "currently", "be", "can", "could", "we", "you", "been",
                            "get", "they", "safely", "actually"})
REACH_WORDS = frozenset({"reached", "reach", "reachable", "accessible", "accessed", "access", "possible"})


class Unparsed(Exception):
    """Tokens [start, end) of the phrase handed in could not be understood."""

    def __init__(self, start: int, end: int, why: str = "") -> None:
        super().__init__(why)
        self.start, self.end, self.why = start, end, why


@dataclass
class NounPhrase:
    cls: str | None  # normalised ontology class, or an open class the map may still hold
    raw: str  # the head as written, singular, underscored
    count: int | None = None
    qualifiers: list[str] = field(default_factory=list)
    plural: bool = False
    pronoun: bool = False
    known: bool = True
    purpose: str | None = None  # "search the field for survivors" -> "survivors"
    position: tuple[float, float] | None = None  # an explicit map point [m]


def match_phrase(words: Sequence[str], i: int, phrases, max_len: int = 6) -> int:
    """Length of the longest phrase (tuple of words) in ``phrases`` starting at ``i``; 0 if none."""
    for n in range(min(max_len, len(words) - i), 0, -1):
        if tuple(words[i : i + n]) in phrases:
            return n
    return 0


def word_number(word: str) -> int | None:
    """The integer a word spells ('3', 'three', 'dozen'), or None."""
    if word.isdigit():
        return int(word)
    return lexicon.NUMBER_WORDS.get(word)


#: words before "of" that name no thing of their own ("out of the way of the tractor", "the rest of the roofs")
NOT_THINGS = frozenset({"way", "rest", "remainder", "kind", "type", "sort", "number", "amount", "each", "all", "some",
                        "any", "most", "none", "one", "ones", "both", "either", "neither", "whole", "middle", "end"})


def parse_np(words: Sequence[str], known: Callable[[str], str | None], *, offset: int = 0) -> NounPhrase:
    """Parse ``[det|count|adjective]* head [spatial|relative|for ...]*``; raise :class:`Unparsed` otherwise."""
    i, n = 0, len(words)
    count: int | None = None
    every = definite = indefinite = nearest = False
    qualifiers: list[str] = []
    while i < n:
        w = words[i]
        if tuple(words[i : i + 3]) in {("a", "couple", "of"), ("a", "pair", "of")}:
            count, i = 2, i + 3
        elif tuple(words[i : i + 2]) in {("up", "to"), ("at", "most"), ("no", "more")} or w in {"than", "of"}:
            i += 2 if w in {"up", "at", "no"} else 1
        elif w == "a" and i + 1 < n and words[i + 1] == "dozen":
            count, i = 12, i + 2
        elif word_number(w) is not None and (w not in lexicon.DETERMINERS or w in {"both"} or (w == "one" and i + 1 < n)):
            count, i = word_number(w), i + 1
        elif w in lexicon.DETERMINERS:
            value = lexicon.DETERMINERS[w]
            every |= value is None
            definite |= value == 0
            indefinite |= value == 1
            if value == 2:
                count = 2
            i += 1
        elif w in ("nearest", "closest", "nearby"):
            nearest, i = True, i + 1
        elif w in ORDINALS and definite and i + 1 < n and words[i + 1] != "aid":
            qualifiers.append(f"index:{ORDINALS[w]}")  # "the third row": one picked by its place (CONVENTIONS.md)
            every, i = True, i + 1  # a selection: no count
        elif w in PARTITIVE_WORDS and i + 2 < n and words[i + 1] == "of":
            if w == "pair" and count is None:
                count = 2
            every |= is_plural(w)  # "the rows of panels": every one of them
            i += 2
        elif w in lexicon.MAP_ADJECTIVES or w in lexicon.MANNER:
            i += 1
        else:
            break
    # the core runs to the first post-modifier
    j = i
    while j < n and not lx_spatial(words, j) and words[j] not in RELATIVE_STARTS and words[j] != "for":
        j += 1
    core = list(words[i:j])
    core, selected = _identifier_off(core)
    if selected:
        qualifiers.append(selected)
        every = True  # a selection by number: no count ("turbine 7", "racks 3 to 5")
    for p in range(len(core) - 2):  # "every reachable row of (the) solar panels": the collective word drops
        if core[p] in PARTITIVE_WORDS and core[p + 1] == "of":
            every |= is_plural(core[p])
            count = 2 if core[p] == "pair" and count is None else count
            tail = p + 2
            while tail < len(core) - 1 and (core[tail] in lexicon.DETERMINERS or word_number(core[tail]) is not None):
                count = word_number(core[tail]) if word_number(core[tail]) is not None and core[tail] != "of" else count
                tail += 1
            core = [*core[:p], *core[tail:]]
            break
    phrase = _head(core, known, offset + i)
    phrase.qualifiers = [*qualifiers, *phrase.qualifiers]
    if phrase.pronoun:
        pass
    elif count is None and not every and not phrase.plural and phrase.cls not in lexicon.MASS_NOUNS and (
        definite or indefinite or nearest
    ):
        count = 1
    phrase.count = count
    if not phrase.known and not (every or definite or indefinite or nearest or count or phrase.plural):
        raise Unparsed(offset, offset + n, "not an object I know")
    _post_modifiers(words, j, phrase, known, offset)
    if phrase.cls is None and not phrase.pronoun:
        raise Unparsed(offset, offset + n, "no object")
    return phrase


def _is_identifier(word: str) -> bool:
    """'7', '41', 'p14', '7b': a number or a short letters-and-digits id that names one thing of its kind."""
    return word.isdigit() or (word.isalnum() and any(c.isdigit() for c in word) and len(word) <= 5)


def _identifier_off(core: list[str]) -> tuple[list[str], str | None]:
    """"turbine 7" -> (turbine, index:7), "racks 3 to 5" -> (racks, index:3-5), "pylon p14" -> (pylon, index:p14):
    a noun then its number or id names the noun's class; the number selects which (CONVENTIONS.md: the class is
    written "without articles, numbers, adjectives or identifiers"; ranges and selections are ``index:``)."""
    n = len(core)
    if n >= 4 and core[-2] in {"to", "through", "thru"} and core[-1].isdigit() and core[-3].isdigit() \
            and core[-4].isalpha() and int(core[-3]) < int(core[-1]):
        return core[:-3], f"index:{core[-3]}-{core[-1]}"
    if n >= 2 and _is_identifier(core[-1]) and core[-2].isalpha() and core[-2] not in lexicon.DETERMINERS \
            and word_number(core[-2]) is None:
        return core[:-1], f"index:{core[-1]}"
    return core, None


def lx_spatial(words: Sequence[str], j: int) -> int:
    return match_phrase(words, j, lexicon.STRICT_SPATIAL, 4)


def _head(core: list[str], known: Callable[[str], str | None], offset: int) -> NounPhrase:
    if not core:
        raise Unparsed(offset, offset, "no object")
    if len(core) == 1 and core[0] in lexicon.PRONOUNS or tuple(core) == ("the", "same"):
        return NounPhrase(cls=None, raw=core[0], pronoun=True)
    body, plural = core, None
    if "of" in body[1:-1] and known(" ".join(body)) is None:  # "the blades of turbine 7": X of Y names X
        k = body.index("of")
        if body[k - 1] not in MEASURE_WORDS and body[k - 1] not in PARTITIVE_WORDS and body[k - 1] not in NOT_THINGS:
            body = body[:k]
    if len(body) > 1 and body[-1] in MEASURE_WORDS and known(" ".join(body)) is None and any(
        known(" ".join(body[s:-1])) for s in range(len(body) - 1)
    ):
        plural = is_plural(body[-1])
        body = body[:-1]
    for start in range(len(body)):
        phrase = " ".join(body[start:])
        cls = known(phrase)
        if cls is None:
            continue
        if start and own_compound([body[start - 1], body[start]] if start + 1 == len(body) else []):
            break  # "the water table", "the jet bridge": a noun of its own, read as an open class below
        while start + 1 < len(body) and body[start] in lexicon.QUALIFIER_WORDS and known(" ".join(body[start + 1:])) == cls:
            start += 1  # "the injured person": a filter on a person, though the ontology lists the phrase
            phrase = " ".join(body[start:])
        leading = body[:start]
        qualifiers = []
        for k, adj in enumerate(leading):
            if (adj, cls) in lexicon.QUALIFIED_CLASSES or (lexicon.QUALIFIER_WORDS.get(adj), cls) in lexicon.QUALIFIED_CLASSES:
                cls = lexicon.QUALIFIED_CLASSES.get((adj, cls)) or lexicon.QUALIFIED_CLASSES[(lexicon.QUALIFIER_WORDS[adj], cls)]
            elif adj in lexicon.QUALIFIER_WORDS:
                qualifiers.append(lexicon.QUALIFIER_WORDS[adj])
            elif adj in lexicon.MAP_ADJECTIVES or adj in lexicon.MANNER:
                continue
            elif adj.isalpha() and verb_only(adj):
                raise Unparsed(offset + k, offset + k + 1, "a verb where a describing word should be")
            elif adj.isalpha() and (noun_only(adj) or (not word_classes(adj) and nouns.is_noun(adj))):
                continue  # "flood wall", "parapet wall": a noun modifier is part of the name, not a filter
            elif adj.isalpha():
                qualifiers.append(adj)  # an attribute filter ("red cars"); grounding reports it if unknown
            else:
                raise Unparsed(offset + k, offset + k + 1, "unexpected word")
        head_word = body[-1]
        return NounPhrase(
            cls=cls, raw=phrase.replace(" ", "_"), qualifiers=[q for q in qualifiers if q != "nearest"],
            plural=is_plural(head_word) if plural is None else plural,
        )
    # an open class: the map may hold it under that name, or targeted grounding may find it
    if all(w.isalpha() and w not in lexicon.CONNECTOR_WORDS for w in body) and len(body) <= 3:
        qualifiers = [lexicon.QUALIFIER_WORDS[w] for w in body[:-1] if w in lexicon.QUALIFIER_WORDS]
        rest = [w for w in body if w not in lexicon.QUALIFIER_WORDS]
        if rest:
            if is_plural(rest[-1]) and rest[-1] not in IRREGULAR_PLURALS:
                rest = [*rest[:-1], singular(rest[-1])]
                plural = True if plural is None else plural
            phrase = " ".join(rest)
            return NounPhrase(
                cls=normalise_label(phrase), raw=phrase.replace(" ", "_"), qualifiers=qualifiers,
                plural=is_plural(rest[-1]) if plural is None else plural, known=False,
            )
    raise Unparsed(offset, offset + len(core), "not an object I know")


#: anchors whose number picks the things in them ("the panels in row 4" index:4), as the tolerant reader reads them
SELECTING_ANCHORS = frozenset({"row", "block", "section", "bay"})


def _post_modifiers(
    words: Sequence[str], j: int, phrase: NounPhrase, known: Callable[[str], str | None], offset: int
) -> None:
    n = len(words)
    while j < n:
        span = lx_spatial(words, j)
        if span:
            relation = lexicon.STRICT_SPATIAL[tuple(words[j : j + span])]
            k = j + span
            while k < n and not lx_spatial(words, k) and words[k] not in RELATIVE_STARTS:
                k += 1
            anchor = parse_np(words[j + span : k], known, offset=offset + j + span)
            if anchor.cls is None:
                raise Unparsed(offset + j, offset + k, "no anchor object")
            selection = [q for q in anchor.qualifiers if q.startswith("index:")]
            head = anchor.raw.split("_")[-1]
            if selection and (head in SELECTING_ANCHORS or anchor.cls == phrase.cls):
                phrase.qualifiers.extend(selection)  # "the panels in rows 4 to 9", "in row 4": the row selects
            if relation == "on" and anchor.cls == "fire":
                phrase.qualifiers.append("burning")
            elif any("-" in q for q in selection) or (selection and head in SELECTING_ANCHORS):
                pass  # "labels in racks 1-8", "the panels in row 4": the number selects, the place does not
            else:
                words = anchor.raw.split("_")
                phrase.qualifiers.append(f"{relation}:{'_'.join([*words[:-1], singular(words[-1])])}")
            j = k
        elif words[j] in RELATIVE_STARTS:
            k = j + 1
            while k < n and words[k] in RELATIVE_WORDS:
                k += 1
            if k < n and words[k] in REACH_WORDS:
                phrase.qualifiers.append("reachable")
                k += 1
            elif k < n and words[k] in lexicon.QUALIFIER_WORDS:
                phrase.qualifiers.append(lexicon.QUALIFIER_WORDS[words[k]])
                k += 1
            elif k < n and tuple(words[k : k + 2]) == ("on", "fire"):
                phrase.qualifiers.append("burning")
                k += 2
            else:
                raise Unparsed(offset + j, offset + min(k + 1, n), "a condition I do not know")
            j = k
        elif words[j] == "for" and j + 1 < n:
            phrase.purpose = " ".join(words[j + 1 :])
            j = n
        else:
            raise Unparsed(offset + j, offset + n, "unexpected words after the object")
    phrase.qualifiers = list(dict.fromkeys(phrase.qualifiers))


_AFTER_THE_THING = (r"(?:with|from|on|in|at|near|by|for|and|then|before|after|so|to|too|first|again|as|when|if|until|"
                    r"please)\b")
#: a possessive before a head of one or two words that ends its phrase ("the clock tower's stonework and ...")
_POSSESSIVE = re.compile(r"\b((?:[A-Za-z]+\s+){0,2}?)([A-Za-z]+)(?:'s|s')\s+([A-Za-z]+(?:\s+(?!" + _AFTER_THE_THING
                         + r")[A-Za-z]+)?)(?=\s*(?:[.,;:!?)]|$|\s" + _AFTER_THE_THING + "))")


_TIME = "28"  # WordNet's noun.time file
#: what a person's possessive names that is the person's place, not a thing of theirs
_WHERE_SOMEONE_IS = frozenset({"position", "location", "whereabouts", "spot", "side", "aid"})


def drop_possessors(text: str) -> str:
    """"the compressor's exhaust", "the bull's pen", "the beginners' slope": a possessor names whose the thing is,
    not what it is, so only the head stays ("the exhaust", "the surveyor's prism" -> "the prism"). Kept when a person's
    possessive names where the person is ("the hiker's position") or the head is no noun ("the wind's picking up",
    "the river's burst")."""
    def head(m: re.Match) -> str:
        before, owner, noun = m.group(1), m.group(2), m.group(3)
        last = noun.split()[-1]
        person = normalise_label(owner) == "person" and last.lower() in _WHERE_SOMEONE_IS  # "the hiker's position"
        if not noun_only_or_noun(owner, lexicon_only=True) or owner.lower() in lexicon.PRONOUNS or person \
                or not noun_only_or_noun(last) or not all(map(noun_only_or_noun, noun.split())) or (
                nouns.senses(owner.lower())[:1] == (_TIME,)):  # "last night's storm": when, not whose
            return m.group(0)  # "there's time", "it's done": a contraction, no possessor
        return owners_modifiers_off(before, owner) + noun

    return _POSSESSIVE.sub(head, text.replace("\u2019", "'"))


def owners_modifiers_off(before: str, owner: str) -> str:
    """The words before a possessor less those that belong to it: "the clock tower's stonework" is the stonework,
    "the northern string's blades" the blades. A person's phrase keeps them ("the crane operator's cab" is the crane
    cab: a person is no thing's kind); a task verb, an article or a number is never the owner's."""
    words = before.split()
    if normalise_label(owner) == "person" or nouns.PERSON in nouns.senses(owner.lower())[:2]:
        return before
    while words and words[-1].isalpha() and words[-1].lower() not in lexicon.DETERMINERS and (
            words[-1].lower() not in lexicon.VERBS) and (noun_only_or_noun(words[-1]) or "ADJ" in word_classes(
                words[-1].lower())):
        words.pop()
    return " ".join(words) + (" " if words else "")


def noun_only_or_noun(word: str, *, lexicon_only: bool = False) -> bool:
    """A noun that is not a verb's -ing or past form ('exhaust', 'pen', 'slope'; not 'picking', 'gone'): a noun
    in lemminflect's tables, or in WordNet's too ('gangway') unless ``lexicon_only`` (WordNet also lists
    'there' and 'it' as nouns)."""
    w = word.lower()
    return ("NOUN" in word_classes(w) or (not lexicon_only and nouns.is_noun(w))) and not (
        w.endswith(("ing", "ed")) and any(lemma != w for lemma in verb_lemmas(w)))  # "string", "shed" are nouns


_TIME_PREFIX = re.compile(r"\b(?:pre|post|mid)-[a-z]+\s+", re.IGNORECASE)


#: a range of identifiers that share their letters: "blowers B1-B4", "racks A01-A30", "columns C4 to C9"
_ID_RANGE = re.compile(r"\b([A-Za-z]{1,3})0*(\d{1,4})\s*(?:-|\u2013|\bto\b|\bthrough\b|\bthru\b)\s*\1?0*(\d{1,4})\b",
                       re.IGNORECASE)


def _particle_pattern() -> re.Pattern:
    pairs: dict[str, set[str]] = {}
    for phrase in lexicon.VERBS:
        words = phrase.split()
        if len(words) == 2 and words[1] in {"out", "up", "off", "down"}:
            forms = {words[0], *(f for fs in verb_inflections(words[0]).values() for f in fs)}
            for form in forms:
                pairs.setdefault(form, set()).add(words[1])
    verbs = "|".join(sorted(pairs, key=len, reverse=True))
    return re.compile(rf"\b({verbs})\s+((?:the|a|an|this|that|these|those|all|both|any|every|each)\s+"
                      rf"(?:[a-z][\w-]*\s+){{0,2}}?[a-z][\w-]*)\s+(out|up|off|down)\b", re.IGNORECASE), pairs


_PARTICLES: tuple | None = None


def join_particles(text: str) -> str:
    """"put the fire out" -> "put out the fire", "clean the gutters up" -> "clean up the gutters": the particle of a
    phrasal task verb (lexicon.VERBS) after its object, moved back to its verb."""
    global _PARTICLES
    if _PARTICLES is None:
        _PARTICLES = _particle_pattern()
    pattern, pairs = _PARTICLES

    def moved(m: re.Match) -> str:
        if m.group(3).lower() not in pairs.get(m.group(1).lower(), ()):
            return m.group(0)
        return f"{m.group(1)} {m.group(3)} {m.group(2)}"
    return pattern.sub(moved, text)


#: a work order's reference before its first colon or bar: "WF-07:", "AG-SURVEY 2024-07:", "PV-O&M WO 4471:",
#: "USAR-12 |", "SAR tasking:" (capitals, digits and marks, or a capitalised word and "tasking")
_WORK_ORDER_REF = re.compile(r"^\s*((?:[A-Z0-9][A-Z0-9&/#.-]*(?:\s+(?:[A-Z0-9][A-Za-z0-9&/#.-]*|run|job|task|op|"
                             r"tasking|cycle|request|req))*|[A-Z][a-z]+(?:\s+[A-Za-z0-9-]+)?\s+tasking))\s*[:|]\s*")
#: a short opening before a colon that names no task and holds a reference ("Wildfire op WF-22:") or is a note
_HEAD = re.compile(r"^\s*([A-Za-z][^:|.!?]{0,38}?)\s*:\s+")
_NOTE_HEADS = frozenset({"heads up", "fyi", "note", "nb", "update", "info", "ps", "reminder", "attention all",
                         "attention"})
#: a first sentence in capitals with no task in it
_CAPS_SENTENCE = re.compile(r"^\s*([A-Z0-9][A-Z0-9 &/#-]{3,60})\.\s+")
#: a parenthesis that only names instruments or a distance: "(lidar)", "(EO/IR, thermal)", "(zoom, 5 m standoff)"
_BRACKETED = re.compile(r"\s*\(([^()]{1,40})\)")
#: an ontology name or task kind written as code: "crop_field", "collect_water", "scan:person"
_CODE_WORD = re.compile(r"\b([a-z]+)_([a-z]+)\b")
_KIND_CLASS = re.compile(r"\b(visit|inspect|photograph|scan|clean|pickup|deliver|suppress|patrol):([a-z_]+)\b")
#: a count written as a multiplier: "2x vaccine coolers", "1x PIW", "hotspot cluster x4"
_TIMES = re.compile(r"\b(\d+)\s?x\b(?=\s+[A-Za-z])|\s+x\d+\b")


#: a work order's label for one task at the start of its clause: "T1", "Task A:", "(1)", "(a)"
_LABEL = r"(?:T\d{1,2}|[Tt](?:ask|ASK)\s+[A-H1-9]|\(\d{1,2}\)|\([a-h]\))"
_LABELLED = re.compile(rf"(?:^|(?<=[.;:,]))(\s*)({_LABEL})\s*:?\s+(?=[A-Za-z])")
_LABEL_ORDER = re.compile(rf"(?:\b(?:sequence|seq|order)\s*:?\s*|(?:^|(?<=[;,.]))\s*)"
                          rf"((?:{_LABEL})(?:\s*(?:>|->)\s*(?:{_LABEL}))+|(?<=seq )(?:{_LABEL})(?:\s*,\s*(?:{_LABEL}))+)"
                          rf"|((?:{_LABEL}|\b[A-H]\b))\s+(after|before)\s+((?:{_LABEL}|\b[A-H]\b))", re.IGNORECASE)
#: an order over a work order's unlabelled clauses by their place: "SCAN CROP ROWS 3-8; PHOTO ORCHARD; SEQ 1>2"
_CLAUSE_ORDER = re.compile(r"(?:^|(?<=[;,.]))\s*(?:sequence|seq|order)\s*:?\s*(\d(?:\s*(?:>|->)\s*\d)+)\s*(?=[;,.]|$)",
                           re.IGNORECASE)
_ABBREVIATION = re.compile(r"\b(?:" + "|".join(sorted(lexicon.ABBREVIATIONS, key=len, reverse=True)) + r")\b(?!['.-])",
                           re.IGNORECASE)
_GLUED_METRES = re.compile(r"\b(\d+(?:\.\d+)?)M\b")
#: a search for people written as code before its place: "SCAN PERSON SECTOR B3", "search persons zone 4"
_SEARCH_CODE = re.compile(r"\b(scan|search|sweep)\s+(?:persons?|people)\s+(?!for\b|in\b|on\b|at\b|and\b|with\b)(?=[A-Za-z])",
                          re.IGNORECASE)
#: a work order's abbreviated verb opening a labelled clause: "T1 INSP BLADES", "T1 IR INSP F-201 FURNACE TUBES"
_LABELLED_ABBREVIATION = re.compile(r"(?<![A-Za-z])((?:T\d{1,2}|[Tt](?:ask|ASK)\s+[A-H1-9])\s*:?\s+(?:(?:IR|EO|MS|thermal)\s+)?)"
                                    r"insp\b\.?", re.IGNORECASE)


#: a reference in capitals (words of capitals, digits and marks) right before the first task label, no colon:
#: "SOL-PM T1 ...", "RAIL WO-882 T1 ...", "O&G T1 ..."
_REF_BEFORE_LABEL = re.compile(rf"^\s*([A-Z][A-Z0-9&/#.-]*(?:\s+[A-Z0-9][A-Z0-9&/#.-]*){{0,3}})\s+(?:/\s+)?(?=(?:{_LABEL})\s)")


#: work-order verbs: "photo-doc(ument)" is a photograph, "spot-inspect"/"spot-check" the verb after "spot-"
_PHOTO_DOC = re.compile(r"\bphoto[- ]?doc(?:ument)?\b", re.IGNORECASE)
_SPOT_VERB = re.compile(r"\bspot-(inspect|check|scan|photograph|clean)\b", re.IGNORECASE)
#: a chainage (a position along a railway, road or pipeline): "ch 12.4-12.9 km", "ch 12.6", "CH 3+200"
_CHAINAGE = re.compile(r"\s+ch\.?\s*\d+(?:[.+]\d+)?(?:\s*-\s*\d+(?:[.+]\d+)?)?(?:\s*km)?\b", re.IGNORECASE)
#: a work order's note that its tasks have no order: "no seq", "no sequence", "T3 independent"
_NO_ORDER = re.compile(rf"(?:[;,]\s*|\b)(?:no\s+seq(?:uence)?|(?:{_LABEL})\s+independent)\b(?=\s*(?:[;,.]|$))",
                       re.IGNORECASE)


def _label_key(label: str) -> str:
    return re.sub(r"^task\s+", "", label.strip().lower()).strip("()")


def _kind_of_clause(clause: str) -> str | None:
    """The task kind a work order's clause names first: a task verb or task noun ("thermal grid search" -> scan)."""
    for word in re.findall(r"[a-z_]+", clause.lower().replace("-", " ")):
        for kind_word in (word, word.removesuffix("s")):
            if kind_word in lexicon.VERBS:
                return lexicon.VERBS[kind_word].value
            if kind_word in lexicon.TASK_NOUNS:
                return lexicon.TASK_NOUNS[kind_word].value
            if kind_word == "collect_water":
                return "collect_water"
    return None


def _labels(text: str) -> tuple[str, str | None]:
    """Work-order labels: each task's label ("T1 thermal grid search", "Task B: thermal scan", "(2) suppress") is
    dropped, and the order stated over labels ("Sequence T1>T2>T3", "B after A; C after B", "(a) before (b)")
    becomes the order of the labelled tasks' kinds ("Order: scan > visit > deliver")."""
    kinds: dict[str, str] = {}
    labels = 0
    for m in _LABELLED.finditer(text):
        labels += 1
        clause = re.split(r"[.;|]", text[m.end():], maxsplit=1)[0]
        kind = _kind_of_clause(clause)
        if kind:
            kinds.setdefault(_label_key(m.group(2)), kind)
    if labels < 2:
        return text, None
    chain: list[str] = []
    for m in _LABEL_ORDER.finditer(text):
        if m.group(1):
            steps = [_label_key(s) for s in re.split(r"\s*(?:>|->|,|then)\s*", m.group(1)) if s.strip()]
        else:
            first, second = (m.group(4), m.group(2)) if m.group(3).lower() == "after" else (m.group(2), m.group(4))
            steps = [_label_key(first), _label_key(second)]
        if not all(s in kinds for s in steps):
            if all(_label_key(s) for s in steps) and m.group(1):  # "seq T1>T2" over a task of no known kind
                text = text.replace(m.group(0), " ")
            continue
        if chain and chain[-1] == steps[0]:
            chain.extend(steps[1:])
        elif not chain:
            chain = steps
        text = text.replace(m.group(0), " ")
    text = _LABELLED.sub(lambda m: m.group(1), text)
    text = re.sub(r"\s*[;,]\s*(?=[;,.])", "", text)
    steps = [kinds[s] for s in chain]
    steps = [k for i, k in enumerate(steps) if not i or k != steps[i - 1]]  # "scan > scan > deliver": by kind
    order = " > ".join(steps) if len(steps) > 1 else None
    return text, order


def _numbered_clauses(text: str) -> str:
    """"SCAN CROP ROWS 3-8 MS; PHOTO ORCHARD; SEQ 1>2": an order stated over clauses by number, in a work order whose
    tasks carry no labels, labels its clauses T1, T2, ... so that the order binds the tasks they name."""
    m = _CLAUSE_ORDER.search(text)
    if m is None or _LABELLED.search(text):
        return text
    head, tail = text[:m.start()], text[m.end():]
    clauses = head.split(";")
    numbered, n = [], 0
    for clause in clauses:
        if clause.strip() and _kind_of_clause(clause):
            n += 1
            lead = clause[: len(clause) - len(clause.lstrip())]
            clause = f"{lead}T{n} {clause.lstrip()}"
        numbered.append(clause)
    if n < 2:
        return text
    order = re.sub(r"(\d)", r"T\1", m.group(1))
    return f"{';'.join(numbered)}; SEQ {order}{tail}"


def _instrument_brackets(text: str) -> str:
    """"NDVI scan (multispectral) fairways 1 to 18;" -> "NDVI scan fairways 1 to 18 with multispectral;": a
    parenthesis naming only instruments (and a distance) moves to the end of its clause as "with ..."."""
    start = 0
    while (b := _BRACKETED.search(text, start)) is not None:
        words = re.findall(r"[a-z0-9]+", b.group(1).lower())
        if not (any(w in lexicon.INSTRUMENTS for w in words) and all(
                w in lexicon.INSTRUMENTS or w in {"m", "metres", "meters", "standoff", "cam"} or w.isdigit()
                for w in words)):
            start = b.end()
            continue
        end = re.search(r"[;,.!?]|$", text[b.end():])
        cut = b.end() + end.start()
        inner = b.group(1).replace("/", " and ")
        text = f"{text[:b.start()]}{text[b.end():cut]} with {inner}{text[cut:]}"
        start = cut
    return text


def work_order(text: str) -> tuple[str, list[str]]:
    """A work order's notation in words: its reference ("WF-07:") dropped and returned, "|" a clause break,
    "scan:person" and "crop_field" as words, "2x" as a count. Text without that notation comes back unchanged."""
    dropped = []
    m = _WORK_ORDER_REF.match(text) or _HEAD.match(text)
    if m and (any(c.isdigit() or c in "-&/#" for c in m.group(1)) or m.group(1).lower().endswith("tasking")
              or m.group(1).lower() in _NOTE_HEADS) and not _kind_of_clause(m.group(1)):
        reference, label = m.group(1).strip(), re.search(rf"\s({_LABEL})$", m.group(1).strip())
        if label:  # "EQ-RESP T1: lidar survey ...": the first task's label ends the reference
            reference = reference[:label.start()].strip()
        dropped.append(reference)
        text = f"{label.group(1)} {text[m.end():]}" if label else text[m.end():]
    ref = _REF_BEFORE_LABEL.match(text)  # "SOL-PM T1 IR inspect ...": a reference in capitals, then the first label
    if not dropped and ref and not _kind_of_clause(ref.group(1)):
        dropped.append(ref.group(1).strip())
        text = text[ref.end():]
    caps = _CAPS_SENTENCE.match(text)  # "SAR TASKING SECTOR B3.": a work order's title in capitals
    if caps and not _kind_of_clause(caps.group(1)) and len(text) > caps.end():
        dropped.append(caps.group(1).strip())
        text = text[caps.end():]
    text = text.replace(" | ", "; ").replace("|", ";")
    text = _PHOTO_DOC.sub("photograph", text)  # "photo-doc LP separator", "photo-document the gate"
    text = _SPOT_VERB.sub(lambda v: v.group(1), text)  # "spot-inspect flagged rows", "spot-check the valves"
    text = _CHAINAGE.sub("", text)  # "embankment ch 12.4-12.9 km": a position along the line, not the thing's name
    if re.search(rf"(?:^|\s/\s)(?:{_LABEL})\s", text):
        text = text.replace(" / ", "; ")  # "FLD-3 / T1 scan ... / T2 deliver ...": a slash between labelled tasks
    text = _NO_ORDER.sub("", text)
    text = _ABBREVIATION.sub(lambda a: lexicon.ABBREVIATIONS[a.group(0).lower()], text)
    text = _GLUED_METRES.sub(r"\1 m", text)  # "STANDOFF 5M", "15M"
    text = _SEARCH_CODE.sub(lambda c: f"{c.group(1)} for people in ", text)  # "SCAN PERSON SECTOR B3"
    text = _LABELLED_ABBREVIATION.sub(lambda a: f"{a.group(1)}inspect", text)
    text = _numbered_clauses(text)
    text, order = _labels(text)
    text = _instrument_brackets(text)
    text = re.sub(r"\b(?:home|rtb|return)\s*:\s*(?:yes|y|true)\b", "return to base", text, flags=re.IGNORECASE)
    text = re.sub(r"\b(?:home|rtb|return)\s*:\s*(?:no|n|false)\b", "do not return", text, flags=re.IGNORECASE)
    if order:
        text = text.rstrip()
        text = f"{text}{'' if text.endswith(('.', '!', '?', ';')) else '.'} Order: {order}."
    text = _KIND_CLASS.sub(lambda k: "search for people" if k.group(0) == "scan:person" else
                           f"{k.group(1)} the {k.group(2).replace('_', ' ')}", text)
    text = _CODE_WORD.sub(lambda c: c.group(0) if c.group(0) == "collect_water" else f"{c.group(1)} {c.group(2)}", text)
    text = text.replace("collect_water", "collect water")
    text = _TIMES.sub(lambda t: t.group(1) if t.group(1) else "", text)
    return text, dropped


#: a request put as a question about a gerund: "would you mind reading", "do you mind checking", "how about filming"
_GERUND_REQUEST = re.compile(r"\b(?:would|do|could|will)\s+you\s+mind\s+([a-z]+ing)\b|\bhow\s+about\s+([a-z]+ing)\b",
                             re.IGNORECASE)


def gerund_requests(text: str) -> str:
    """"Would you mind reading the meters?" -> "read the meters?": the gerund of a polite request is its verb."""
    def base(m: re.Match) -> str:
        word = m.group(1) or m.group(2)
        lemmas = verb_lemmas(word)
        return lemmas[0] if lemmas else m.group(0)
    return _GERUND_REQUEST.sub(base, text)


#: an instrument used as the verb of a clause: "IR the substation transformers", "NDVI the Merlot block"
_INSTRUMENT_VERB = re.compile(r"(^|[.;!?]\s+|,\s+(?:then\s+|and\s+)?|\b(?:then|and)\s+)([A-Za-z]+)\s+(?=(?:the|all|every|each|a|an|both)\b)")
#: number words after a plural noun that list which ones: "filters three and four", "gondolas three to seven"
_NUMBER_IDS = re.compile(r"\b([a-z]+s)\s+(" + "|".join(sorted((w for w in lexicon.NUMBER_WORDS if w not in {
    "a", "an", "one", "both", "couple", "dozen", "several", "few", "pair", "single"} and w.isalpha()), key=len,
    reverse=True)) + r")\s+(and|to|through|or|-)\s+([a-z]+)\b", re.IGNORECASE)


def instrument_verbs(text: str) -> str:
    """"IR the substation transformers" -> "scan the substation transformers with IR": an instrument word (one
    table, lexicon.INSTRUMENTS) where the verb should be, before its object, is a scan with it."""
    out, start = [], 0
    for m in _INSTRUMENT_VERB.finditer(text):
        word = m.group(2)
        if m.start() < start or word.lower() not in lexicon.INSTRUMENTS or word.lower() in {
                "camera", "cam", "video", "visual", "scanner"}:
            continue
        after = re.match(r"\s*([A-Za-z]+)", text[m.end():])
        if after and (after.group(1).lower() in lexicon.VERBS or after.group(1).lower() in lexicon.TASK_NOUNS):
            continue  # "lidar scan atrium", "IR insp flare tip": the instrument before its task's own word
        end = m.end() + re.search(r"\s*(?:[;,.!?]|\band\b|\bthen\b|$)", text[m.end():]).start()
        out.append(f"{text[start:m.start()]}{m.group(1)}scan {text[m.end():end]} with {word}")
        start = end
    return "".join(out) + text[start:]


_CLAUSE_WORDS = re.compile(r"(^|[.;!?]\s+|,\s+(?:then\s+|and\s+)?|\b(?:then|and)\s+)([A-Za-z]+)\s+([A-Za-z]+)\b(?=\s+[A-Za-z0-9])")


def instrument_first(text: str) -> str:
    """"lidar scan tank bund;" -> "scan tank bund with lidar;": an instrument word (lexicon.INSTRUMENTS) opening a
    clause before the task's own verb or noun is said with the task, not taken for the verb: only instruments
    that are also task verbs ("lidar", "photo", "video") are moved, before an object; "thermal pass" and "Lidar
    scan, lawns." stay verbless items."""
    out, start = [], 0
    for m in _CLAUSE_WORDS.finditer(text):
        word, task = m.group(2), m.group(3).lower()
        if m.start() < start or word.lower() not in lexicon.INSTRUMENTS or word.lower() not in lexicon.VERBS or not (
                task in lexicon.VERBS or task in lexicon.TASK_NOUNS) or task in lexicon.INSTRUMENTS:
            continue
        end = m.end() + re.search(r"\s*(?:[;,.!?]|\band\b|\bthen\b|$)", text[m.end():]).start()
        out.append(f"{text[start:m.start()]}{m.group(1)}{m.group(3)}{text[m.end():end]} with {word}")
        start = end
    return "".join(out) + text[start:]


def number_ids(text: str) -> str:
    """"filters three and four" -> "filters 3 and 4": number words that list which ones are their numbers."""
    def digits(m: re.Match) -> str:
        second = lexicon.NUMBER_WORDS.get(m.group(4).lower())
        if second is None:
            return m.group(0)
        return f"{m.group(1)} {lexicon.NUMBER_WORDS[m.group(2).lower()]} {m.group(3)} {second}"
    return _NUMBER_IDS.sub(digits, text)


#: a time clause after its main clause at a sentence's end: "Drop a lifebuoy next to him once he's found."
_POSTPOSED_WHEN = re.compile(r"(?P<start>^|(?<=[.!?;])\s+)(?P<main>[A-Z][^.!?;]*?[a-z][^.!?;]*?),?\s+(?P<sub>(?:once|when|as soon as)"
                             r"\s+(?:you|he|she|they|it|we)\b[^.!?;,]{0,40}?)(?P<end>[.!?;]|$)")


def prepose_time_clauses(text: str) -> str:
    """"Drop a lifebuoy next to him once he's found." -> "Once he's found, drop a lifebuoy next to him.": a time
    clause that ends a sentence is read where the readers read one, before the clause it orders."""
    def moved(m: re.Match) -> str:
        main = m.group("main")
        if re.search(r"\b(?:once|when|as soon as|until|till|and|then)\b", main, re.IGNORECASE):
            return m.group(0)  # more than one clause before it: which one it orders is not clear
        sub = m.group("sub")
        if re.search(r"\b(?:done|finished|complete|completed|through|ready)\b", sub, re.IGNORECASE):
            return m.group(0)  # "... when you're done": at the end, the readers read it where it is
        return f"{m.group('start')}{sub[0].upper()}{sub[1:]}, {main[0].lower()}{main[1:]}{m.group('end')}"
    return _POSTPOSED_WHEN.sub(moved, text)


_NO_APOSTROPHE = re.compile(r"\b(do|does|did|is|are|was|were|ca|could|should|would|have|has)nt\b", re.IGNORECASE)


def restore_apostrophes(text: str) -> str:
    """"Dont go near the drop tower" -> "Don't go near ...": a negation typed without its apostrophe."""
    return _NO_APOSTROPHE.sub(lambda m: f"{m.group(1)}n't", text)


_SMALL_NUMBERS = "|".join(w for w, n in lexicon.NUMBER_WORDS.items() if w not in {"both", "couple", "pair", "dozen", "single"})
#: a range of numbers in words after a plural noun: "rows one to ten", "bays three through six"
_WORD_RANGE = re.compile(r"\b([a-z]{3,}s)\s+(" + _SMALL_NUMBERS + r")\s+(to|through|thru)\s+(" + _SMALL_NUMBERS + r")\b",
                         re.IGNORECASE)


def _digits(m: re.Match) -> str:
    a, b = lexicon.NUMBER_WORDS[m.group(2).lower()], lexicon.NUMBER_WORDS[m.group(4).lower()]
    return f"{m.group(1)} {a} to {b}" if a < b else m.group(0)


def spell_id_ranges(text: str) -> str:
    """"blowers B1-B4" -> "blowers 1 to 4": a range of identifiers with one letter prefix selects by number
    (CONVENTIONS.md ``index:1-4``), its letters name no class; so does a range in words ("rows one to ten")."""
    return _WORD_RANGE.sub(_digits, _ID_RANGE.sub(lambda m: f"{int(m.group(2))} to {int(m.group(3))}", text))


#: a street corner named by its two streets: "at Main and 5th", "at Elm St and 3rd Avenue": where the thing is, named
#: by names the map does not carry
_CORNER = re.compile(r"\s+(?:at|on)\s+(?:the\s+corner\s+of\s+)?(?:[A-Z][a-z]+|\d+(?:st|nd|rd|th))(?:\s+(?:St|Street|Rd|Road|"
                     r"Ave|Avenue))?\s+(?:and|&)\s+(?:[A-Z][a-z]+|\d+(?:st|nd|rd|th))(?:\s+(?:St|Street|Rd|Road|Ave|"
                     r"Avenue))?\b")


def street_corners(text: str) -> tuple[str, list[str]]:
    """"Film the junction at Main and 5th" -> "Film the junction", and the corner ("at Main and 5th"): a place named
    by two street names is where the object is, not an object or an anchor the map has (reported as ignored)."""
    def street(m: re.Match) -> bool:  # one of the two is plainly a street: an ordinal or a street word
        return bool(re.search(r"\d(?:st|nd|rd|th)\b|\b(?:St|Street|Rd|Road|Ave|Avenue)\b", m.group(0)))
    found = [m.group(0).strip() for m in _CORNER.finditer(text) if street(m)]
    return _CORNER.sub(lambda m: "" if street(m) else m.group(0), text), found


#: a greeting that opens a sentence: "Morning, could you ...", "Good afternoon all! ...", "G'day. ..."
_GREETING = re.compile(r"(?:(?<=^)|(?<=[.!?]\s))\s*(?:good\s+)?(?:morning|afternoon|evening|hello|hiya|howdy|g['\u2019]?day|"
                       r"greetings)(?:\s+(?:all|team|folks|guys|everyone|crew|mate|there|lads|again))?\s*[,!.:;\-]+\s*",
                       re.IGNORECASE)


#: a distance said otherwise than "from 20 m (away)": "from a good 20 metres out", "from no closer than 50 m", "a metre
#: and a half away", "half a metre"
_UNIT = r"(?:m|metres?|meters?)"
_DISTANCE_FILLER = re.compile(rf"\bfrom\s+(?:a\s+good|no\s+closer\s+than|no\s+less\s+than|not\s+less\s+than)\s+(\d+(?:\.\d+)?)\s*"
                              rf"({_UNIT})\b(?:\s+(?:out|off|back))?", re.IGNORECASE)
_NO_CLOSER = re.compile(rf"\b(?:no|never)\s+closer\s+than\s+(\d+(?:\.\d+)?)\s*({_UNIT})\b", re.IGNORECASE)
_AND_A_HALF = re.compile(rf"\b(?:an?|one|(\d+))\s+({_UNIT})\s+and\s+a\s+half\b|\b(\d+)\s+and\s+a\s+half\s+({_UNIT})\b|"
                         rf"\bhalf\s+an?\s+({_UNIT})\b", re.IGNORECASE)


def spell_distances(text: str) -> str:
    """"from a good 20 metres out" -> "from 20 metres away", "no closer than 50 m" -> "from 50 m away", "a metre and
    a half" -> "1.5 metres": the distances both readers take for a standoff (CONVENTIONS.md)."""
    def half(m: re.Match) -> str:
        if m.group(2):
            return f"{float(m.group(1) or 1) + 0.5:g} {m.group(2)}"
        if m.group(4):
            return f"{float(m.group(3)) + 0.5:g} {m.group(4)}"
        return f"0.5 {m.group(5)}"
    text = _AND_A_HALF.sub(half, text)
    text = _DISTANCE_FILLER.sub(lambda m: f"from {m.group(1)} {m.group(2)} away", text)
    return _NO_CLOSER.sub(lambda m: f"from {m.group(1)} {m.group(2)} away", text)


#: a look with no object before a task on a pronoun: "take a close look and photograph it", "have a look and film them"
_LOOK_AND = re.compile(r"\b(?:take|have|get)\s+a\s+(?:(?:close|closer|quick|good|careful|proper|detailed)\s+)?look\s+"
                       r"and\s+(?:then\s+)?([a-z]+)\s+(it|them)\b", re.IGNORECASE)


def look_and_task(text: str) -> str:
    """"take a close look and photograph it" -> "inspect it and photograph it": the look is an inspection of what the
    task after it names (CONVENTIONS.md: inspect = look at closely)."""
    return _LOOK_AND.sub(lambda m: f"inspect {m.group(2)} and {m.group(1)} {m.group(2)}", text)


def _clean_verbs() -> str:
    forms = {f for phrase, kind in lexicon.VERBS.items() if " " not in phrase and str(kind).endswith("clean")
             for f in verb_form_set(phrase)}
    return "|".join(sorted(forms, key=len, reverse=True))


_CLEAN_OFF = re.compile(r"\b(" + _clean_verbs() + r")\s+(?:the\s+|any\s+|all\s+(?:the\s+)?|some\s+)?(?:[a-z'-]+\s+){1,3}?"
                        r"off\s+(?=(?:the|its|their|them|it|those|these|each|every|all|both|that|this|his|her|our)\b)",
                        re.IGNORECASE)


def clean_off(text: str) -> str:
    """"clean the moss off the war memorial" -> "clean the war memorial": what is cleaned is the thing the dirt comes
    off (CONVENTIONS.md: clean = clean, wash); the dirt only says why."""
    return _CLEAN_OFF.sub(lambda m: f"{m.group(1)} ", text)


#: "now" that ends a sentence, or is one, says when: at once ("Rescue tube to surfer by the rocks, now!", "IR search
#: now.", "Life jackets to people on the church roof. Now.")
_NOW = re.compile(r"(?:[.!?]\s+now\s*[.!]+|(?:,\s*|\s+)(?:right\s+)?now\s*(?=[.!]|$))", re.IGNORECASE)


def urgent_now(text: str) -> str:
    """A sentence-final "now" is urgency (CONVENTIONS.md: urgent, immediately -> priority 8): read as "urgently"."""
    return _NOW.sub(lambda m: ", urgently." if m.group(0)[0] in ".!?" else ", urgently", text)


#: who is writing, at a sentence's start: "Tower here, ...", "Hi, ops here.", "Estates here.", "It's the museum."
_SENDER = re.compile(r"(?:(?<=^)|(?<=[.!?]\s))\s*(?:(?:hi|hey|hello)\s*[,!]?\s*)?(?:[A-Za-z&]+\s+){0,2}?[A-Za-z&]+\s+here"
                     r"(?:\s+again)?\s*[,!.:;\-]+\s*", re.IGNORECASE)


def drop_greetings(text: str) -> tuple[str, list[str]]:
    """"Morning, could you do the stockpile survey?" -> "could you do the stockpile survey?": a greeting or the
    writer's name ("Tower here, ...", "Facilities here.") that opens a sentence is no part of the task (the fillers
    drop "hi" and "hey" wherever they are; "morning" names a time elsewhere, so only an opening one followed by a
    mark goes). Returns the text and the writers' names dropped ("security desk here"), for the warnings."""
    senders: list[str] = []

    def sender(m: re.Match) -> str:
        words = re.findall(r"[a-z&']+", m.group(0).lower())[:-1]
        words = [w for w in words if w not in {"hi", "hey", "hello", "again"}]
        if not words or any(w in _NOT_A_SENDER or w in lexicon.VERBS or verb_only(w) for w in words):
            return m.group(0)  # "Photograph everything here.", "Stay here.", "The crew is here,": no one signing
        senders.append(f"{' '.join(words)} here")
        return ""
    return _SENDER.sub(sender, _GREETING.sub("", text)), senders


_NOT_A_SENDER = frozenset({"is", "are", "was", "were", "be", "been", "stay", "wait", "hover", "hold", "remain", "come",
                           "land", "everything", "everyone", "all", "it", "them", "me", "us", "you", "we", "i", "they",
                           "there", "over", "out", "up", "down", "right", "just", "still", "from", "get"})


def drop_time_prefixes(text: str) -> str:
    """"pre-match checks", "post-concert cleanup", "mid-shift": a pre-/post-/mid- word says when, never what."""
    return _TIME_PREFIX.sub("", text)


#: adjuncts that say when, or in what state someone is: never an object or a place ("during the open day",
#: "throughout the night", "swimmers in difficulty", "a walker in distress")
_ADJUNCTS = re.compile(
    r"\s*\b(?:(?:during|throughout|for the duration of|over the course of)\s+[^,.;:!?()]*?"
    r"(?=\s*(?:[,.;:!?()]|\band\b|\bthen\b|\bbut\b|\bwith\b|\bso\b|$))"
    r"|in (?:difficulty|difficulties|distress|trouble|danger|a bad way|need of help))",
    re.IGNORECASE)


#: a clause of two describing words at a sentence's end: a manner ("..., nice and slowly", "..., low and fast")
_MANNER = re.compile(r",\s*([a-z]+)\s+and\s+([a-z]+)\s*(?=[.!?;]|$)", re.IGNORECASE)


def _manner(m: re.Match[str]) -> bool:
    return all(word_classes(w.lower()) & {"ADJ", "ADV"} for w in m.groups())


def drop_adjuncts(text: str) -> tuple[str, list[str]]:
    """``text`` without its adjuncts of time, state and manner, and the adjuncts dropped (for the warnings)."""
    dropped = [m.group(0).strip() for m in _ADJUNCTS.finditer(text)]
    text = _ADJUNCTS.sub("", text)
    manners = [m for m in _MANNER.finditer(text) if _manner(m)]
    for m in reversed(manners):
        text = text[: m.start()] + text[m.end() :]
    return text, dropped + [m.group(0).strip(", ") for m in manners]
