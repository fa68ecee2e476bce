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

from app.domain.mission import MissionSpec, TaskSpec
from app.domain.ontology import CLASS_PLANNING, SYNONYMS
from app.domain.tasks import TaskKind
from app.errors import GroundingError
from app.mission import lexicon
from app.mission import reader_vocab as V
from app.mission.phrases import MEASURE_WORDS
from app.mission.reader_phrases import (
    CLAUSE_SUBJECTS,
    DEFAULT_CAPS,
    IMPERATIVE_OBJECT,
    NOT_STANDOFF,
    NOT_TASKS,
    NOUNISH_NEXT,
    NP,
    SENTENCE_END,
    STANDOFF_NEXT,
    STANDOFF_PREV,
    STOP,
    UNITS,
    VERB_LEAD,
    Reading,
    _match,
    _prepare,
    ignorable_verb,
)
from app.mission.reader_tasks import TaskReader
from app.mission.tokens import english_words as _english
from app.mission.wordclass import word_classes

K = TaskKind


#: order words put after the task: "Patrol the concourse afterwards." follows the sentence before
_POSTPOSED = (("afterwards",), ("afterward",), ("after", "that"), ("after",), ("later",), ("next",))


def _ends_in_order_word(w: list[str]) -> bool:
    """A one-clause sentence that ends with an order word ("Photograph the roof afterwards, if possible."): its
    task runs after the tasks of the sentence before."""
    words = [x for x in w if x not in {".", "!", "?", ";"}]
    for phrase in sorted((tuple(p.split()) for p in lexicon.OPTIONAL_PHRASES), key=len, reverse=True):
        # "Time permitting, film the crane afterwards.": an optional mark is no clause of its own
        n = len(phrase)
        words = next((words[:k] + words[k + n:] for k in range(len(words) - n + 1) if tuple(words[k:k + n]) == phrase),
                     words)
    while words and words[0] in {",", "and", "also", "oh"}:  # "And if you can, deliver the valve afterwards."
        words = words[1:]
    while words and (words[-1] == "," or words[-1] in {"possible", "if", "you", "can", "please", "too", "as", "well"}):
        words = words[:-1]
    if any(x in {"and", "then", ","} for x in words):
        return False
    return any(tuple(words[-len(p):]) == p for p in _POSTPOSED if len(words) > len(p))


