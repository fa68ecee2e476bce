"""The hybrid interpreter: the rules read what they can, the LLM only the sentences they cannot place.

1. The rules (:class:`~app.mission.rules.RulesInterpreter`) read the whole instruction. When they
   succeed and ignored no task verb used as a request, that is the answer and no model is asked.
2. When they refuse, the instruction is cut into sentences and read again sentence by sentence, each
   in the context of the sentences kept so far; a sentence whose addition makes the rules refuse is
   set aside. The rules' reading of the kept sentences stands. When they succeed but ignored a task
   verb used as a request (an imperative, "should be photographed", "needs surveying"; not a report
   such as "someone's sprayed graffiti"), the sentence holding it is set aside if it gives nothing
   when read alone.
3. Each sentence set aside goes alone to the LLM (:class:`~app.mission.llm.LLMInterpreter`), told which
   tasks the rest of the mission already has.
4. What the LLM returns is vetted against the rules' vocabulary and the ontology (:func:`vet`): a task's
   kind needs a word in the sentence that the rules know for that kind; a known class needs a word that
   normalises to it; an unknown (open) class is kept only if its words are English words of the sentence;
   capabilities, counts, qualifiers, priorities, standoffs, order and avoid zones need words in the
   sentence that say them, or fall back to the rules' defaults. What fails is dropped and named in the
   warnings.
5. A sentence the LLM could not read (unavailable, timed out, garbage, or nothing left after vetting)
   leaves the rules' error standing, with one clause saying why the model did not help; the model's own
   message (which may carry the provider's internals) is logged, not shown. When the rules had read
   the instruction, their reading stands with a warning naming the sentence left unread.
"""

from __future__ import annotations

import logging
import re
from collections.abc import Collection, Iterable, Sequence
from dataclasses import dataclass, field
from functools import lru_cache
from typing import Any

from app.domain.fleet import CAPABILITIES, normalise_capability
from app.domain.mission import MissionSpec, TaskSpec
from app.domain.ontology import CLASS_PLANNING, SYNONYMS, normalise_label
from app.domain.tasks import TaskKind
from app.errors import GroundingError
from app.mission import lexicon
from app.mission import reader_vocab as vocab
from app.mission.capabilities import infer_capabilities
from app.mission.llm import LLMInterpreter
from app.mission.phrases import singular
from app.mission.reader_phrases import NOT_TASKS, Reading
from app.mission.rules import RulesInterpreter
from app.mission.segmentation import sentence_texts
from app.mission.tokens import english_words
from app.mission.wordclass import verb_form_set, verb_inflections

log = logging.getLogger("agenticswarm.missions")

_WORD = re.compile(r"[a-z][a-z0-9']*|\d+(?:\.\d+)?")
_ORDER_WORDS = frozenset({"then", "after", "afterwards", "before", "once", "when", "first", "next", "finally",
                          "later", "until", "following", "subsequently"})
_PAIRS = {(TaskKind.deliver, TaskKind.pickup), (TaskKind.suppress, TaskKind.collect_water)}
_PERSON_WORDS = frozenset({"anyone", "anybody", "someone", "somebody", "everyone", "everybody", "nobody",
                           "survivor", "survivors", "victim", "victims", "casualty", "casualties", "people"})


def words_of(text: str) -> list[str]:
    return _WORD.findall(text.lower().replace("-", " ").replace("_", " "))


def _forms(word: str) -> set[str]:
    """A verb (phrase) and its inflections from lemminflect's tables ('survey' -> surveys, surveyed, surveying;
    'take' -> took, taken)."""
    return verb_form_set(word)


@lru_cache(maxsize=1)
def kind_triggers() -> dict[TaskKind, frozenset[tuple[str, ...]]]:
    """Per task kind, the word sequences the rules take as that kind's action (verbs inflected, task nouns)."""
    out: dict[TaskKind, set[tuple[str, ...]]] = {k: set() for k in TaskKind}
    for phrase, kind in lexicon.VERBS.items():  # the one table of task verbs (both readers' words)
        head, *rest = phrase.split()
        for form in _forms(head):
            out[kind].add((form, *rest))
    for table in (lexicon.NOMINALS, vocab.TASK_NOUNS):
        for noun, kind in table.items():
            out[kind].add(tuple(noun.replace("-", " ").split()))
    for kind in TaskKind:
        out[kind] |= {tuple(f.split()) for f in _forms(kind.value.replace("_", " "))}
    return {k: frozenset(v) for k, v in out.items()}


def _contains(words: Sequence[str], phrase: Sequence[str]) -> bool:
    n = len(phrase)
    return any(tuple(words[i : i + n]) == tuple(phrase) for i in range(len(words) - n + 1))


