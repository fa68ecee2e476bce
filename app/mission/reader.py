"""The tolerant reader: instructions as operators write them (greetings, reasons, adjuncts) -> mission spec.

It finds task triggers (verbs, task nouns), reads each one's object phrase and keeps what qualifies
it (instrument -> capability, place -> qualifier, distance -> standoff [m], exceptions, ranges,
priority, optional); time, purpose and relative clauses only order or are ignored, and what it
ignored is reported as warnings. Only an instruction with no task whose action and object it can
identify is an error, quoting the words. The strict rules (:mod:`.rules`) run first; this reads
what they refuse.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from functools import lru_cache
from typing import ClassVar

from app.domain.mission import MissionSpec, TaskSpec
from app.domain.ontology import CLASS_PLANNING, SYNONYMS, normalise_label
from app.domain.tasks import TaskKind
from app.errors import GroundingError
from app.mission import reader_vocab as V
from app.mission.lexicon import NUMBER_WORDS
from app.mission.phrases import singular
from app.mission.tokens import _correct
from app.mission.tokens import english_words as _english

K = TaskKind
WORD_RE = re.compile(r"\d+(?:\.\d+)?|[a-z][a-z0-9_]*|[,;.!?:]")
SENTENCE_END = {".", ";", "!", "?"}
STOP = {",", ":"} | SENTENCE_END


def _inflect(verb: str) -> set[str]:
    forms = {verb, verb + "s", verb + "es", verb + "ed", verb + "d", verb + "ing", verb + verb[-1] + "ing",
             verb + verb[-1] + "ed"}
    if verb.endswith("e"):
        forms |= {verb[:-1] + "ing"}
    if verb.endswith("y"):
        forms |= {verb[:-1] + "ies", verb[:-1] + "ied"}
    return forms | set(V.IRREGULAR_PAST.get(verb, ()))


@lru_cache(maxsize=1)
def _tables():
    verbs: dict[tuple[str, ...], TaskKind] = {}
    past: set[tuple[str, ...]] = set()
    for phrase, kind in V.TASK_VERBS.items():
        head, *rest = phrase.split()
        for form in _inflect(head):
            verbs.setdefault((form, *rest), kind)
            past_form = form.endswith(("ed", "s")) or form in V.IRREGULAR_PAST.get(head, ())
            if past_form and form != head and not form.endswith("ing"):
                past.add((form, *rest))
    def tup(xs):
        return {tuple(x.split()) for x in xs}
    vocab = {w for p in [*V.TASK_VERBS, *V.TASK_NOUNS, *V.INSTRUMENTS, *V.COMPOUNDS, *V.AVOID_PHRASES,
                         *V.NO_RETURN_PHRASES, *V.RETURN_PHRASES, *V.OPTIONAL_PHRASES, *V.PRIORITY_PHRASES,
                         *SYNONYMS, *CLASS_PLANNING, "station", "metres", "meters", "camera", "missing"]
             for w in re.findall(r"[a-z]+", p.replace("_", " "))}
    return dict(verbs=verbs, past=frozenset(past), no_return=tup(V.NO_RETURN_PHRASES), ret=tup(V.RETURN_PHRASES),
                avoid=tup(V.AVOID_PHRASES), motion=tup(V.MOTION_PHRASES), subord=tup(V.SUBORDINATORS),
                seq_open=tup(V.SEQUENCE_OPENERS), seq=tup(V.SEQUENCE_CONNECTORS), optional=tup(V.OPTIONAL_PHRASES),
                priority={tuple(p.split()): v for p, v in V.PRIORITY_PHRASES.items()}, exceptions=tup(V.EXCEPTIONS),
                spatial={tuple(p.split()): v for p, v in V.SPATIAL.items()}, vocab=frozenset(vocab))


_FIRST_WORDS: dict[int, tuple[frozenset[str], int]] = {}


def _match(words: list[str], i: int, phrases, longest: int = 7) -> int:
    """Length of the longest phrase (tuple of words) of ``phrases`` starting at ``i``; 0 if none."""
    index = _FIRST_WORDS.get(id(phrases))
    if index is None:
        index = _FIRST_WORDS[id(phrases)] = (frozenset(p[0] for p in phrases), max(map(len, phrases), default=0))
    if i >= len(words) or words[i] not in index[0]:
        return 0
    for n in range(min(longest, index[1], len(words) - i), 0, -1):
        if tuple(words[i : i + n]) in phrases:
            return n
    return 0


def _prepare(text: str) -> str:
    t = text.replace("\u2019", "'").replace("\u2013", "-").replace("\u2014", ", ")
    t = re.sub(r"\b(it|there|that|what|who|here|where|he|she)'s\b", r"\1 is", t, flags=re.IGNORECASE)
    t = re.sub(r"\bcan't\b", "can not", t, flags=re.IGNORECASE)
    t = re.sub(r"\bwon't\b", "will not", t, flags=re.IGNORECASE)
    t = re.sub(r"n't\b", " not", t, flags=re.IGNORECASE)
    t = re.sub(r"'(s|re|ve|ll|d|m)\b", "", t, flags=re.IGNORECASE).replace("'", " ")
    t = re.sub(r"(\d)\s*(?:-|through|thru)\s*(\d)", r"\1 to \2", t)
    t = re.sub(r"(\d+(?:\.\d+)?)\s*(m|cm|km|ft)\b", r"\1 \2", t)
    t = re.sub(r"(\d)\s*%", r"\1 percent", t)
    t = re.sub(r"\bbroken-down\b", "broken", t, flags=re.IGNORECASE)
    t = re.sub(r"(?<=[A-Za-z])[-/](?=[A-Za-z])", " ", t)
    return t


@dataclass
class NP:
    cls: str | None
    words: list[str] = field(default_factory=list)
    count: int | None = None
    qualifiers: list[str] = field(default_factory=list)
    person_for: NP | None = None  # "search the park for her": who is looked for
    pronoun: str | None = None
    known: bool = True
    end: int = 0
    raw: str = ""
    possessive: bool = False


@dataclass
class Task:
    kind: TaskKind
    np: NP
    sentence: int
    group: int
    start: int
    caps: set[str] | None = None
    priority: int = 0
    required: bool = True
    standoff: float | None = None
    after: set[int] = field(default_factory=set)
    ref_after: set[int] = field(default_factory=set)  # "once the fire is out": that task only, not its pair
    pair: int | None = None


class Reading:
    """The spec a tolerant read produced, and what it ignored or doubted (warnings)."""

    def __init__(self, spec: MissionSpec, warnings: list[str]) -> None:
        self.spec, self.warnings = spec, warnings


class TolerantReader:
    def __init__(self, text: str, existing_ids=()) -> None:
        self.text = text
        self.t = _tables()
        self.tasks: list[Task] = []
        self.avoid: list[str] = []
        self.home = True
        self.warnings: list[str] = []
        self.mentions: list[tuple[str, bool]] = []  # (class, plural) in reading order
        self.existing_ids = set(existing_ids)
        self.unreadable: list[str] = []
        self.sentence_no = 0
        self.vague: list[str] = []
        self.carried_priority: list[int] = []
        self.carried = 0

    # ---------------------------------------------------------------- words
    def words_of(self, sentence: str) -> list[str]:
        out = []
        for w in WORD_RE.findall(sentence.lower()):
            known = w in self.t["vocab"] or w in _english() or not w.isalpha() or len(w) < 4
            out.append(w if known else _correct(w, self.t["vocab"]))
        return out

    def resolve(self, content: list[str]) -> tuple[str | None, bool]:
        """Class of a noun phrase's content words: (class, known to the ontology)."""
        words = [w for w in content if w not in V.DROP_MODIFIERS and not w.isdigit()] or list(content[-1:])
        if not words:
            return None, False
        sing = [*words[:-1], words[-1] if words[-1] in PLURALIA else singular(words[-1])]
        if sing[-1] in ONE_WORD:
            return ONE_WORD[sing[-1]], True
        for n in (3, 2):
            if len(sing) >= n:
                tail = " ".join(sing[-n:])
                if tail in V.COMPOUNDS:
                    return V.COMPOUNDS[tail], True
                raw = " ".join(words[-n:])
                if raw in V.COMPOUNDS:
                    return V.COMPOUNDS[raw], True
        for s in range(len(sing)):
            for phrase in (" ".join(sing[s:]), " ".join(words[s:])):
                if phrase.replace(" ", "_") in CLASS_PLANNING or phrase in SYNONYMS:
                    return normalise_label(phrase), True
        keep = [w for w in sing if w.isalpha()][-3:]
        if not keep or any(w in V.PREPOSITIONS or w in {"and", "or", "then", "you", "we", "it"} for w in keep):
            return None, False
        return "_".join(keep), False

    def referent(self, pronoun: str) -> str | None:
        person = pronoun in {"him", "her", "them", "they", "each one", "each of them", "all of them", "everyone"}
        mentioned = {c for c, _ in self.mentions} | {t.np.cls for t in self.tasks}
        if (pronoun in {"him", "her", "each one", "each of them", "all of them", "everyone"} or (
                pronoun in {"them", "they"} and "person" in mentioned)) and (
                "person" in mentioned or pronoun in {"him", "her"}):
            return "person"
        if pronoun in {"it", "its", "this", "that", "one"}:
            if self.tasks and self.tasks[-1].np.cls != "person" and self.tasks[-1].sentence >= self.sentence_no - 1:
                return self.tasks[-1].np.cls
            solid = [c for c, _ in reversed(self.mentions) if c != "person" and CLASS_PLANNING.get(c) != "free"]
            if solid:
                return solid[0]
        for cls, plural in reversed(self.mentions):
            if pronoun in {"him", "her"} and cls == "person":
                return cls
            if pronoun in {"them", "they", "each of them", "all of them", "each one", "everyone"} and (
                    cls == "person" or plural):
                return cls
            if pronoun in {"it", "its", "this", "that", "one"} and cls != "person":
                return cls
        return "person" if person else None

    def note_mentions(self, words: list[str]) -> None:
        for i, w in enumerate(words):
            for n in (2, 1):
                phrase = " ".join(words[i : i + n])
                if i + n <= len(words) and (phrase.replace(" ", "_") in CLASS_PLANNING or phrase in SYNONYMS
                                            or singular(phrase) in SYNONYMS):
                    self.mentions.append((normalise_label(phrase), words[i + n - 1].endswith("s")))
                    break

    # ---------------------------------------------------------------- noun phrases
    def np(self, w: list[str], i: int, end: int, post: bool = True) -> NP | None:
        """The noun phrase at ``i`` (up to ``end``) with its post-modifiers; None when there is none."""
        count = None
        every = False
        possessive = False
        while i < end:
            x = w[i]
            if x in {"his", "her", "its", "their"} and i + 1 < end and w[i + 1] not in STOP | V.PREPOSITIONS | {
                    "and", "then", "too", "there"}:
                k = i + 1
                while k < end and w[k] not in STOP and w[k] not in V.PREPOSITIONS and w[k] not in {"and", "then"}:
                    k += 1
                if singular(w[k - 1]) in PART_WORDS | {"position", "location", "spot", "number", "plate"}:
                    cls = self.referent(x)
                    np = NP(cls=cls, pronoun=x, end=k)
                    return np
                possessive = True
                i += 1
                continue
            if tuple(w[i : i + 2]) == ("each", "one") and (i + 2 >= end or w[i + 2] not in {"of"}):
                return NP(cls=self.referent("each one"), pronoun="each one", end=i + 2)
            if tuple(w[i : i + 3]) in {("each", "of", "them"), ("all", "of", "them"), ("both", "of", "them")}:
                return NP(cls=self.referent("each of them"), pronoun="each of them", end=i + 3)
            if tuple(w[i : i + 3]) == ("half", "a", "dozen"):
                count, i = 6, i + 3
            elif tuple(w[i : i + 2]) == ("a", "dozen"):
                count, i = 12, i + 2
            elif tuple(w[i : i + 3]) in {("a", "couple", "of"), ("a", "pair", "of")}:
                count, i = 2, i + 3
            elif x in {"the", "a", "an", "all", "every", "each", "any", "some", "of", "these", "those", "this",
                       "our", "your", "my", "few", "several", "more", "other", "further", "possible", "potential"}:
                every |= x in {"all", "every", "each", "any"}
                i += 1
            elif x == "both" and (i + 1 >= end or w[i + 1] in STOP | V.PREPOSITIONS | {"and", "then"}):
                return NP(cls=self.referent("them"), pronoun="both", count=2, end=i + 1)
            elif x == "both":
                count, i = 2, i + 1
            elif (x.isdigit() or x in NUMBER_WORDS) and x not in {"one", "single"} and i + 1 < end and (
                    w[i + 1] not in STOP and w[i + 1] not in {"to", "and", "percent", "m", "metres", "meters"}):
                count, i = (int(x) if x.isdigit() else NUMBER_WORDS[x]), i + 1
            elif x in {"one", "single"} and i + 1 < end and w[i + 1] == "of":
                i += 2
            else:
                break
        if i >= end or w[i] in STOP:
            return None
        # pronouns
        two = " ".join(w[i : i + 3]) if " ".join(w[i : i + 3]) in {"each of them", "all of them"} else None
        pro = two or (w[i] if w[i] in V.PRONOUNS_PERSON | V.PRONOUNS_THING | {"anything", "everything"} else None)
        if pro in {"one", "ones"} and i + 1 < end and w[i + 1] not in STOP | V.PREPOSITIONS:
            pro = None
        if pro:
            if pro in {"anything", "everything"}:
                return NP(cls=None, pronoun=pro, end=i + 1)
            cls = self.referent(pro)
            j = i + len(pro.split())
            np = NP(cls=cls, pronoun=pro, count=count, end=j)
            if pro in {"its", "their", "her", "his"}:
                np.end = self._skip_content(w, j, end)
            if post:
                self._post(w, np, np.end, end)
            return np
        j = i
        content: list[str] = []
        while j < end:
            x = w[j]
            if x in STOP or x in {"and", "or", "then", "but", "nor", "that", "which", "who", "where", "you", "we",
                                   "they", "i", "if", "so", "to", "while", "until", "till", "once", "when",
                                   "before", "after", "because", "please", "percent", "is", "are", "was", "were",
                                   "has", "have", "will", "can", "could", "should", "would", "not", "do",
                                   "too", "there", "here", "though", "the", "a", "an", "also", "as",
                                   "all", "every", "each", "any", "found", "seen", "stuck", "left", "hurt"}:
                break
            if x in V.PREPOSITIONS and not (x in {"of"} and content and (content[-1] in V.MEASURE_HEADS
                                                                      or content[-1] in {"bottle", "pair"})) and (
                    not (x in {"up", "down", "off"} and not content)):
                break
            if x == "of" and content and content[-1] in {*V.TASK_NOUNS, "picture"}:
                content = []
                j += 1
                while j < end and w[j] in DETS:
                    j += 1
                continue
            if x == "of" and content:  # "rows of panels", "the blades of turbine 3": the measured thing names it
                content = []
                j += 1
                while j < end and w[j] in DETS:
                    j += 1
                continue
            if content and x.endswith(("ing", "ed")) and x not in SYNONYMS and x not in CLASS_PLANNING and (
                    x.endswith("ed") or j + 1 >= end or w[j + 1] in V.PREPOSITIONS or w[j + 1] in STOP
                    or w[j + 1] in {"to", "and", "the"}):
                break
            if content and self._trigger_at(w, j) and j + 1 < end and (w[j + 1] in NOUNISH_NEXT or w[j + 1].isdigit()):
                break
            if x.isdigit() or (len(x) == 1 and x.isalpha() and content):
                break
            if x in {"nearest", "closest"}:
                break
            content.append(x)
            j += 1
        if content and singular(content[-1]) in PART_WORDS | {"crack", "damage", "leak"} and j < end and w[j] in {
                "on", "in", "of", "at"}:
            owner = self.np(w, j + 1, end, post=post)
            if owner is not None and owner.cls:
                return owner
        numbered = j < end and w[j].isdigit()
        if content and content[-1] in V.MEASURE_HEADS and len(content) > 1 and (
                numbered or self.resolve(content[:-1])[1]):
            content = content[:-1]
        if len(content) > 1 and singular(content[-1]) in GENERIC_HEADS:
            content = content[:-1]
        if not content:
            return None
        qualifiers = [self.QUAL[x] for x in content if x in self.QUAL]
        cls, known = self.resolve(content)
        if cls is None:
            return None
        if cls in V.MEASURE_HEADS or singular(content[-1]) in {"row", "block", "section", "bay"}:
            ctx = [c for c, _ in reversed(self.mentions) if c not in {"person"}]
            cls = ctx[0] if ctx else cls
        if "damaged" in qualifiers and cls == "building":
            cls, qualifiers = "damaged_structure", [q for q in qualifiers if q != "damaged"]
        kept = [x for x in content if x not in V.DROP_MODIFIERS] or content[-1:]
        np = NP(cls=cls, words=content, count=count, qualifiers=qualifiers, known=known,
                raw="_".join([*kept[:-1], singular(kept[-1])]), possessive=possessive)
        j = self._index(w, j, end, np)
        if singular(content[-1]) in V.MEASURE_HEADS | {"row", "block", "section", "bay"} and j + 1 < end and w[j] == "of":
            owner = self.np(w, j + 1, end, post=False)  # "rows 3 to 8 of the orchard"
            if owner is not None and owner.cls:
                np.cls, np.raw, np.known, j = owner.cls, owner.raw, owner.known, owner.end
        np.end = j
        if post:
            self._post(w, np, j, end)
        self.mentions.append((cls, content[-1].endswith("s")))
        return np

    QUAL: ClassVar[dict[str, str]] = {"reachable": "reachable", "accessible": "reachable", "damaged": "damaged", "collapsed": "damaged",
            "broken": "damaged", "destroyed": "damaged", "dirty": "dirty", "dusty": "dirty", "parked": "parked",
            "trapped": "trapped", "stranded": "stranded", "injured": "injured", "burning": "burning"}

    def _skip_content(self, w, j, end):
        while j < end and w[j] not in STOP and w[j] not in V.PREPOSITIONS and w[j] not in {"and", "then", "or"}:
            j += 1
        return j

    def _index(self, w, j, end, np: NP) -> int:
        if j < end and w[j].isdigit():
            a = w[j]
            if j + 2 < end and w[j + 1] == "to" and w[j + 2].isdigit():
                np.qualifiers.append(f"index:{a}-{w[j + 2]}")
                j += 3
            elif j + 2 < end and w[j + 1] == "and" and w[j + 2].isdigit():
                j += 3
            else:
                np.qualifiers.append(f"index:{a}")
                j += 1
            np.count = None
        while j < end and len(w[j]) == 1 and w[j].isalpha() or (j + 1 < end and w[j] == "and" and len(w[j + 1]) == 1
                                                                 and w[j + 1].isalpha()):
            j += 1
        return j

    def _post(self, w: list[str], np: NP, j: int, end: int) -> None:
        """Post-modifiers: places (qualifiers), exceptions, ranges, relative clauses, 'for <people>'."""
        while j < end:
            x = w[j]
            if self.boundary(w, j) and x not in {"except", "apart", "excluding"}:
                break
            n = _match(w, j, self.t["exceptions"], 3)
            if n:
                k = j + n
                adj = []
                while k < end and w[k] not in STOP and w[k] not in {"one", "ones", "and", "then"}:
                    if w[k] not in {"the", "a", "an", "those", "that"}:
                        adj.append(w[k])
                    k += 1
                if k < end and w[k] in {"one", "ones"}:
                    k += 1
                if adj:
                    np.qualifiers.append(f"not:{adj[-1] if len(adj) == 1 else '_'.join(adj)}")
                j = k
                continue
            if x in {"you", "we", "that", "which", "who", "they"}:  # relative clause
                k = j
                while k < end and w[k] not in STOP and w[k] not in {"and", "then"}:
                    k += 1
                clause = w[j:k]
                if {"reach", "access", "reachable", "accessible"} & set(clause) and "not" not in clause:
                    np.qualifiers.append("reachable")
                elif clause[:1] == ["who"] or clause[:1] == ["that"]:
                    for q in clause:
                        if q in self.QUAL:
                            np.qualifiers.append(self.QUAL[q])
                j = k
                continue
            if x in self.QUAL:
                np.qualifiers.append(self.QUAL[x])
                j += 1
                continue
            if x == "for":
                sub = self.np(w, j + 1, end) if j + 1 < end and w[j + 1] not in {"as"} else None
                if sub is not None and sub.cls == "person" and not np.possessive:
                    np.person_for = sub
                    j = sub.end
                    continue
                j = self._skip_phrase(w, j + 1, end)
                while j + 1 < end and w[j] == "and" and not self._trigger_at(w, j + 1) and w[j + 1] not in V.NOUN_CONTEXT:
                    j = self._skip_phrase(w, j + 1, end)
                continue
            n = _match(w, j, self.t["spatial"], 3)
            if n:
                sub = self.np(w, j + n, end, post=False)
                if sub is None:
                    j += n
                    continue
                if sub.cls and sub.cls not in V.NON_ANCHORS and not sub.pronoun and sub.words and (
                        sub.words[-1] not in V.NON_ANCHORS or sub.known):
                    rel = V.SPATIAL[" ".join(w[j : j + n])]
                    if x not in {"nearest", "closest"}:
                        np.qualifiers.append(f"{rel}:{sub.raw or sub.cls}")
                if any(q.startswith("index:") for q in sub.qualifiers) and np.qualifiers and np.qualifiers[-1].startswith(
                        ("in:", "on:", "near:")) and np.qualifiers[-1].endswith(sub.raw or "\0"):
                    np.qualifiers.pop()  # "labels in racks 1-8": the range selects, the place does not
                if sub.words and (singular(sub.words[-1]) in V.MEASURE_HEADS | {"row", "block", "section", "bay"}
                                  or sub.cls == np.cls):
                    np.qualifiers.extend(q for q in sub.qualifiers if q.startswith("index:"))
                j = max(sub.end, j + n)
                continue
            if x in V.PREPOSITIONS:
                sub = self.np(w, j + 1, end, post=False)
                j = sub.end if sub is not None and sub.end > j + 1 else j + 1
                continue
            j += 1
            if x.endswith("ing"):
                continue
        np.end = j
        np.qualifiers = list(dict.fromkeys(np.qualifiers))

    def _skip_phrase(self, w, j, end) -> int:
        while j < end and not self.boundary(w, j):
            j += 1
        return j

    def boundary(self, w, j) -> bool:
        """Where a clause ends: punctuation, connectors, another task, a home/avoid/time phrase."""
        t = self.t
        x = w[j]
        return (x in STOP or x in {"and", "then", "or"} or self._trigger_at(w, j) or self.noun_trigger(w, j)
                or bool(_match(w, j, t["subord"], 3) and x != "as") or bool(_match(w, j, t["avoid"], 5))
                or bool(_match(w, j, t["seq"], 3)) or bool(_match(w, j, t["optional"], 4))
                or bool(_match(w, j, t["priority"], 4)) or x in {"except", "apart", "excluding"})

    def noun_trigger(self, w, j) -> bool:
        x = w[j]
        if x not in V.TASK_NOUNS or (j and w[j - 1] in V.NOUN_CONTEXT and x in V.NOUN_TASK_BLOCKERS):
            return False
        nxt = w[j + 1] if j + 1 < len(w) else None
        return nxt in {"of", "over", "along", "on", "across", "around", ","} or nxt is None

    # ---------------------------------------------------------------- triggers
    def _trigger_at(self, w: list[str], i: int) -> bool:
        return bool(self._verb(w, i)[0])

    def _verb(self, w: list[str], i: int) -> tuple[int, TaskKind | None]:
        if i and w[i - 1] in V.NOUN_CONTEXT:
            return 0, None
        n = _match(w, i, self.t["verbs"])
        if n:
            if w[i] == "fly" and n == 1:
                return 0, None
            return n, self.t["verbs"][tuple(w[i : i + n])]
        return 0, None


