"""The embedded mission interpreter: deterministic rules over the lexicon, no model, no network.

Text -> tokens (typos corrected against the vocabulary) -> UAV phrases -> sentences ->
units (one verb each, with its body) -> mission-spec items with capabilities, counts,
qualifiers, priorities, and precedence / same-UAV pairs from the connectors between units.
Every token must be accounted for; what is left raises :class:`GroundingError` quoting it.
"""

from __future__ import annotations

import difflib
import re
from collections.abc import Collection, Mapping, Sequence
from dataclasses import dataclass, field
from functools import lru_cache

from app.domain.mission import MissionSpec, TaskSpec
from app.domain.tasks import TaskKind
from app.errors import GroundingError
from app.mission import lexicon as lx
from app.mission.capabilities import infer_capabilities
from app.mission.phrases import (
    IRREGULAR_PLURALS, MEASURE_WORDS, NounPhrase, UAVPhrase, Unparsed, find_standoff, find_uav_phrases, match_phrase, parse_np, singular,
)
from app.perception.ontology import CLASS_PLANNING, SYNONYMS, normalise_label

_NUM = r"-?\d+(?:\.\d+)?"
POSITION_RE = re.compile(
    rf"(?:\b(?:position|point|coordinates?|location|waypoint)\s*)?\(\s*(?P<x1>{_NUM})\s*(?:m\s*)?,\s*(?P<y1>{_NUM})"
    rf"\s*(?:m\s*)?\)|\b(?:position|point|coordinates?|waypoint)\s+(?P<x2>{_NUM})\s*(?:m\s*)?,\s*(?P<y2>{_NUM})(?:\s*m\b)?"
    r"|(?P<word>[A-Za-z][A-Za-z0-9_']*|\d+(?:\.\d+)?|[,;.!?:()])",
    re.IGNORECASE,
)
POSITION_TOKEN = "\x00pos"
SENTENCE_END = frozenset({".", ";", "!", "?"})
POSITION_WORDS = frozenset({"the", "a", "position", "point", "location", "at", "to", "map", "coordinates"})
UAV_TOKEN = "\x00uav"
#: the kinds whose leaves open a same-UAV pair, and the kind they pair with
PAIRS = {TaskKind.suppress: TaskKind.collect_water, TaskKind.deliver: TaskKind.pickup}
MODIFIER_CAPABILITIES = {"thermal": "thermal_camera", "infrared": "thermal_camera", "lidar": "scanner"}
EXTRA_VOCABULARY = (
    "is are be been being it them their with to from of for up off out into onto what medical supplies aid kit "
    "food number plate plates imagery rescue emergency first every all each the and then before after water "
    "drone drones uav uavs home base"
)


@dataclass
class Tok:
    word: str
    orig: str
    uav: UAVPhrase | None = None
    position: tuple[float, float] | None = None


@dataclass
class Unit:
    """One verb of the instruction and the words it governs."""

    type: str  # task | avoid | return | no_return
    kind: TaskKind | None
    start: int
    end: int
    item: list[str] = field(default_factory=list)  # nominal modifiers: "number plate" imagery
    body: list[Tok] = field(default_factory=list)
    relation: str = lx.AND  # to the previous unit
    uav: list[UAVPhrase] = field(default_factory=list)


@dataclass
class Draft:
    kind: TaskKind
    np: NounPhrase | None
    unit: int
    item: str | None = None
    source_np: NounPhrase | None = None  # where a delivered item is picked up from
    capabilities: set[str] = field(default_factory=set)
    uavs: list[str] = field(default_factory=list)
    priority: int = 0
    required: bool = True
    standoff_m: float | None = None
    after: set[int] = field(default_factory=set)
    pair_with: int | None = None
    text: str = ""
    id: str = ""


# ---------------------------------------------------------------- vocabulary, tokens