def _without_non_tasks(words: list[str]) -> list[str]:
    """The words with the phrases that carry a task verb but name no task ("take care of") cut out."""
    out = list(words)
    for phrase in NOT_TASKS:
        n = len(phrase)
        i = 0
        while i <= len(out) - n:
            if tuple(out[i : i + n]) == phrase:
                out[i : i + n] = ["|"]
            i += 1
    return out


def _class_backed(cls: str, words: Sequence[str], scene: set[str]) -> bool:
    """True when a word (or two or three consecutive words) of the sentence names ``cls``."""
    if cls in scene:
        return True
    if cls == "person" and any(w in _PERSON_WORDS for w in words):
        return True
    for n in (1, 2, 3):
        for i in range(len(words) - n + 1):
            phrase = " ".join(words[i : i + n])
            if normalise_label(phrase) == cls or SYNONYMS.get(phrase) == cls:
                return True
    return False


def _open_class_backed(cls: str, words: Sequence[str], scene: set[str]) -> bool:
    """An unknown class ('wind_turbine') is kept when each of its words is an English word of the sentence."""
    if cls in scene:
        return True
    present = set(words) | {singular(w) for w in words}
    english = english_words()
    parts = [p for p in cls.split("_") if p]
    return bool(parts) and all(p in present and (not english or p in english or p in lexicon_words()) for p in parts)


@lru_cache(maxsize=1)
def lexicon_words() -> frozenset[str]:
    """Every word the rules' vocabulary or the ontology knows."""
    names: Iterable[str] = [*CLASS_PLANNING, *SYNONYMS, *vocab.TASK_NOUNS, *vocab.INSTRUMENTS, *lexicon.VERBS]
    return frozenset(w for name in names for w in words_of(name))


def _number_backed(value: float, words: Sequence[str]) -> bool:
    for w in words:
        if re.fullmatch(r"\d+(\.\d+)?", w) and abs(float(w) - value) < 1e-6:
            return True
        if lexicon.NUMBER_WORDS.get(w) == value:
            return True
    return value == 6 and _contains(words, ("half", "a", "dozen"))


def _phrase_in(words: Sequence[str], phrases: Iterable[str | tuple[str, ...]]) -> bool:
    return any(_contains(words, p if isinstance(p, tuple) else tuple(words_of(p))) for p in phrases)


def _capability_backed(cap: str, words: Sequence[str]) -> bool:
    for n in (1, 2):
        for i in range(len(words) - n + 1):
            phrase = "_".join(words[i : i + n])
            if normalise_capability(phrase) == cap or cap in lexicon.CAPABILITY_WORDS.get(phrase, ()):
                return True
            if vocab.INSTRUMENTS.get(phrase.replace("_", " ")) == cap:
                return True
    return False


def _qualifier_backed(q: str, words: Sequence[str], scene: set[str]) -> bool:
    rel, sep, value = q.partition(":")
    if not sep:
        if rel == "reachable":
            return any(w.startswith("reach") for w in words)
        return rel.lower() in words
    if rel in {"near", "on", "in", "at"}:
        anchor = normalise_label(value)
        return _class_backed(anchor, words, scene) or _open_class_backed(anchor, words, scene)
    if rel == "index":
        return all(_number_backed(float(n), words) for n in re.findall(r"\d+", value)) and bool(re.search(r"\d", value))
    if rel == "not":
        return all(p in words or p in {singular(w) for w in words} for p in value.split("_") if p)
    return all(p in words for p in words_of(value))


@dataclass
class Vetted:
    """What survived the vetting of one LLM answer, and what did not (named in the warnings)."""

    tasks: list[TaskSpec] = field(default_factory=list)
    avoid: list[str] = field(default_factory=list)
    return_home: bool = True
    warnings: list[str] = field(default_factory=list)
    rejected: int = 0