class TolerantReader(TaskReader):
    """One reading of one instruction (see the module docstring)."""

    def run(self) -> Reading:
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
            self.note_mentions(w, parse=not made)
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

    @staticmethod
    def _ruled_out(w: list[str], i: int) -> bool:
        """Is the verb at ``i`` negated within its clause? ("do not pick it up", "no need to open it or grab it",
        "never photograph them"); 'and', 'then', 'but' and punctuation end the negation's scope."""
        k = i - 1
        while k >= 0 and k >= i - 7 and w[k] not in STOP and w[k] not in {"and", "then", "but", "once", "until"}:
            if w[k] in {"not", "never", "without"} or (w[k] == "need" and k and w[k - 1] == "no"):
                return True
            k -= 1
        return False

    def sentence(self, w: list[str], s: int, prev: list[int]) -> list[int]:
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
        self.sentence_words[s] = w
        before_effect = (list(self.avoid), self.home)
        n = len(w)
        consumed = [False] * n
        marks: list[tuple[int, str, object]] = []  # (position, what, value)
        has_seq = any(_match(w, k, t["seq"], 4) for k in range(n))
        for k in range(n):
            if consumed[k]:
                continue
            m = _match(w, k, t["priority"], 5)
            if m:  # "first of all A, then B": the order, not a priority (CONVENTIONS.md), but no words of a task
                if not (w[k : k + m] == ["first", "of", "all"] and has_seq):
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
                sensor_at = len(before) >= 2 and before[-1] == "at" and (
                    before[-2] in V.INSTRUMENTS or before[-2] in {"payload", "lens", "camera", "sensor"})
                if nxt in STANDOFF_NEXT or (before and before[-1] in STANDOFF_PREV) or "distance" in before or (
                        "standoff" in before) or sensor_at:  # "zoom payload at 15 m": the sensor's distance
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
        seq_lead = bool(m) or _ends_in_order_word(w)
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
            if m and not (w[i] == "next" and ((i + 1 < n and w[i + 1] in {"door", "to"}) or (i and w[i - 1] in {
                    "the", "for", "over"}))):  # "for the next half hour" is a duration, not a step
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
                for a, b in zip(flat, flat[1:], strict=False):
                    self.tasks[b].after.add(a)
                groups = [[k] for k in flat] + [[]]
                i += 3
                continue
            negated = i >= 1 and w[i - 1] == "not" or (i >= 2 and w[i - 2] == "not")
            m = _match(w, i, t["avoid"], 7)
            if m:
                i = self.avoid_clause(w, i + m, n)
                fresh = clause_open = True
                continue
            m = _match(w, i, t["no_return"], 6)
            if m and not (negated and w[i] in {"land", "hover", "hold", "stay", "touch", "park"}):
                j = i + m
                rest = w[j : j + 3]
                at = next((q for q, x in enumerate(rest) if x in ("home", "base", "launch", "start", "takeoff")), None)
                # "land at the base", "land at our home pad"; not "land at the field base" (another base)
                homeish = at is not None and all(x in {"the", "our", "your", "its", "their", "my", "home", "launch", "a"}
                                                 for x in rest[:at])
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
                    q = k + 1 + (k + 2 < n and w[k + 1] in {"then", "also"})  # "until 6 pm and then land at the depot"
                    if k > i + m and (w[k] == "and" and q < n and (self._verb(w, q)[0]
                                                                 or _match(w, q, t["avoid"], 6)
                                                                 or _match(w, q, t["no_return"], 6))):
                        break
                    if k > i + m and (w[k] in {"please", "could", "can", "would"} or (
                            self._verb(w, k)[0] and w[k - 1] not in CLAUSE_SUBJECTS)):
                        break
                    k += 1
                clause = w[i + m : k]
                way = _match(w, k + 1, t["motion"], 6) if k + 1 < n else 0  # ", fly down and mark her": the way first
                if not way and k + 2 < n and w[k + 1] in {"fly", "head", "go", "move", "get", "pop", "come"} and w[
                        k + 2] in {"down", "over", "up", "in", "out", "across", "there", "back", "low", "closer", "lower"}:
                    way = 2
                follows_task = any(self._verb(w, q)[0] for q in range(k + 1, min(n, k + 4 + way))) or (
                    k + 1 < n and (w[k + 1] in V.FILLER_WORDS or w[k + 1] in V.TASK_NOUNS))
                leading = (not groups[-1] and not any(groups)) or (k < n and w[k] == "," and follows_task) or (
                    k < n and bool(self._verb(w, k)[0]))  # "..., and once that is done map the car park"
                refs = self.references(w[i], clause, groups, prev, s)
                if not refs and w[i] in {"once", "after", "before", "when"}:
                    refs = self.clause_tasks(w, i + m, k, s, len(groups) - 1,  # "once you have mapped the vineyard"
                                             carry=w[i] == "before" and not leading)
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
            if tuple(w[i : i + 2]) in {("fly", "over"), ("fly", "across")}:
                j = i + 2  # "fly over Elm Street and take a photo of ...": the way to the task, not a survey
                while j < n and w[j] not in STOP and w[j] not in {"and", "then"} and not self._verb(w, j)[0]:
                    j += 1
                k = j + 1 + (j + 1 < n and w[j + 1] == "then")
                if j < n and w[j] == "and" and k < n and (self._verb(w, k)[0] or any(
                        self.noun_trigger(w, q) for q in range(k, min(n, k + 4)))):
                    i = j + 1
                    fresh = clause_open = True
                    continue
            m = _match(w, i, t["motion"], 6)
            if m and not self._verb(w, i)[0] or (m and w[i] in {"fly", "head", "go", "pop", "use", "using", "do",
                                                                 "flying", "heading", "going", "popping"}):
                j = i + m
                if w[i] in {"use", "using"}:
                    j = self._skip_phrase(w, j, n)
                    if j < n and w[j] == "to":
                        j += 1
                else:
                    while j < n and w[j] not in STOP and w[j] not in {"and", "then"} and not self._verb(w, j)[0]:
                        j += 1
                    self.note_mentions(w[i + m : j], parse=True)  # "fly up to the quarry, search it": what 'it' is
                i = j
                fresh = clause_open = True
                continue
            m, kind = self._verb(w, i)
            if m and groups[-1] and w[i] in {"watch", "look", "looking", "watching"} and "for" in w[i + 1 : i + m + 2] and (
                    self.tasks[groups[-1][-1]].kind == K.patrol):
                j = self._skip_clause(w, i + m, n)  # "patrol the road and watch for embers": what the patrol looks for
                self.warnings.append(f"ignored {' '.join(w[i:j])!r} (what the task before it looks for)")
                i = j
                fresh = clause_open = True
                continue
            if m and self._ruled_out(w, i):
                j = self._skip_clause(w, i + m, n)  # "no need to grab it", "do not pick it up": not a task
                self.warnings.append(f"ignored {' '.join(w[max(0, i - 3) : j])!r} (a task the text rules out)")
                i = j
                fresh = clause_open = True
                continue
            if m and (tuple(w[i : i + m]) in t["past"] or not (fresh or w[i - 1] in VERB_LEAD or w[i - 1].endswith("ly")
                                                                 or w[i - 1] in V.INSTRUMENTS)):
                m = 0
            if m and i > 1 and w[i - 1] in V.INSTRUMENTS and w[i - 2] in {"a", "an", "the"} and x in V.TASK_NOUNS:
                m = 0  # "the vets want a thermal check on the elephants": a task noun after its article
            if m and self.noun_trigger(w, i) and i + 1 < n and w[i + 1] in {",", "of"}:
                m = 0  # "Lidar map, flooded farmland": the task noun
            if m and x in V.TASK_NOUNS and i + 1 < n and self.noun_trigger(w, i + 1):
                m = 0  # "Photo survey, substation yard": the last task noun decides
            if m and x in V.INSTRUMENTS and any(self.noun_trigger(w, q) for q in range(i + 1, min(n, i + 3))):
                m = 0  # "lidar scan of ...": the instrument of the task noun
            noun_kind = None
            if not m and self.noun_trigger(w, i):
                noun_kind = V.TASK_NOUNS[x]
            if not m and noun_kind is None and elliptic and groups and self.tasks and x not in V.FILLER_WORDS and (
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
                    if not ids and kind in V.SENSING_KINDS and groups[-1] and x not in V.INSTRUMENTS and (
                            i >= n or w[i] in STOP | {
                            "for", "so", "too", "as", "and", "then", "please", "if"}):
                        last = self.tasks[groups[-1][-1]].np  # "check on it and take a few photos": of it
                        ids = self.make(kind, [NP(cls=last.cls, end=i)], s, len(groups) - 1, clause_start)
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
            if (i > 0 and w[i - 1] == "," and x in MEASURE_WORDS and self.tasks and i + 3 < n and w[i + 1].isdigit()
                    and w[i + 2] == "to" and w[i + 3].isdigit()):  # "Inspect the damaged panels, rows 1 to 4 only"
                self.tasks[-1].np.qualifiers.append(f"index:{w[i + 1]}-{w[i + 3]}")
                self.tasks[-1].np.count = None
                i += 4 + (i + 4 < n and w[i + 4] == "only")
                continue
            j = self._skip_phrase(w, i + 1, n)
            span = " ".join(w[i:j])
            if x not in V.FILLER_WORDS and x not in self.t["vocab"] and not ignorable_verb(x) and (
                    last_connector == "and" and j > i and (j == n or w[j] in STOP)) and self.tasks and x.isalpha() and (
                    x not in SYNONYMS and x.replace("_", " ") not in CLASS_PLANNING) and not (
                    j == i + 1 and "ADJ" in word_classes(x)):  # "stay low and quiet": a manner, not a task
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
                    not ignorable_verb(lead[0]) and lead[0] not in SYNONYMS and lead[0] not in _english()):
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

    def _source(self, task) -> str | None:
        """The words (as read: lower case, typos corrected) the task came from: its clause up to its object."""
        words = self.sentence_words.get(task.sentence, [])
        span = words[task.start : task.end] if task.end > task.start else words[task.start :]
        return _join(span)[:400] or None

    def spec(self) -> MissionSpec:
        tasks = self.tasks
        for task in tasks:  # "scan the road for fallen trees, then look at any fallen tree": the thing has its own
            searched = task.np.searched  # task, so the scan is of the place searched
            if searched is not None and any(t is not task and t.np.cls == task.np.cls and not t.np.pronoun
                                            for t in tasks):  # ("..., photograph it" is the thing found)
                task.np = searched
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
                else None, standoff_m=task.standoff, source=self._source(task),
                item=_item_text(task.item), item_count=task.item.count if task.item is not None else None,
            ))
        return MissionSpec(tasks=out, avoid=list(dict.fromkeys(self.avoid)), return_home=self.home)


def _item_text(item: NP | None) -> str | None:
    """What a delivery carries, in the words written ("medical supplies"), for the spec's informative ``item``."""
    if item is None:
        return None
    text = " ".join(w for w in item.words if w not in {"the", "a", "an", "some", "any"}) or item.raw.replace("_", " ")
    return text[:96] or None


def _join(words: list[str]) -> str:
    return re.sub(r" ([,;:])", r"\1", " ".join(words))


def read(text: str, *, existing_ids=()) -> Reading:
    """Tolerant reading of one instruction; raises :class:`GroundingError` only when no task can be identified."""
    return TolerantReader(text, existing_ids).run()