NOUNISH_NEXT = frozenset({"the", "a", "an", "all", "every", "each", "any", "some", "both", "his", "her", "their",
                          "its", "our", "it", "them"})


DEFAULT_CAPS = {K.visit: {"camera"}, K.inspect: {"camera"}, K.photograph: {"camera"}, K.scan: {"scanner"},
                K.patrol: {"camera"}, K.clean: {"cleaning_kit"}, K.pickup: {"payload"}, K.deliver: {"payload"},
                K.suppress: {"water_tank"}, K.collect_water: {"water_tank"}}
#: unknown verbs of a clause that only add to a task ("... and flash the indicator"): ignored, with a warning
IGNORABLE_VERBS = frozenset(["flash", "report", "shut", "alert", "notify", "tell", "send", "stream", "relay", "count", "confirm", "identify", "note", "log", "let", "keep", "stay", "remain", "wait", "fly", "head", "go", "come", "use", "make", "pop", "hover", "beep", "light", "signal", "show", "track", "follow", "give", "plan", "tag", "share", "upload", "print", "film", "pass"])
STANDOFF_NEXT = {"standoff", "stand", "distance", "away", "off", "from", "clear"}
STANDOFF_PREV = {"from", "standoff", "least", "about", "approximately", "around", "roughly", "keep", "keeping",
                 "maintain", "safe", "of", "within"}