def vet(spec: MissionSpec, sentence: str, *, known: Sequence[TaskSpec] = (),
        scene_classes: Collection[str] | None = None, capability_table=None) -> Vetted:
    """The LLM's reading of ``sentence``, kept only as far as the rules' vocabulary backs it (module docstring).
    ``known``: tasks the mission already has (the rules' reading of the other sentences, earlier answers)."""
    words = words_of(sentence)
    action_words = _without_non_tasks(words)
    scene = {normalise_label(c) for c in scene_classes or ()}
    out = Vetted()
    ordered = any(w in _ORDER_WORDS for w in words)
    known_ids = {t.id: t for t in known}
    taken = {(t.kind, t.target_class) for t in known if t.target_class}
    kept: dict[str, TaskSpec] = {}
    for task in spec.tasks:
        label = f"{task.kind.value}:{task.target_class or 'position'}"
        if not any(_contains(action_words, p) for p in kind_triggers()[task.kind]):
            out.warnings.append(f"language model: dropped {label}: no word for {task.kind.value!r} in {sentence!r}")
            out.rejected += 1
            continue
        cls = normalise_label(task.target_class) if task.target_class else None
        if cls is not None:
            backed = (_class_backed(cls, words, scene) if cls in CLASS_PLANNING
                      else _open_class_backed(cls, words, scene))
            if not backed:
                out.warnings.append(f"language model: dropped {label}: {cls!r} is not in the words of {sentence!r}")
                out.rejected += 1
                continue
        elif task.position is None or not all(_number_backed(round(v), words) or _number_backed(v, words)
                                              for v in task.position):
            out.warnings.append(f"language model: dropped {label}: no class or stated position")
            out.rejected += 1
            continue
        if cls is not None and (task.kind, cls) in taken:
            out.warnings.append(f"language model: dropped {label}: the mission already has it")
            out.rejected += 1
            continue
        update: dict[str, Any] = {"target_class": cls, "object_ids": None, "uavs": None, "source": sentence[:400]}
        default_caps = infer_capabilities(task.kind, cls, capability_table)
        caps = []
        for c in task.capabilities or []:
            name = normalise_capability(c)
            if name in CAPABILITIES and (name in default_caps or _capability_backed(name, words)):
                caps.append(name)
            else:
                out.warnings.append(f"language model: dropped capability {c!r} of {label} (not said)")
        if caps and not (set(default_caps) & set(caps)) and not any(_capability_backed(c, words) for c in caps):
            caps = []
        update["capabilities"] = sorted(set(caps)) if caps else default_caps
        qualifiers = []
        for q in task.qualifiers:
            if _qualifier_backed(q.strip().lower(), words, scene):
                qualifiers.append(q.strip().lower())
            else:
                out.warnings.append(f"language model: dropped qualifier {q!r} of {label} (not said)")
        update["qualifiers"] = qualifiers
        if task.count is not None and not _number_backed(task.count, words):
            out.warnings.append(f"language model: dropped count {task.count} of {label} (not said)")
            update["count"] = None
        if task.standoff_m is not None and not _number_backed(task.standoff_m, words):
            update["standoff_m"] = None
        if task.priority and not (_phrase_in(words, lexicon.PRIORITY) or _phrase_in(words, vocab.PRIORITY_PHRASES)):
            update["priority"] = 0
        if not task.required and not (_phrase_in(words, lexicon.OPTIONAL) or _phrase_in(words, vocab.OPTIONAL_PHRASES)):
            update["required"] = True
        if task.name and not set(words_of(task.name)) <= set(words):
            update["name"] = None
        kept[task.id] = task.model_copy(update=update)
    for tid, task in list(kept.items()):
        after = []
        for ref in task.after:
            if ref in kept or (ref in known_ids and ordered):
                after.append(ref)
            else:
                out.warnings.append(f"language model: dropped order {tid} after {ref} (not said)")
        pair = task.pair_with
        if pair is not None:
            other = kept.get(pair) or known_ids.get(pair)
            if other is None or (task.kind, other.kind) not in _PAIRS:
                out.warnings.append(f"language model: dropped pair {tid} with {pair} (not a pickup/water pair)")
                pair = None
        kept[tid] = task.model_copy(update={"after": after, "pair_with": pair})
    out.tasks = list(kept.values())
    if spec.avoid:
        says_avoid = _phrase_in(words, vocab.AVOID_PHRASES) or _phrase_in(words, lexicon.AVOID_VERBS)
        for a in spec.avoid:
            cls = normalise_label(a)
            if says_avoid and (_class_backed(cls, words, scene) or _open_class_backed(cls, words, scene)):
                out.avoid.append(cls)
            else:
                out.warnings.append(f"language model: dropped avoid {a!r} (not said)")
    if not spec.return_home:
        if _phrase_in(words, vocab.NO_RETURN_PHRASES) or _phrase_in(words, lexicon.NO_RETURN_PHRASES):
            out.return_home = False
        else:
            out.warnings.append("language model: kept return home (no words say otherwise)")
    return out


_IGNORED = re.compile(r"""^ignored (['"])(.+)\1$""")


_BEFORE_ORDER = frozenset({"please", "kindly", "you", "then", "and", "to", "must", "should", "can", "could", "will",
                           "would", "also", "now", "just", "first", "next", "finally"})