def _inflections(verb: str) -> dict[str, str]:
    """form -> word for a base verb ('scan' -> scans, scanning, scanned)."""
    forms = {"base": verb}
    double = len(verb) <= 4 and re.search(r"[^aeiou][aeiou][bcdfgklmnprstvz]$", verb) is not None
    stem = verb + verb[-1] if double else verb
    if verb.endswith("e") and not verb.endswith("ee"):
        forms["ing"], forms["ed"] = verb[:-1] + "ing", verb + "d"
    elif verb.endswith("y") and verb[-2:-1] not in "aeiou":
        forms["ing"], forms["ed"] = verb + "ing", verb[:-1] + "ied"
    else:
        forms["ing"], forms["ed"] = stem + "ing", stem + "ed"
    if verb.endswith(("s", "sh", "ch", "x", "z")):
        forms["s"] = verb + "es"
    elif verb.endswith("y") and verb[-2:-1] not in "aeiou":
        forms["s"] = verb[:-1] + "ies"
    else:
        forms["s"] = verb + "s"
    return forms


@lru_cache(maxsize=1)
def verb_forms() -> dict[tuple[str, ...], tuple[TaskKind, str]]:
    table: dict[tuple[str, ...], tuple[TaskKind, str]] = {}
    for phrase, kind in lx.VERBS.items():
        head, *rest = phrase.split()
        variants = [(w, f) for f, w in _inflections(head).items()]
        variants += [(w, "ed") for w in lx.IRREGULAR.get(head, ())]
        if head == "patrol":
            variants += [("patrolling", "ing"), ("patrolled", "ed")]
        for word, form in variants:
            table.setdefault((word, *rest), (kind, form))
    return table


@lru_cache(maxsize=1)
def _base_vocabulary() -> frozenset[str]:
    words: set[str] = set(EXTRA_VOCABULARY.split())
    phrases = [*lx.VERBS, *lx.NOMINALS, *lx.LIGHT_VERBS, *lx.CAPABILITY_WORDS, *lx.UAV_NOUNS, *lx.MAP_ADJECTIVES,
               *lx.QUALIFIER_WORDS, *lx.DETERMINERS, *lx.NUMBER_WORDS, *lx.PRONOUNS, *lx.MASS_NOUNS, *lx.MANNER,
               *lx.STANDOFF_WORDS, *lx.LENGTH_UNITS, *MEASURE_WORDS, *lx.UAV_PHRASE_NEUTRAL, *lx.UAV_PHRASE_LEAD,
               *lx.ORDERED_ADJECTIVES, *lx.POLITE_MODALS]
    for group in (lx.CONNECTORS, lx.FILLERS, lx.POLITE_SUBJECTS, lx.SPATIAL, lx.PRIORITY, lx.OPTIONAL, lx.IN_ORDER, lx.AVOID_VERBS,
                  lx.RETURN_PHRASES, lx.NO_RETURN_PHRASES, verb_forms()):
        phrases.extend(" ".join(p) for p in group)
    for name in [*CLASS_PLANNING, *SYNONYMS]:
        phrases.append(name.replace("_", " "))
        phrases.append(name.replace("_", " ") + "s")
    for phrase in phrases:
        words.update(re.findall(r"[a-z']+", phrase.lower()))
    return frozenset(words)


@lru_cache(maxsize=4096)
def _correct(word: str, extra: frozenset[str]) -> str:
    """The vocabulary word a misspelt word most likely meant; the word itself when none is close."""
    vocabulary = _base_vocabulary() | extra
    if len(word) < 4 or not word.isalpha() or word in vocabulary:
        return word
    candidates = [w for w in vocabulary if abs(len(w) - len(word)) <= 2 and w[:1] == word[:1]]
    close = difflib.get_close_matches(word, candidates, n=1, cutoff=0.8)
    return close[0] if close else word


def tokenize(text: str, extra_vocabulary: frozenset[str] = frozenset()) -> list[Tok]:
    """Words (typos corrected), punctuation, and explicit map points '(146, 106)' as one token each."""
    toks = []
    for m in POSITION_RE.finditer(text):
        if m.group("word") is None:
            x, y = (m.group("x1"), m.group("y1")) if m.group("x1") else (m.group("x2"), m.group("y2"))
            toks.append(Tok(POSITION_TOKEN, m.group(0).strip(), position=(float(x), float(y))))
            continue
        orig = m.group("word")
        word = orig.lower().replace("\u2019", "'")
        if word in {"(", ")"}:
            word = ","
        toks.append(Tok(_correct(word, extra_vocabulary), orig))
    return toks


# ---------------------------------------------------------------- the interpreter