NOT_STANDOFF = {"agl", "altitude", "clearance", "s", "per", "gsd", "high", "above", "below", "height", "up", "amsl",
                "asl", "ceiling", "max", "under", "wide", "long", "deep", "radius", "grid", "spacing", "overlap"}
UNITS = {"m": 1.0, "metre": 1.0, "metres": 1.0, "meter": 1.0, "meters": 1.0, "ft": 0.3048, "feet": 0.3048,
         "foot": 0.3048}
#: words after which a task verb is a verb, not part of a noun phrase or a report ("the gate guard says")
VERB_LEAD = frozenset({"and", "then", "also", "to", "please", "you", "just", "mind", "first", "next", "finally",
                       "afterwards", "now", "not", "or", "plus", "can", "could", "would", "will", "help", "let", "us",
                       "we", "i", "go", "come", "but", "again", "must", "should", "need", "want",
                       "like", "ideally", "possibly", "kindly", "quickly", "carefully", "slowly", "someone",
                       "somebody", "one", "drones", "uavs", "team", "too", "later", "them", "it"})
CLAUSE_SUBJECTS = {"you", "we", "they", "he", "she", "it", "have", "has", "had", "is", "are", "been", "be", "to",
                   "will", "can", "i", "drones", "uavs", "team"}
DONE_WORDS = {"done", "finished", "complete", "completed", "through"}