_BEFORE_GERUND = frozenset({"needs", "need", "requires", "require", "wants", "want"})
_BEFORE_PARTICIPLE = frozenset({"be", "been", "being", "get", "gets", "got"})


@lru_cache(maxsize=1)
def _verb_forms() -> dict[tuple[str, ...], str]:
    """Inflected verb phrase -> its form: base | ing | past | s (only the verbs, not the task nouns)."""
    out: dict[tuple[str, ...], str] = {}
    for phrase in lexicon.VERBS:
        head, *rest = phrase.split()
        for tag, forms in verb_inflections(head).items():
            for form in forms:
                out.setdefault((form, *rest), "past" if tag == "ed" else tag)
    return out


def _asks_for_a_task(words: Sequence[str], sentence: Sequence[str]) -> bool:
    """True when ``words`` (an ignored span, inside ``sentence``) hold a task verb used as a request: an
    imperative ("could you take those"), a passive ("should be photographed") or "needs surveying";
    not a report ("someone's sprayed graffiti", "it's getting dark", "the gate guard says")."""
    words = _without_non_tasks(list(words))
    forms = _verb_forms()
    for i in range(len(words)):
        for n in range(4, 0, -1):
            form = forms.get(tuple(words[i : i + n]))
            if form is None:
                continue
            at = next((k for k in range(len(sentence)) if tuple(sentence[k : k + n]) == tuple(words[i : i + n])), -1)
            before = sentence[at - 1] if at > 0 else None
            if (form == "base" and (before is None or before in _BEFORE_ORDER)) or (
                    form == "ing" and before in _BEFORE_GERUND) or (form == "past" and before in _BEFORE_PARTICIPLE):
                return True
    return False


_WHY = {"timeout": "timed out", "transport_error": "could not be reached", "invalid_answer": "gave no valid answer",
        "truncated": "gave no valid answer (cut off at the token limit)"}


def _unique(tid: str, taken: set[str]) -> str:
    new, k = tid, 2
    while new in taken:
        new, k = f"{tid}_{k}", k + 1
    return new


@dataclass
class HybridOutcome:
    """How the last instruction was read (for the benchmark and the logs)."""

    route: str = "rules"  # rules | llm | refused
    sentences_to_llm: list[str] = field(default_factory=list)
    accepted: int = 0  # LLM tasks kept
    rejected: int = 0  # LLM tasks dropped by the vetting
    failures: list[str] = field(default_factory=list)  # LLM calls that gave nothing usable: the outcome