class RulesInterpreter:
    """Deterministic mission-language interpreter (the embedded default of the interpreter stage)."""

    def __init__(
        self,
        *,
        capability_table: Mapping[tuple[str, str], Sequence[str]] | None = None,
        default_standoff_m: float = 2.0,
    ) -> None:
        self.capability_table = dict(capability_table or {})
        self.default_standoff_m = default_standoff_m

    def interpret(
        self, text: str, *, scene_classes: Collection[str] | None = None, existing_ids: Sequence[str] = ()
    ) -> MissionSpec:
        """Mission spec of an instruction; raises :class:`GroundingError` quoting any part it cannot parse."""
        return _Parse(self, text, scene_classes, existing_ids).run()


class _Parse:
    def __init__(self, owner: RulesInterpreter, text: str, scene_classes, existing_ids) -> None:
        self.owner, self.text = owner, text
        raw = {re.sub(r"[\s\-]+", "_", c.strip().lower()) for c in (scene_classes or ())}
        self.scene_raw = raw
        self.scene = {normalise_label(c) for c in raw} if scene_classes is not None else None
        self.extra_vocab = frozenset(w for c in raw for w in c.split("_") if w.isalpha())
        self.existing_ids = set(existing_ids)
        self.drafts: list[Draft] = []
        self.avoid: list[str] = []
        self.return_home = True

    # -- helpers
    def known(self, phrase: str) -> str | None:
        key = phrase.replace("_", " ")
        cls = normalise_label(key)
        if self.scene is not None and key.replace(" ", "_") in self.scene_raw:
            return cls
        # exact names only: "reachable storage rack" must leave "reachable" to the qualifiers
        for form in (key, key[:-1] if key.endswith("s") else None, key[:-2] if key.endswith("es") else None):
            if form and (form.replace(" ", "_") in CLASS_PLANNING or form in SYNONYMS):
                return cls
        if " " not in key and self.scene is not None and cls in self.scene:
            return cls
        return None

    def fail(self, toks: Sequence[Tok], why: str = "") -> GroundingError:
        quote = " ".join(t.orig for t in toks).replace(" ,", ",")
        reason = f" ({why})" if why else ""
        return GroundingError(f"could not understand {quote!r}{reason} in {self.text.strip()!r}", where="instruction")

    def np(self, toks: Sequence[Tok]) -> NounPhrase:
        points = [t for t in toks if t.word == POSITION_TOKEN]
        if points:
            rest = [t for t in toks if t.word != POSITION_TOKEN and t.word not in POSITION_WORDS]
            if rest or len(points) > 1:
                raise self.fail(toks, "one map point [m], as '(x, y)'")
            return NounPhrase(cls=None, raw="position", position=points[0].position)
        try:
            return parse_np([t.word for t in toks], self.known)
        except Unparsed as exc:
            bad = toks[exc.start : max(exc.end, exc.start + 1)] or toks
            raise self.fail(bad, exc.why) from None

    # -- pipeline
    def run(self) -> MissionSpec:
        toks = tokenize(self.text, self.extra_vocab)
        toks = self._fold_uav_phrases(toks)
        toks = self._drop_fillers(toks)
        sentences: list[list[Tok]] = [[]]
        for t in toks:
            if t.word in SENTENCE_END:
                sentences.append([])
            else:
                sentences[-1].append(t)
        entries: list[tuple[str, list[int], bool]] = []  # (relation to previous, draft indices, sentence start)
        for sentence in sentences:
            if sentence:
                entries.extend(self._sentence(sentence))
        if not self.drafts and self.text.strip():
            if not self.avoid and self.return_home is True and not entries:
                raise self.fail(toks or [Tok(self.text, self.text)], "no task in it")
        self._relations(entries)
        self._pairs()
        self._order_around_pairs()
        return self._spec()

    def _fold_uav_phrases(self, toks: list[Tok]) -> list[Tok]:
        spans = find_uav_phrases([t.word for t in toks], [t.orig for t in toks])
        out, i = [], 0
        for start, end, phrase in spans:
            out.extend(toks[i:start])
            out.append(Tok(UAV_TOKEN, phrase.text, phrase))
            i = end
        out.extend(toks[i:])
        return out

    def _drop_fillers(self, toks: list[Tok]) -> list[Tok]:
        words = [t.word for t in toks]
        out, i = [], 0
        while i < len(toks):
            n = match_phrase(words, i, set(lx.FILLERS), 8)
            if not n and words[i] in lx.POLITE_MODALS and (not out or out[-1].word in SENTENCE_END | {",", ":"}):
                # a clause opening with a modal is a polite request: "Could the team please inspect ..."
                i += 1
                i += match_phrase(words, i, set(lx.POLITE_SUBJECTS), 5)
                continue
            if n and not (words[i] == "first" and i + 1 < len(words) and words[i + 1] in {",", "then"}):
                i += n
            else:
                out.append(toks[i])
                i += 1
        return out

    # -- one sentence
    def _sentence(self, toks: list[Tok]) -> list[tuple[str, list[int], bool]]:
        heading_priority = 0
        if any(t.word == ":" for t in toks):
            cut = next(k for k, t in enumerate(toks) if t.word == ":")
            head = [t.word for t in toks[:cut]]
            if not any(self._match_unit(head, k) for k in range(len(head))):
                levels = [v for k in range(len(head)) for n in (1, 2, 3)
                          if (v := lx.PRIORITY.get(tuple(head[k : k + n]))) is not None]
                if not levels and head not in (["mission"], ["task"], ["tasks"], ["objective"], ["goal"], []):
                    raise self.fail(toks[:cut], "a heading that is not a priority")
                heading_priority = max(levels, default=0)  # "SOS at the east gate: ..." -> the place is a label
                toks = toks[cut + 1 :]
            toks = [Tok(",", t.orig) if t.word == ":" else t for t in toks]
        first_draft = len(self.drafts)
        entries = self._units(toks)
        for d in self.drafts[first_draft:]:
            d.priority = max(d.priority, heading_priority)
        return entries

    def _units(self, toks: list[Tok]) -> list[tuple[str, list[int], bool]]:
        words = [t.word for t in toks]
        units: list[Unit] = []
        i = 0
        while i < len(toks):
            unit = self._match_unit(words, i)
            if unit:
                units.append(unit)
                i = unit.end
            else:
                i += 1
        if not units:
            raise self.fail(toks, "no task verb")
        lead = toks[: units[0].start]
        self._carry = []
        lead_relation, lead_uavs = self._connector(lead, leading=True)
        units[0].uav.extend(lead_uavs)
        units[0].body = list(self._carry)
        for k, unit in enumerate(units):
            body = toks[unit.end : units[k + 1].start if k + 1 < len(units) else len(toks)]
            body, relation, subject, carry = self._strip_trailing(body)
            unit.body = [*unit.body, *body]
            if k + 1 < len(units):
                units[k + 1].relation = relation
                units[k + 1].uav.extend(subject)
                units[k + 1].body = carry
            elif subject:
                raise self.fail([t for t in toks if t.word == UAV_TOKEN][-1:], "no task for these UAVs")
        # "After collecting water, suppress ..." / "Before suppressing ..., collect water"
        opening = tuple(t.word for t in lead if t.word != ",")
        if len(units) > 1 and units[1].relation == lx.AND:
            if opening[:1] in {("after",), ("once",), ("when",), ("having",)}:
                units[1].relation = lx.SEQ
            elif opening[:1] == ("before",):
                units[1].relation = lx.REV
        if opening[:1] in {("after",), ("once",), ("when",), ("having",), ("before",)}:
            lead_relation = lx.AND
        ordered = False
        entries: list[tuple[str, list[int], bool]] = []
        for k, unit in enumerate(units):
            made, in_order = self._unit(unit)
            ordered |= in_order
            relation = lead_relation if k == 0 else unit.relation
            for m, (rel, ids) in enumerate(made):
                entries.append((relation if m == 0 else rel, ids, k == 0 and m == 0))
        if ordered:
            entries = [(lx.SEQ if k else rel, ids, start) for k, (rel, ids, start) in enumerate(entries)]
        return entries

    def _match_unit(self, words: list[str], i: int) -> Unit | None:
        prev = words[i - 1] if i else None
        nounish = prev in lx.DETERMINERS or prev in lx.NUMBER_WORDS or (prev or "").isdigit() or (
            prev in lx.QUALIFIER_WORDS or prev in lx.MAP_ADJECTIVES
        )
        for phrases, kind in ((lx.NO_RETURN_PHRASES, "no_return"), (lx.AVOID_VERBS, "avoid"),
                              (lx.RETURN_PHRASES, "return")):
            n = match_phrase(words, i, set(phrases), 8)
            if n and not nounish:
                return Unit(kind, None, i, i + n)
        # light verb + modifiers + nominal: "acquire number-plate imagery", "perform an ordered payload transfer"
        n_light = match_phrase(words, i, {tuple(v.split()) for v in lx.LIGHT_VERBS}, 2)
        elliptic = prev in (None, ",", "and", "then", "also", "plus") and words[i] not in lx.DETERMINERS
        if (n_light or elliptic) and not nounish:
            first = i + n_light
            for k in range(first, min(first + lx.NOMINAL_MODIFIERS_MAX + 1, len(words))):
                w = words[k]
                if w in lx.NOMINALS:
                    nxt = words[k + 1] if k + 1 < len(words) else None
                    if (n_light and nxt in (None, ",", "of", "for", "on", "over", "at", "to", "from", "in", "and",
                                            "with", "across", "along", UAV_TOKEN))or nxt in ("of", "for"):
                        mods = [m for m in words[first:k] if m not in lx.DETERMINERS]
                        if n_light or mods:
                            return Unit("task", lx.NOMINALS[w], i, k + 1, item=mods)
                if w in {",", "and", UAV_TOKEN} or (k > first and (w in lx.CONNECTOR_WORDS)):
                    break
                if k > first and match_phrase(words, k, verb_forms(), 5):
                    break
        forms = verb_forms()
        n = match_phrase(words, i, forms, 5)
        relative = prev in ("can", "could") and i >= 2 and words[i - 2] in ("you", "we", "they")  # "racks you can reach"
        if n and not nounish and not relative:
            kind, form = forms[tuple(words[i : i + n])]
            allowed = (
                form in ("base", "ing")
                or (form == "s" and prev in (UAV_TOKEN, "it", "one", "each", "who", "that"))
                or (form == "ed" and prev in ("be", "been", "is", "are", "being", "get", "gets", "were", "was"))
            )
            if allowed:
                return Unit("task", kind, i, i + n)
        return None

    def _connector(self, toks: Sequence[Tok], *, leading: bool) -> tuple[str, list[UAVPhrase]]:
        """Relation named by the words between two units, and any UAV subject among them."""
        words = [t.word for t in toks]
        relation, uavs, i = lx.AND, [], 0
        while i < len(words):
            if words[i] == UAV_TOKEN:
                uavs.append(toks[i].uav)
                i += 1
                continue
            n = match_phrase(words, i, lx.CONNECTORS, 4)
            if n:
                rel = lx.CONNECTORS[tuple(words[i : i + n])]
                relation = rel if rel != lx.AND else relation
                i += n
            elif words[i] in {"to", "be", "is", "are", "who"} or words[i] in lx.MANNER:
                i += 1
            elif n := (match_phrase(words, i, lx.PRIORITY, 6) or match_phrase(words, i, lx.OPTIONAL, 6)):
                self._carry.extend(toks[i : i + n])  # "Urgently visit ...": the next unit's modifier
                i += n
            else:
                raise self.fail(toks[i:], "not a task")
        return relation, uavs

    def _strip_trailing(self, body: list[Tok]) -> tuple[list[Tok], str, list[UAVPhrase], list[Tok]]:
        """Split a unit's body from what follows it: the connector, a subject UAV phrase, and modifiers
        of the next unit ('..., and if possible take pictures of ...')."""
        relation, subject = lx.AND, []
        end, pending, carry = len(body), 0, []
        while end > 0:
            w = body[end - 1].word
            if w == UAV_TOKEN and body[end - 1].uav.subject:
                subject.insert(0, body[end - 1].uav)
                end -= 1
                continue
            if w in {"to", "be", "is", "are"} and end < len(body):
                end -= 1
                continue
            for n in range(min(6, end), 0, -1):
                phrase = tuple(t.word for t in body[end - n : end])
                if phrase in lx.CONNECTORS and phrase != ("first",):
                    rel = lx.CONNECTORS[phrase]
                    relation = rel if relation == lx.AND else relation
                    carry = body[end : end + pending] + carry
                    end, pending = end - n, 0
                    break
                if phrase in lx.OPTIONAL or (phrase in lx.PRIORITY and phrase != ("first",)):
                    end -= n
                    pending += n
                    break
            else:
                break
        end += pending  # modifiers not introduced by a connector stay with this unit
        return body[:end], relation, subject, carry

    # -- one unit -> drafts
    def _unit(self, unit: Unit) -> tuple[list[tuple[str, list[int]]], bool]:
        # separable particles: "drop it off", "pick them up", "put it out"
        body = [t for k, t in enumerate(unit.body)
                if not (t.word in {"off", "up", "out"} and k and unit.body[k - 1].word in lx.PRONOUNS)]
        used = [False] * len(body)
        words = [t.word for t in body]
        priority, required, standoff, in_order = 0, True, None, False
        caps: set[str] = set()
        uavs: list[str] = []
        for phrase in unit.uav:
            caps.update(phrase.capabilities)
            uavs.extend(phrase.uavs)
        for k, t in enumerate(body):
            if t.word == UAV_TOKEN:
                caps.update(t.uav.capabilities)
                uavs.extend(t.uav.uavs)
                used[k] = True
        found = find_standoff(words, self.owner.default_standoff_m)
        if found:
            a, b, standoff = found
            used[a:b] = [True] * (b - a)
        k = 0
        while k < len(words):
            if used[k]:
                k += 1
                continue
            for table in (lx.PRIORITY, lx.OPTIONAL):
                n = match_phrase(words, k, table, 6)
                if n and not any(used[k : k + n]):
                    value = table[tuple(words[k : k + n])]
                    if table is lx.PRIORITY:
                        priority = max(priority, value)
                    else:
                        required = value
                    used[k : k + n] = [True] * n
                    break
            else:
                n = match_phrase(words, k, set(lx.IN_ORDER), 6)
                if n:
                    in_order = True
                    used[k : k + n] = [True] * n
                elif words[k] in lx.MANNER or words[k] in lx.ORDERED_ADJECTIVES:
                    used[k] = True
            k += 1
        rest = [t for t, u in zip(body, used) if not u]
        base = dict(priority=priority, required=required, standoff_m=standoff)

        if unit.type == "return":
            if rest:
                raise self.fail(rest, "after 'return home'")
            return [], in_order
        if unit.type == "no_return":
            self.return_home = False
            if rest and [t.word for t in rest] not in (["home"], ["to", "base"]):
                raise self.fail(rest)
            return [], in_order
        segments = self._segments(rest)
        if unit.type == "avoid":
            for _, seg in segments:
                np = self.np(seg)
                if np.cls is None:
                    raise self.fail(seg, "nothing to avoid")
                self.avoid.append(np.cls)
            return [], in_order

        assert unit.kind is not None
        item = " ".join(w for w in unit.item if w not in lx.ORDERED_ADJECTIVES) or None
        caps |= {MODIFIER_CAPABILITIES[w] for w in unit.item if w in MODIFIER_CAPABILITIES}
        text = " ".join(t.orig for t in body)
        made: list[tuple[str, list[int]]] = []

        def add(kind: TaskKind, np: NounPhrase | None, relation: str, **extra) -> int:
            draft = Draft(kind=kind, np=np, unit=id(unit), capabilities=set(caps), uavs=list(uavs), text=text,
                          item=extra.pop("item", item), **base, **extra)
            self.drafts.append(draft)
            made.append((relation, [len(self.drafts) - 1]))
            return len(self.drafts) - 1

        if unit.kind == TaskKind.collect_water:
            if not segments:
                add(unit.kind, NounPhrase(cls="water", raw="water"), lx.AND)
            for relation, seg in segments:
                if seg and seg[0].word in {"from", "at", "in", "out"}:
                    seg = seg[2:] if seg[0].word == "out" else seg[1:]
                add(unit.kind, self.np(seg), relation)
            return made, in_order
        if not segments:
            raise self.fail(unit.body or [Tok(unit.kind.value, " ".join(unit.item) or unit.kind.value)],
                            f"{unit.kind.value} what?")
        if unit.kind == TaskKind.deliver:
            self._deliveries(segments, add)
            return made, in_order
        for relation, seg in segments:
            if seg and seg[0].word in lx.OBJECT_PREPS and len(seg) > 1:
                seg = seg[1:]
            np = self.np(seg)
            if np.pronoun:
                earlier = [d.np for d in self.drafts if d.np is not None and d.np.cls]
                if not earlier:
                    raise self.fail(seg, "refers to nothing before it")
                np = earlier[-1]
            add(unit.kind, np, relation)
        return made, in_order

    def _segments(self, toks: list[Tok]) -> list[tuple[str, list[Tok]]]:
        """Split a body into object phrases at connectors ('the crop field and vegetation')."""
        segments: list[tuple[str, list[Tok]]] = []
        words = [t.word for t in toks]
        relation, current, i = lx.AND, [], 0
        while i < len(toks):
            n = match_phrase(words, i, lx.CONNECTORS, 4)
            if n and words[i : i + n] != ["first"] and current:
                segments.append((relation, current))
                rel = lx.CONNECTORS[tuple(words[i : i + n])]
                relation, current = rel, []
                i += n
                continue
            if n and not current:
                rel = lx.CONNECTORS[tuple(words[i : i + n])]
                relation = rel if rel != lx.AND else relation
                i += n
                continue
            current.append(toks[i])
            i += 1
        if current:
            segments.append((relation, current))
        return segments

    def _deliveries(self, segments, add) -> None:
        """deliver/bring/transfer X [from Z] to Y: the target is Y; X is the item (picked up first if on the map)."""
        item_np: NounPhrase | None = None
        source: NounPhrase | None = None
        last_item_text: str | None = None
        for relation, seg in segments:
            words = [t.word for t in seg]
            cut = next((k for k, w in enumerate(words) if w in lx.DESTINATION_PREPS), None)
            if cut is None and "with" in words:  # supply the people with medical supplies
                w = words.index("with")
                dest_toks, item_toks = seg[:w], seg[w + 1 :]
            elif cut is None and "at" in words and item_np is None:
                w = words.index("at")
                item_toks, dest_toks = seg[:w], seg[w + 1 :]
            elif cut is None:
                item_toks, dest_toks = [], seg
            else:
                item_toks, dest_toks = seg[:cut], seg[cut + 1 :]
            item_words = [t.word for t in item_toks]
            if "from" in item_words:
                f = item_words.index("from")
                source = self.np(item_toks[f + 1 :])
                item_toks = item_toks[:f]
            if item_toks:
                item_np = self.np(item_toks)
                last_item_text = " ".join(t.word for t in item_toks if t.word not in lx.DETERMINERS)
            if not dest_toks:
                raise self.fail(seg, "deliver where? say 'to ...'")
            dest = self.np(dest_toks)
            item = None if item_np is None or item_np.pronoun else (item_np.raw.replace("_", " ") if item_np.known
                                                                      else last_item_text)
            add(TaskKind.deliver, dest, relation, item=item, source_np=source if item_np is None or item_np.pronoun
                else None)
            draft = self.drafts[-1]
            draft.source_np = source
            draft.np_item = item_np  # type: ignore[attr-defined]

    # -- relations
    def _relations(self, entries: list[tuple[str, list[int], bool]]) -> None:
        """Precedence from connectors: 'then'/'before' start a group after the current one, 'after'
        one before it; 'and' joins the current group and inherits its constraints."""
        groups: list[dict[str, list[int]]] = []  # members, preds (ids before), succs (ids after)
        previous_ids: list[int] = []
        for relation, ids, _sentence_start in entries:
            if len(ids) == 1 and len(previous_ids) == 1:
                a, b = self.drafts[previous_ids[0]].kind, self.drafts[ids[0]].kind
                if PAIRS.get(b) == a or PAIRS.get(a) == b:
                    relation = lx.AND  # "pick up X and then deliver it": the pair orders them, nothing else
            previous_ids = ids
            if groups and relation != lx.AND:
                last = groups[-1]
                if relation == lx.SEQ:
                    groups.append({"members": [], "preds": list(last["members"]), "succs": []})
                else:
                    groups.append({"members": [], "preds": [], "succs": list(last["members"])})
            elif not groups:
                groups.append({"members": [], "preds": [], "succs": []})
            group = groups[-1]
            for d in ids:
                group["members"].append(d)
                self.drafts[d].after.update(group["preds"])
                for later in group["succs"]:
                    self.drafts[later].after.add(d)

    def _pairs(self) -> None:
        drafts = self.drafts
        for k, d in enumerate(drafts):
            first_kind = PAIRS.get(d.kind)
            if first_kind is None:
                continue
            item_np = getattr(d, "np_item", None)
            if d.kind == TaskKind.deliver:
                candidates = [j for j, o in enumerate(drafts) if o.kind == first_kind and o.pair_with is None
                              and not any(x.pair_with == j for x in drafts)]
                mine = None
                if candidates:
                    mine = min(candidates, key=lambda j: abs(j - k))
                elif item_np is not None and not item_np.pronoun and self._pickable(item_np):
                    np = NounPhrase(cls=item_np.cls, raw=item_np.raw, count=item_np.count,
                                    qualifiers=list(item_np.qualifiers))
                    if d.source_np is not None and d.source_np.cls:
                        np.qualifiers.append(f"near:{d.source_np.cls}")
                    drafts.append(Draft(kind=TaskKind.pickup, np=np, unit=d.unit, capabilities=set(d.capabilities),
                                        uavs=list(d.uavs), priority=d.priority, required=d.required, text=d.text,
                                        after=set(d.after)))
                    mine = len(drafts) - 1
                elif d.source_np is not None and d.source_np.cls:
                    drafts.append(Draft(kind=TaskKind.pickup, np=d.source_np, unit=d.unit, item=d.item,
                                        capabilities=set(d.capabilities), uavs=list(d.uavs), priority=d.priority,
                                        required=d.required, text=d.text, after=set(d.after)))
                    mine = len(drafts) - 1
                if mine is None:
                    continue
                d.pair_with = mine
                if d.item is None and drafts[mine].np is not None:
                    d.item = drafts[mine].np.raw.replace("_", " ")
            else:
                candidates = [j for j, o in enumerate(drafts) if o.kind == first_kind
                              and not any(x.pair_with == j for x in drafts)]
                if not candidates:
                    continue
                d.pair_with = min(candidates, key=lambda j: abs(j - k))
            # the pair already orders the two; any precedence between them goes
            first = drafts[d.pair_with]
            d.after.discard(d.pair_with)
            first.after.discard(k)

    def _order_around_pairs(self) -> None:
        """A pair is one coupled job: what follows its second half follows its first too ("transfer the crate
        ..., then photograph the racks"), and what precedes its first half precedes its second."""
        drafts = self.drafts
        for k, second in enumerate(drafts):
            if second.pair_with is None:
                continue
            first_id, first = second.pair_with, drafts[second.pair_with]
            for j, other in enumerate(drafts):
                if k in other.after and j != first_id and j not in first.after:
                    other.after.add(first_id)
            second.after |= {j for j in first.after if j != k and k not in drafts[j].after}

    def _pickable(self, np: NounPhrase) -> bool:
        if np.cls is None:
            return False
        if self.scene is not None:
            return np.cls in self.scene
        return np.cls in {"box"}

    # -- output
    def _spec(self) -> MissionSpec:
        used: dict[str, int] = {}
        for d in self.drafts:
            cls = d.np.cls if d.np is not None else None
            cls = "position" if d.np is not None and d.np.position is not None else cls
            base = f"{d.kind.value}_{cls}" if cls and cls != "water" or d.kind != TaskKind.collect_water else "collect_water"
            base = re.sub(r"[^A-Za-z0-9_.\-]+", "_", base)[:80]
            used[base] = used.get(base, 0) + 1
            d.id = base if used[base] == 1 else f"{base}_{used[base]}"
            while d.id in self.existing_ids:
                used[base] += 1
                d.id = f"{base}_{used[base]}"
        tasks = []
        for d in self.drafts:
            np = d.np
            cls = name = None
            position = np.position if np is not None else None
            if np is not None and np.cls is not None:
                cls = np.cls
                words = np.raw.split("_")
                raw = "_".join([*words[:-1], singular(words[-1])])
                name = raw if normalise_label(raw) != raw and raw not in IRREGULAR_PLURALS else None
            caps = set(infer_capabilities(d.kind, np.cls if np else None, self.owner.capability_table)) | d.capabilities
            tasks.append(TaskSpec(
                id=d.id, kind=d.kind, target_class=cls, position=position, qualifiers=list(np.qualifiers) if np else [],
                count=np.count if np else None, capabilities=sorted(caps), priority=d.priority, required=d.required,
                after=sorted(self.drafts[a].id for a in d.after), pair_with=self.drafts[d.pair_with].id
                if d.pair_with is not None else None, standoff_m=d.standoff_m, uavs=d.uavs or None,
                item=d.item, name=name, source=d.text[:400] or None,
            ))
        return MissionSpec(tasks=tasks, avoid=list(dict.fromkeys(self.avoid)), return_home=self.return_home)