def _run(self: TolerantReader) -> Reading:
    prepared = _prepare(self.text)
    words = self.words_of(prepared)
    sentences, cur = [], []
    for x in words:
        if x in SENTENCE_END:
            if cur:
                sentences.append(cur)
            cur = []
        else:
            cur.append(x)
    if cur:
        sentences.append(cur)
    prev: list[int] = []
    for s, w in enumerate(sentences):
        made = self.sentence(w, s, prev)
        if made:
            prev = made
        self.note_mentions(w)
    if self.tasks and self.vague:
        err = GroundingError(
            f"could not understand {'; '.join(repr(v) for v in self.vague)} (no action I know) in {self.text.strip()!r}; "
            f"the rest reads as {sorted(f'{t.kind.value}:{t.np.cls}' for t in self.tasks)}", where="instruction")
        err.partial = True
        raise err
    if not self.tasks or self.vague:
        raise GroundingError(
            f"could not understand {self.text.strip()!r}: no task whose action and object I can identify"
            + (f" (unclear: {'; '.join(repr(u) for u in self.unreadable)})" if self.unreadable else ""),
            where="instruction")
    self.warnings.extend(f"ignored {u!r}" for u in dict.fromkeys(self.unreadable))
    return Reading(self.spec(), self.warnings)


TolerantReader.run = _run