class HybridInterpreter:
    """Rules first; the LLM for the sentences the rules cannot place; the rules' vocabulary vets its answer."""

    def __init__(self, rules: RulesInterpreter, llm: LLMInterpreter) -> None:
        self.rules, self.llm = rules, llm
        self.last = HybridOutcome()
        self.counts = {"instructions": 0, "rules_only": 0, "llm_consulted": 0, "llm_sentences": 0,
                       "llm_tasks_kept": 0, "llm_tasks_dropped": 0, "llm_failed": 0, "refused": 0}

    @classmethod
    def from_settings(cls, settings, *, capability_table=None) -> HybridInterpreter:
        return cls(RulesInterpreter(capability_table=capability_table, default_standoff_m=settings.default_standoff_m),
                   LLMInterpreter.from_settings(settings, capability_table=capability_table))

    def usage(self) -> dict[str, Any]:
        """The LLM's token and latency accounting (:meth:`LLMInterpreter.usage`) plus how often it was asked."""
        return {**self.llm.usage(), **self.counts}

    def interpret(
        self, text: str, *, scene_classes: Collection[str] | None = None, existing_ids: Sequence[str] = ()
    ) -> MissionSpec:
        return self.read(text, scene_classes=scene_classes, existing_ids=existing_ids).spec

    def read(
        self, text: str, *, scene_classes: Collection[str] | None = None, existing_ids: Sequence[str] = ()
    ) -> Reading:
        self.counts["instructions"] += 1
        self.last = outcome = HybridOutcome()
        refusal: GroundingError | None = None
        try:
            base = self.rules.read(text, scene_classes=scene_classes, existing_ids=existing_ids)
            aside = self._unplaced(text, base, scene_classes, existing_ids)
            if not aside:
                self.counts["rules_only"] += 1
                return base
        except GroundingError as exc:
            if exc.where != "instruction":
                raise
            refusal = exc
            aside, base = self._set_aside(text, scene_classes, existing_ids)
        self.counts["llm_consulted"] += 1
        outcome.route = "llm"
        outcome.sentences_to_llm = list(aside)
        tasks = list(base.spec.tasks)
        avoid, home = list(base.spec.avoid), base.spec.return_home
        warnings = list(base.warnings)
        unread: list[tuple[str, str]] = []
        for sentence in aside:
            self.counts["llm_sentences"] += 1
            taken_ids = {*existing_ids, *(t.id for t in tasks)}
            context = "; ".join(f"{t.id} = {t.kind.value} {t.target_class or t.position}" for t in tasks)
            try:
                answer = self.llm.interpret(sentence, scene_classes=scene_classes, existing_ids=sorted(taken_ids),
                                            context=context or None)
            except GroundingError as err:
                call = self.llm.calls[-1] if self.llm.calls else None
                why = _WHY.get(call.outcome if call else "", "was not usable")
                if call and call.outcome.startswith("http_"):
                    why = f"answered HTTP {call.outcome[5:]}"
                log.warning("hybrid interpreter: the language model gave no reading",
                            extra={"reason": err.message, "sentence": sentence})
                self.counts["llm_failed"] += 1
                outcome.failures.append(call.outcome if call else "unavailable")
                unread.append((sentence, f"the language model fallback {why}"))
                continue
            vetted = vet(answer, sentence, known=tasks, scene_classes=scene_classes,
                         capability_table=self.rules.capability_table)
            self.counts["llm_tasks_dropped"] += vetted.rejected
            outcome.rejected += vetted.rejected
            changed = vetted.avoid or not vetted.return_home
            if not vetted.tasks and not changed:
                unread.append((sentence, "the language model fallback's reading did not match the words"))
                warnings.extend(vetted.warnings)
                continue
            renamed = {}
            for t in vetted.tasks:
                renamed[t.id] = _unique(t.id, taken_ids | set(renamed.values()))
            for t in vetted.tasks:
                tasks.append(t.model_copy(update={
                    "id": renamed[t.id], "after": [renamed.get(a, a) for a in t.after],
                    "pair_with": renamed.get(t.pair_with, t.pair_with) if t.pair_with else None}))
            self.counts["llm_tasks_kept"] += len(vetted.tasks)
            outcome.accepted += len(vetted.tasks)
            avoid.extend(a for a in vetted.avoid if a not in avoid)
            home = home and vetted.return_home
            warnings.append(f"read by the language model: {sentence!r}")
            warnings.extend(vetted.warnings)
        if refusal is not None and (unread or not (tasks or avoid)):
            self.counts["refused"] += 1
            outcome.route = "refused"
            why = "; ".join(dict.fromkeys(reason for _, reason in unread))
            raise GroundingError(f"{refusal.message} ({why})" if why else refusal.message,
                                 where="instruction") from None
        # the rules read the instruction and only ignored these sentences: their reading stands, with a warning
        warnings.extend(f"left unread: {sentence!r} ({reason})" for sentence, reason in unread)
        if len(unread) == len(aside):
            outcome.route = "rules"
        return Reading(MissionSpec(tasks=tasks, avoid=avoid, return_home=home), warnings)

    def _set_aside(self, text: str, scene_classes, existing_ids) -> tuple[list[str], Reading]:
        """The rules refused ``text``: the sentences whose addition makes them refuse, and their reading of the
        rest (each sentence read in the context of those kept before it)."""
        kept: list[str] = []
        aside: list[str] = []
        base = Reading(MissionSpec(), [])
        for sentence in sentence_texts(text):
            try:
                base = self.rules.read(" ".join([*kept, sentence]), scene_classes=scene_classes,
                                       existing_ids=existing_ids)
                kept.append(sentence)
            except GroundingError:
                aside.append(sentence)
        if not aside:  # every sentence reads alone but not together: nothing smaller to ask about
            return [text], Reading(MissionSpec(), [])
        return aside, base

    def _unplaced(self, text: str, reading: Reading, scene_classes, existing_ids) -> list[str]:
        """The rules read ``text`` but ignored words that carry a task's action ("ignored 'photographed'"): the
        sentences holding them that give no task, avoid zone or return of their own."""
        spans = [words_of(m.group(2)) for w in reading.warnings if (m := _IGNORED.match(w))]
        if not spans:
            return []
        out = []
        for sentence in sentence_texts(text):
            words = words_of(sentence)
            if not any(_contains(words, span) and _asks_for_a_task(span, words) for span in spans):
                continue
            try:
                alone = self.rules.read(sentence, scene_classes=scene_classes, existing_ids=existing_ids).spec
            except GroundingError:
                out.append(sentence)
                continue
            if not alone.tasks and not alone.avoid and alone.return_home:
                out.append(sentence)
        return out