def _sentence(self: TolerantReader, w: list[str], s: int, prev: list[int]) -> list[int]:
    t = self.t
    heading_optional = heading_priority = 0
    if ":" in w:
        c = w.index(":")
        head, rest = w[:c], w[c + 1 :]
        if any(_match(head, k, t["optional"], 5) for k in range(len(head))):
            heading_optional = 1
        heading_priority = max((t["priority"][tuple(head[k : k + n])] for k in range(len(head)) for n in (1, 2, 3)
                                if tuple(head[k : k + n]) in t["priority"]), default=0)
        has_trigger = any((self._verb(rest, k)[0] and not (rest[k] in V.INSTRUMENTS and (
            k + 1 >= len(rest) or rest[k + 1] in STOP))) or self.noun_trigger(rest, k) for k in range(len(rest)))
        w = rest if has_trigger else [*head, ",", *rest]
    self.sentence_no = s
    before_effect = (list(self.avoid), self.home)
    n = len(w)
    consumed = [False] * n
    marks: list[tuple[int, str, object]] = []  # (position, what, value)
    has_seq = any(_match(w, k, t["seq"], 4) for k in range(n))
    for k in range(n):
        if consumed[k]:
            continue
        m = _match(w, k, t["priority"], 5)
        if m and not (w[k : k + m] == ["first", "of", "all"] and has_seq):
            marks.append((k, "priority", t["priority"][tuple(w[k : k + m])]))
            consumed[k : k + m] = [True] * m
            continue
        m = _match(w, k, t["optional"], 5)
        if m:
            marks.append((k, "optional", False))
            consumed[k : k + m] = [True] * m
            continue
        x = w[k]
        if re.fullmatch(r"\d+(\.\d+)?", x) and k + 1 < n and w[k + 1] in UNITS:
            nxt = w[k + 2] if k + 2 < n else ""
            before = w[max(0, k - 3) : k]
            if nxt in NOT_STANDOFF or (before and before[-1] in NOT_STANDOFF):
                consumed[k : k + 3] = [True] * min(3, n - k)
                continue
            if nxt in STANDOFF_NEXT or (before and before[-1] in STANDOFF_PREV) or "distance" in before or (
                    "standoff" in before):
                marks.append((k, "standoff", float(x) * UNITS[w[k + 1]]))
                a = k
                while a > 0 and w[a - 1] in STANDOFF_PREV | {"a", "at", "distance", "of", "keep"}:
                    a -= 1
                b = k + 2
                while b < n and w[b] in {"standoff", "stand", "distance", "away", "off"}:
                    b += 1
                consumed[a:b] = [True] * (b - a)
        elif x in {"standoff", "distance"} and not any(mk[1] == "standoff" for mk in marks):
            pass
    groups: list[list[int]] = [[]]
    self.unordered = set()
    pending_after: list[int] = []
    pending_before: list[int] = []
    i = 0
    while i < n and (w[i] in V.FILLER_WORDS or w[i] == ","):
        i += 1
    m = _match(w, i, t["seq_open"], 5)
    seq_lead = bool(m)
    if m:
        i += m
    elliptic = seq_lead
    last_connector = None
    fresh = clause_open = True
    clause_start = i
    while i < n:
        x = w[i]
        if clause_open:
            clause_start, clause_open = i, False
        if x in V.INSTRUMENTS and not self._verb(w, i)[0] and not self.noun_trigger(w, i):
            i += 1  # "IR inspection", "thermal imaging of": the task noun or verb that follows
            continue
        m_not = _match(w, i, NOT_TASKS, 4)
        if m_not:
            j = self._skip_phrase(w, i + m_not, n)
            self.unreadable.append(" ".join(w[i:j]))
            self.vague.append(" ".join(w[i:j]))
            i = j
            continue
        if consumed[i]:
            i += 1
            fresh = clause_open = True
            continue
        n_exc = _match(w, i, t["exceptions"], 3)
        if n_exc and w[i] != "but" and self.tasks and groups[-1]:
            probe = NP(cls=None)
            self._post(w, probe, i, n)
            self.tasks[groups[-1][-1]].np.qualifiers.extend(q for q in probe.qualifiers if q.startswith("not:"))
            i = max(probe.end, i + 1)
            continue
        if x == "," and len(groups) > 1 and groups[-1] and i + 1 < n and self._verb(w, i + 1)[0]:
            groups.append([])  # "A and then B, C": the 'then' binds B only
            self.unordered.add(len(groups) - 1)
        if x in {",", ":"} or x in {"and", "or", "but", "also", "plus", "please", "too"}:
            last_connector = x if x != "," or last_connector is None else last_connector
            i += 1
            fresh = clause_open = True
            continue
        m = _match(w, i, t["seq"], 4)
        if m and not (w[i] == "next" and i + 1 < n and w[i + 1] in {"door", "to"}):
            if groups[-1]:
                groups.append([])
            elliptic = True
            i += m
            fresh = clause_open = True
            continue
        if tuple(w[i : i + 3]) in {("in", "this", "order"), ("in", "that", "order"), ("in", "that", "sequence"),
                                   ("in", "this", "sequence"), ("in", "sequence",)} or tuple(w[i : i + 2]) == (
                                       "in", "sequence"):
            flat = [k for g in groups for k in g]
            groups = [[k] for k in flat] + [[]]
            i += 3
            continue
        negated = i >= 1 and w[i - 1] == "not" or (i >= 2 and w[i - 2] == "not")
        m = _match(w, i, t["avoid"], 7)
        if m:
            i = self.avoid_clause(w, i + m, n)
            fresh = clause_open = True
            continue
        m = _match(w, i, t["no_return"], 4)
        if m and not (negated and w[i] in {"land", "hover", "hold", "stay", "touch", "park"}):
            j = i + m
            rest = w[j : j + 3]
            homeish = any(h in rest for h in ("home", "base", "launch", "start", "takeoff"))
            holds_a_thing = w[i] == "hold" and j < n and w[j] in {"the", "a"} and "position" not in w[j : j + 3]
            if (not homeish or w[i] in {"stay", "hold", "hover", "remain", "loiter"} or "not" in w[i : i + m]) and (
                    not holds_a_thing):
                self.home = False
            i = self._skip_clause(w, j, n)
            fresh = clause_open = True
            continue
        m = _match(w, i, t["ret"], 4)
        if m and not (w[i] in {"home", "return"} and i > 0 and w[i - 1] in V.NOUN_CONTEXT):
            if negated:
                self.home = False
            i = self._skip_clause(w, i + m, n)
            fresh = clause_open = True
            continue
        m = _match(w, i, t["subord"], 4)
        if m and not (w[i] in {"after", "before"} and i + 1 < n and w[i + 1] in {"that", "this", "which"}):
            k = i + m
            while k < n and w[k] != ",":
                if k > i + m and (w[k] == "and" and k + 1 < n and (self._verb(w, k + 1)[0]
                                                                 or _match(w, k + 1, t["avoid"], 6))):
                    break
                if k > i + m and (w[k] in {"please", "could", "can", "would"} or (
                        self._verb(w, k)[0] and w[k - 1] not in CLAUSE_SUBJECTS)):
                    break
                k += 1
            clause = w[i + m : k]
            follows_task = any(self._verb(w, q)[0] for q in range(k + 1, min(n, k + 4))) or (
                k + 1 < n and (w[k + 1] in V.FILLER_WORDS or w[k + 1] in V.TASK_NOUNS))
            leading = (not groups[-1] and not any(groups)) or (k < n and w[k] == "," and follows_task)
            refs = self.references(w[i], clause, groups, prev, s)
            if refs:
                if w[i] == "before":
                    if leading:
                        pending_before.extend(refs)
                    else:
                        for r in refs:
                            self.tasks[r].after.update(groups[-1])
                elif w[i] in {"once", "when", "after", "as soon as", "whenever"} or w[i : i + m] == [
                        "as", "soon", "as"]:
                    if leading:
                        pending_after.extend(refs)
                    else:
                        for g in groups[-1]:
                            self.tasks[g].ref_after.update(refs)
            elif clause:
                self.warnings.append(f"ignored {' '.join(w[i:k])!r}")
            i = k
            fresh = clause_open = True
            continue
        m = _match(w, i, t["motion"], 6)
        if m and not self._verb(w, i)[0] or (m and w[i] in {"fly", "head", "go", "pop", "use", "using", "do"}):
            j = i + m
            if w[i] in {"use", "using"}:
                j = self._skip_phrase(w, j, n)
                if j < n and w[j] == "to":
                    j += 1
            else:
                while j < n and w[j] not in STOP and w[j] not in {"and", "then"} and not self._verb(w, j)[0]:
                    j += 1
            i = j
            fresh = clause_open = True
            continue
        m, kind = self._verb(w, i)
        if m and (tuple(w[i : i + m]) in t["past"] or not (fresh or w[i - 1] in VERB_LEAD or w[i - 1].endswith("ly")
                                                             or w[i - 1] in V.INSTRUMENTS)):
            m = 0
        if m and self.noun_trigger(w, i) and i + 1 < n and w[i + 1] in {",", "of"}:
            m = 0  # "Lidar map, flooded farmland": the task noun
        if m and x in V.TASK_NOUNS and i + 1 < n and self.noun_trigger(w, i + 1):
            m = 0  # "Photo survey, substation yard": the last task noun decides
        if m and x in V.INSTRUMENTS and any(self.noun_trigger(w, q) for q in range(i + 1, min(n, i + 3))):
            m = 0  # "lidar scan of ...": the instrument of the task noun
        noun_kind = None
        if not m and self.noun_trigger(w, i):
            noun_kind = V.TASK_NOUNS[x]
        if not m and noun_kind is None and elliptic and groups and self.tasks and (
                self.tasks[-1].kind not in (K.deliver, K.pickup)):
            np = self.np(w, i, n)
            verb_like = np is not None and len(np.words) == 1 and not np.known and i + 1 < n and w[i + 1] in NOUNISH_NEXT
            if np is not None and np.cls and not verb_like and not any(q in V.TASK_NOUNS for q in w[i : np.end]):
                kind, m = self.tasks[-1].kind, 0
                ids = self.make(kind, [np], s, len(groups) - 1, clause_start)
                self._place(ids, groups, pending_after, pending_before, seq_lead and len(groups) == 1, prev)
                i = max(np.end, i + 1)
                elliptic = False
                continue
        if m or noun_kind is not None:
            start = i
            if m:
                ids, i = self.task(kind, w, clause_start, i + m, n, s, len(groups) - 1)
            else:
                ids, i = self.noun_task(noun_kind, w, i, n, s, len(groups) - 1, clause_start)
            self._place(ids, groups, pending_after, pending_before, seq_lead and len(groups) == 1, prev)
            if not ids and m:
                quote = " ".join(w[start:i]) or x
                self.unreadable.append(quote)
            elliptic = False
            last_connector = None
            fresh = False
            continue
        # a word no rule claims: an unknown verb opening a clause is unreadable, the rest only warned about
        fresh = False
        j = self._skip_phrase(w, i + 1, n)
        span = " ".join(w[i:j])
        if x not in V.FILLER_WORDS and x not in self.t["vocab"] and x not in IGNORABLE_VERBS and (
                last_connector == "and" and j > i and (j == n or w[j] in STOP)) and self.tasks and x.isalpha() and (
                x not in SYNONYMS and x.replace("_", " ") not in CLASS_PLANNING):
            raise GroundingError(f"could not understand {span!r} (not a task I know) in {self.text.strip()!r}",
                                 where="instruction")
        if span and x not in V.FILLER_WORDS:
            self.unreadable.append(span)
        i = j
        last_connector = None
    made = [k for g in groups for k in g]
    effect = (self.avoid, self.home)
    if not made and effect == before_effect:
        lead = [x for x in w if x not in V.FILLER_WORDS and x not in {",", "and", "then"}]
        if len(lead) >= 2 and lead[1] in IMPERATIVE_OBJECT and lead[0] not in self.t["vocab"] and lead[0].isalpha() and (
                lead[0] not in IGNORABLE_VERBS and lead[0] not in SYNONYMS and lead[0] not in _english()):
            self.vague.append(" ".join(lead))  # "Frobnicate every glorp": an order whose action is unknown
    if made and self.carried:
        for k in made:
            self.tasks[k].priority = max(self.tasks[k].priority, self.carried)
        self.carried = 0
    for pos, what, value in marks:
        targets = self._targets(pos, made, what, prev)
        if what == "priority" and self.carried_priority:
            self.carried, self.carried_priority = max(self.carried, int(value)), []
        for k in targets:
            task = self.tasks[k]
            if what == "priority":
                task.priority = max(task.priority, int(value))
            elif what == "optional":
                task.required = False
            elif what == "standoff" and task.standoff is None:
                task.standoff = float(value)
    self._instruments(w, made, prev)
    for k in made:
        self.tasks[k].priority = max(self.tasks[k].priority, heading_priority)
        if heading_optional:
            self.tasks[k].required = False
    return made


TolerantReader.sentence = _sentence


PLURALIA = frozenset({"fireworks", "roadworks", "works", "premises", "headquarters", "barracks", "stairs", "news"})
PART_WORDS = frozenset({"blade", "edge", "leading", "plate", "tyre", "tire", "exterior", "surface", "crack",
                        "window", "facade"})
GENERIC_HEADS = frozenset({"system", "installation", "exterior", "assembly", "label", "interior"})
ONE_WORD = {"westbound": "road", "eastbound": "road", "northbound": "road", "southbound": "road","turbine": "wind_turbine", "turbines": "wind_turbine", "wtg": "wind_turbine", "wtgs": "wind_turbine"}
CLAUSE_BREAK = {"then", "and"}
#: a sentence opening "<unknown word> the|every|all ..." is an order whose action is unknown
IMPERATIVE_OBJECT = frozenset({"the", "a", "an", "every", "all", "each", "some", "any", "those", "these", "my", "our",
                               "both", "everything", "it", "them"})
#: phrases with a task verb that name no task ("take care of the problem"): the error quotes them
NOT_TASKS = frozenset(tuple(p.split()) for p in (
    "take care of", "deal with", "sort it out", "sort out", "sort things out", "make it happen", "look after",
    "do your thing", "do the usual", "do the thing", "do whatever",
))


def _skip_clause(self: TolerantReader, w, j, n):
    while j < n and w[j] not in STOP and w[j] not in CLAUSE_BREAK:
        j += 1
    return j


def _clause_end(self: TolerantReader, w, i, n):
    t = self.t
    k = i
    while k < n:
        if w[k] in SENTENCE_END or _match(w, k, t["seq"], 4) and w[k] != "next":
            break
        if w[k] in {"and", ",", "then", "but"} and k + 1 < n:
            q = k + 1
            while q < n and w[q] in {"also", "please", "then", ","}:
                q += 1
            if q < n and (self._verb(w, q)[0] or _match(w, q, t["avoid"], 6) or _match(w, q, t["ret"], 3)
                          or _match(w, q, t["no_return"], 3) or _match(w, q, t["subord"], 3)
                          or _match(w, q, t["optional"], 4) or _match(w, q, t["priority"], 4)):
                break
        k += 1
    return k


def _avoid_clause(self: TolerantReader, w, j, n):
    while j < n:
        while j < n and w[j] in {"the", "a", "an", ",", "and", "or", "any"}:
            j += 1
        np = self.np(w, j, n)
        if np is None:
            break
        if np.cls:
            self.avoid.append(np.cls)
        j = max(np.end, j + 1)
        if not (j < n and w[j] in {"and", "or", ","} and j + 1 < n and not self._verb(w, j + 1)[0]
                and not _match(w, j + 1, self.t["ret"], 3) and not _match(w, j + 1, self.t["no_return"], 3)):
            break
    return self._skip_clause(w, j, n)


def _references(self: TolerantReader, marker, clause, groups, prev, s):
    if DONE_WORDS & set(clause) or clause in ([], ["that"], ["this"]):
        return list(groups[-1]) if groups[-1] else list(prev)
    kinds: tuple = ()
    for k, x in enumerate(clause):
        if x in V.REFERENCE_VERBS:
            kinds = V.REFERENCE_VERBS[x]
            break
        m, kind = self._verb(clause, k)
        if m and not (k and clause[k - 1] in {"the", "a"}):
            kinds = (kind,)
            break
    if not kinds:
        return []
    hits = [k for k, task in enumerate(self.tasks) if task.kind in kinds]
    if not hits:
        return []
    last_sentence = max(self.tasks[k].sentence for k in hits)
    return [k for k in hits if self.tasks[k].sentence == last_sentence]


def _place(self: TolerantReader, ids, groups, pending_after, pending_before, seq_lead, prev):
    g = len(groups) - 1
    for k in ids:
        task = self.tasks[k]
        if g > 0 and g not in self.unordered:
            task.after.update(groups[g - 1])
        elif seq_lead:
            task.after.update(prev)
        task.ref_after.update(pending_after)
    for r in pending_before:
        self.tasks[r].after.update(ids)
    groups[-1].extend(ids)


def _make(self: TolerantReader, kind, objs, s, g, start) -> list[int]:
    ids = []
    for np in objs:
        if np.cls is None:
            continue
        if np.person_for is not None and kind in (K.scan, K.inspect, K.patrol, K.visit, K.photograph):
            who = np.person_for
            quals = list(who.qualifiers)
            if np.cls != "person" and not np.pronoun:
                quals.append(f"in:{np.raw or np.cls}")
            np = NP(cls="person", count=who.count, qualifiers=quals)
            kind = K.scan if kind != K.visit else kind
        self.tasks.append(Task(kind=kind, np=np, sentence=s, group=g, start=start))
        ids.append(len(self.tasks) - 1)
    return ids


DETS = {"the", "a", "an", "all", "every", "each", "any", "some", "both", "those", "these", "our", "their"}


def _objects(self: TolerantReader, w, i, n) -> tuple[list[NP], int]:
    t = self.t
    np = self.np(w, i, n)
    if np is None:
        return [], i
    objs, j = [np], np.end
    first_det = i < n and w[i] in DETS
    while j + 1 < n and (w[j] in {"and", "or"} or (w[j] == "," and w[j + 1] in DETS)):
        k = j + 1
        if (self._verb(w, k)[0] or _match(w, k, t["avoid"], 6) or _match(w, k, t["ret"], 3)
                or _match(w, k, t["no_return"], 3) or _match(w, k, t["subord"], 3) or _match(w, k, t["seq"], 3)
                or _match(w, k, t["optional"], 4) or _match(w, k, t["priority"], 4) or _match(w, k, t["motion"], 4)
                or w[k] in V.INSTRUMENTS or w[k] in V.FILLER_WORDS):
            break
        nxt = self.np(w, k, n)
        if nxt is None or nxt.cls is None:
            break
        if not nxt.known and first_det and w[k] not in DETS:
            break
        if nxt.end < n and w[nxt.end] in NOUNISH_NEXT:
            break
        objs.append(nxt)
        j = nxt.end
    return objs, j


def _task(self: TolerantReader, kind, w, vstart, i, n, s, g):
    if kind == K.deliver:
        return self.deliver(w, vstart, i, n, s, g)
    if kind == K.pickup:
        return self.pickup(w, vstart, i, n, s, g)
    if kind == K.collect_water:
        j = i
        if j < n and w[j] in {"at", "from", "in", "up", "out"}:
            np = self.np(w, j + 1, n)
            j = np.end if np is not None else j + 1
        return self._make(kind, [NP(cls="water")], s, g, vstart), j
    while i < n and w[i] in {"up", "out", "off", "down", "around", "round"}:
        i += 1
    if i < n and w[i] == "for" and kind in (K.scan, K.inspect, K.patrol):  # "scan for survivors in the underpass"
        i += 1
        kind = K.scan
    objs, j = self._objects(w, i, n)
    objs = [self._owner(o) for o in objs]
    if not objs:
        return [], max(j, i)
    ids = self._make(kind, objs, s, g, vstart)
    if kind == K.suppress and "water" in w[i:j] and not any(x.kind == K.collect_water for x in self.tasks):
        ids = self._make(K.collect_water, [NP(cls="water")], s, g, vstart) + ids
    return ids, j


def _owner(self: TolerantReader, np: NP) -> NP:
    return np


def _noun_task(self: TolerantReader, kind, w, i, n, s, g, start):
    nxt = w[i + 1] if i + 1 < n else None
    a = i
    while a > 0 and w[a - 1] not in STOP and w[a - 1] not in {"and", "then"} and w[a - 1] not in V.INSTRUMENTS:
        a -= 1
    before = self.np(w, a, i, post=False) if a < i and not any(x in V.TASK_NOUNS for x in w[a:i]) else None
    if nxt in {"of", "over", "along", "on", "across", "around", "for"} or (nxt == "," and before is None):
        objs, j = self._objects(w, i + 2, n)
        if kind == K.scan and nxt == "," and objs:  # "Thermal search, rail yard, one suspect"
            k = j
            while k + 1 < n and w[k] == ",":
                more = self.np(w, k + 1, n)
                if more is None:
                    break
                if more.cls == "person":
                    place = objs[0]
                    objs = [NP(cls="person", count=more.count, qualifiers=[f"in:{place.raw or place.cls}"])]
                k = max(more.end, k + 1)
            j = k
        if objs:
            return self._make(kind, objs, s, g, start), j
        return [], i + 1
    if before is not None and before.cls and (nxt is None or nxt in STOP):
        return self._make(kind, [before], s, g, start), i + 1
    return [], i + 1


def _first(w, words, lo, hi):
    for k in range(lo, hi):
        if w[k] in words:
            return k
    return None


def _deliver(self: TolerantReader, w, vstart, i, n, s, g):
    while i < n and w[i] in {"off", "down", "up", "back", "over"}:
        i += 1
    ce = self._clause_end(w, i, n)
    d = _first(w, {"to", "onto", "into", "towards", "toward"}, i, ce)
    f = _first(w, {"from"}, i, d if d is not None else ce)
    comma = _first(w, {","}, i, d if d is not None else ce)
    with_ = _first(w, {"with", "at", "on", "onto", "beside", "near"}, i, ce) if d is None else None
    limit = min(x for x in (f, d, comma, with_, ce) if x is not None)
    item = self.np(w, i, limit, post=False) if i < limit else None
    dest = None
    if item is not None and (item.cls == "person" or item.pronoun in V.PRONOUNS_PERSON) and item.end < limit:
        second = self.np(w, item.end, limit)
        if second is not None:
            dest, item = item, second
    source = None
    if f is not None:
        source = self.np(w, f + 1, d if d is not None and d > f else ce)
    elif comma is not None and d is not None and comma < d:
        source = self.np(w, comma + 1, d)
    if dest is None and d is not None:
        dest = self.np(w, d + 1, ce)
        if dest is not None and dest.cls in {"base", "home", None}:
            dest = None
    elif dest is None and with_ is not None:
        dest = self.np(w, with_ + 1, ce)
    if dest is None or dest.cls is None:
        return [], ce
    dest = NP(cls=dest.cls, count=dest.count, qualifiers=dest.qualifiers) if dest.pronoun else dest
    ids: list[int] = []
    pickup = None
    if source is not None and source.cls:
        pickup = self._make(K.pickup, [NP(cls="box", count=item.count if item else None)], s, g, vstart)[0]
        ids.append(pickup)
    else:
        paired = {x.pair for x in self.tasks if x.pair is not None}
        free = [k for k, x in enumerate(self.tasks) if x.kind == K.pickup and k not in paired]
        pickup = free[-1] if free else None
    ids += self._make(K.deliver, [dest], s, g, vstart)
    self.tasks[ids[-1]].pair = pickup
    return ids, ce


def _pickup(self: TolerantReader, w, vstart, i, n, s, g):
    while i < n and w[i] in {"up", "off"}:
        i += 1
    ce = self._clause_end(w, i, n)
    d = _first(w, {"to", "onto", "into"}, i, ce)
    f = _first(w, {"from", "at"}, i, d if d is not None else ce)
    comma = _first(w, {","}, i, d if d is not None else ce)
    limit = min(x for x in (f, d, comma, ce) if x is not None)
    item = self.np(w, i, limit) if i < limit else None
    if item is None or item.cls is None:
        return [], ce
    if item.cls == "water":
        return self._make(K.collect_water, [NP(cls="water")], s, g, vstart), ce
    ids = self._make(K.pickup, [NP(cls="box", count=item.count)], s, g, vstart)
    if d is not None:
        dest = self.np(w, d + 1, ce)
        if dest is not None and dest.cls:
            ids += self._make(K.deliver, [dest], s, g, vstart)
            self.tasks[ids[-1]].pair = ids[0]
    return ids, ce


def _targets(self: TolerantReader, pos, made, what, prev):
    if not made:
        if what == "priority" and not prev:
            self.carried_priority.append(pos)  # "Urgent: a cyclist has crashed. Find him ...": the next tasks
        return [] if what == "optional" else list(prev)
    starts = sorted({self.tasks[k].start for k in made})
    if what == "optional":
        later = [x for x in starts if x > pos]
        chosen = later[0] if later else starts[-1]
    else:
        before = [x for x in starts if x <= pos]
        chosen = before[-1] if before else starts[0]
    return [k for k in made if self.tasks[k].start == chosen]


def _instruments(self: TolerantReader, w, made, prev):
    p = 0
    while p < len(w):
        x = w[p]
        key = x if x in V.INSTRUMENTS else (x[:-1] if x.endswith("s") and x[:-1] in V.INSTRUMENTS else None)
        if key is None or (key == "camera" and p and w[p - 1] in {"thermal", "multispectral"}):
            p += 1
            continue
        cap = V.INSTRUMENTS[key]
        for k in self._targets(p, made, "instrument", prev):
            task = self.tasks[k]
            if task.kind in V.SENSING_KINDS:
                task.caps = (task.caps or set()) | {cap}
        p += 1
        while p < len(w) and (w[p] in V.INSTRUMENTS or w[p] in {"cameras", "camera", "lens", "sensor", "sensors",
                                                                 "payload", "scanner", "imaging"}):
            p += 1


def _spec(self: TolerantReader) -> MissionSpec:
    tasks = self.tasks
    # one task per kind and class: later mentions merge into the first
    first: dict[tuple, int] = {}
    alias: dict[int, int] = {}
    for k, task in enumerate(tasks):
        key = (task.kind, task.np.cls)
        if key in first:
            keep = tasks[first[key]]
            alias[k] = first[key]
            keep.after |= task.after
            keep.ref_after |= task.ref_after
            keep.priority = max(keep.priority, task.priority)
            keep.required = keep.required and task.required
            keep.standoff = keep.standoff if keep.standoff is not None else task.standoff
            keep.caps = keep.caps or task.caps
            keep.pair = keep.pair if keep.pair is not None else task.pair
            if keep.np.count is None:
                keep.np.count = task.np.count
        else:
            first[key] = k
    live = [k for k in range(len(tasks)) if k not in alias]
    for k in live:
        task = tasks[k]
        task.after = {alias.get(a, a) for a in task.after} - {k}
        if task.pair is not None:
            task.pair = alias.get(task.pair, task.pair)
    paired = {tasks[k].pair for k in live if tasks[k].pair is not None}
    for k in live:
        task = tasks[k]
        if task.kind == K.suppress and task.pair is None:
            water = [j for j in live if tasks[j].kind == K.collect_water and j not in paired]
            if water:
                task.pair = water[0]
                paired.add(water[0])
    for k in live:
        task = tasks[k]
        if task.pair is not None:
            task.after.discard(task.pair)
            tasks[task.pair].after.discard(k)
    for k in live:  # what follows one half of a pair follows both
        task = tasks[k]
        for a in list(task.after):
            if tasks[a].pair is not None and tasks[a].pair != k:
                task.after.add(tasks[a].pair)
    for k in live:
        task = tasks[k]
        task.after |= {alias.get(a, a) for a in task.ref_after} - {k}
        if task.pair is not None:
            task.after.discard(task.pair)
    ids: dict[int, str] = {}
    used: set[str] = set(self.existing_ids)
    for k in live:
        task = tasks[k]
        base = re.sub(r"[^A-Za-z0-9_.\-]+", "_", f"{task.kind.value}_{task.np.cls}")[:80]
        name, c = base, 1
        while name in used:
            c += 1
            name = f"{base}_{c}"
        used.add(name)
        ids[k] = name
    out = []
    for k in live:
        task = tasks[k]
        caps = set(DEFAULT_CAPS[task.kind])
        if task.kind == K.visit and task.np.cls == "person":
            caps = {"camera", "indicator"}
        if task.kind == K.scan and task.np.cls == "person":
            caps = {"camera"}
        if task.kind == K.inspect and task.np.cls == "debris":
            caps = {"scanner"}
        if task.caps:
            caps = set(task.caps) | ({"indicator"} if task.kind == K.visit and task.np.cls == "person" else set())
        out.append(TaskSpec(
            id=ids[k], kind=task.kind, target_class=task.np.cls, qualifiers=list(task.np.qualifiers),
            count=task.np.count, capabilities=sorted(caps), priority=task.priority, required=task.required,
            after=sorted(ids[a] for a in task.after if a in ids), pair_with=ids.get(task.pair) if task.pair is not None
            else None, standoff_m=task.standoff,
        ))
    return MissionSpec(tasks=out, avoid=list(dict.fromkeys(self.avoid)), return_home=self.home)


for _name, _fn in {"_skip_clause": _skip_clause, "_clause_end": _clause_end, "avoid_clause": _avoid_clause,
                   "references": _references, "_place": _place, "make": _make, "_make": _make, "_objects": _objects,
                   "task": _task, "_owner": _owner, "noun_task": _noun_task, "deliver": _deliver, "pickup": _pickup,
                   "_targets": _targets, "_instruments": _instruments, "spec": _spec}.items():
    setattr(TolerantReader, _name, _fn)


def read(text: str, *, existing_ids=()) -> Reading:
    """Tolerant reading of one instruction; raises :class:`GroundingError` only when no task can be identified."""
    return TolerantReader(text, existing_ids).run()
