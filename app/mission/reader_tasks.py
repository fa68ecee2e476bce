"""Tasks of the tolerant reader (:mod:`.reader`): a trigger's objects, deliveries and pickups, task nouns,
avoid clauses, references of time clauses ("once you find her"), the order groups give, adjunct targets.
"""

from __future__ import annotations

from app.domain.tasks import TaskKind
from app.mission import reader_vocab as V
from app.mission.lexicon import NUMBER_WORDS
from app.mission.phrases import singular
from app.mission.reader_phrases import (
    CLAUSE_BREAK,
    DETS,
    DONE_WORDS,
    NOUNISH_NEXT,
    NP,
    SENTENCE_END,
    STOP,
    PhraseReader,
    Task,
    _first,
    _match,
)

K = TaskKind


class TaskReader(PhraseReader):
    """What one task trigger makes, and where adjuncts attach."""

    def _skip_clause(self, w, j, n):
        while j < n and w[j] not in STOP and w[j] not in CLAUSE_BREAK:
            j += 1
        return j

    def _clause_end(self, w, i, n):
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

    def avoid_clause(self, w, j, n):
        while j < n and w[j] in {"low", "too", "close", "directly", "right", "straight", "anywhere", "flying", "going",
                                 "getting"} and j + 1 < n and (
                w[j + 1] in V.PREPOSITIONS or w[j + 1] in {"low", "close"}):
            j += 2 if w[j + 1] in V.PREPOSITIONS else 1  # "don't fly low over the campsite": the manner is no zone
        while j < n:
            while j < n and w[j] in {"the", "a", "an", ",", "and", "or", "any"}:
                j += 1
            if self.avoid and j < n and w[j] in {"it", "its", "they", "that", "this", "he", "she", "which"}:
                break  # "the flare stack area, it's lit", "the cranes, they're working": the reason, not a zone
            np = self.np(w, j, n)
            if np is None:
                break
            head_end = j + len(np.words) if np.words and w[j : j + len(np.words)] == np.words else np.end
            if self.avoid and head_end < n and w[head_end] in {"is", "are", "was", "were", "'s", "gets", "get", "has",
                                                               "will", "would", "can", "could", "may", "might", "must"}:
                break  # "..., the wind is too strong up there", "people will be hitting": a reason, not a zone
            if np.cls:
                self.avoid.append(np.cls)
            j = max(np.end, j + 1)
            q = j
            while q < n and w[q] in {"and", "or", ",", "please", "also", "then", "just", "simply", "kindly"}:
                q += 1
            if q > j and q < n and w[q] in {"keep", "stand", "stay", "hold", "remain", "maintain", "but", "though"}:
                break  # "Stay out of any gas plume and keep 20 m off": a distance; "..., but could you ...": a request
            if not (q > j and q < n and not self._verb(w, q)[0] and not _match(w, q, self.t["ret"], 3)
                    and not _match(w, q, self.t["no_return"], 3) and not _match(w, q, self.t["avoid"], 5)
                    and "then" not in w[j:q]):
                break
        return self._skip_clause(w, j, n)

    def references(self, marker, clause, groups, prev, s):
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
        found = [k for k in hits if self.tasks[k].sentence == last_sentence]
        if {"him", "her"} & set(clause) and kinds == V.REFERENCE_VERBS.get("find"):
            for k in found:  # "Sweep the allotments. If you find him, ...": the sweep was a search for him
                task = self.tasks[k]
                if task.kind == K.scan and task.np.cls != "person":
                    place = task.np.raw or task.np.cls
                    task.np = NP(cls="person", count=None, qualifiers=[*task.np.qualifiers, f"in:{place}"])
        return found

    def clause_tasks(self, w, a, b, s, g, carry: bool = False) -> list[int]:
        """Tasks a time clause names that no earlier task is ("once you have mapped the vineyard, ..."):
        drafted from the clause's own verb and object, so the main clause can be ordered after them. ``carry``:
        a pickup or delivery counts too ("photograph the tractor before you deliver the battery to it")."""
        for q in range(a, b):
            m, kind = self._verb(w, q)
            if m and (carry or kind not in (K.pickup, K.deliver)) and not (q > a and w[q - 1] in {"the", "a"}):
                ids, _end = self.task(kind, w[:b], q, q + m, b, s, g)
                return ids
        return []

    def _place(self, ids, groups, pending_after, pending_before, seq_lead, prev):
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

    def make(self, kind, objs, s, g, start) -> list[int]:
        ids = []
        sought = objs[-1].person_for if len(objs) > 1 else None
        if sought is not None and kind in (K.scan, K.patrol, K.inspect) and all(
                o.person_for is None and o.cls not in (None, "person") and not o.pronoun for o in objs[:-1]):
            # "search the meadow and the playground for her": every place listed is where she is sought
            places = [f"in:{o.raw or o.cls}" for o in objs[:-1]]
            last = objs[-1]
            objs = [NP(cls=last.cls, count=last.count, qualifiers=last.qualifiers, raw=last.raw, words=last.words,
                       end=last.end, person_for=NP(cls=sought.cls, count=sought.count,
                                                   qualifiers=[*sought.qualifiers, *places], end=sought.end))]
        for np in objs:
            end = np.end
            if np.pronoun in {"it", "this", "that", "them"} and kind == K.suppress and np.cls != "fire" and any(
                    c == "fire" for c, _ in self.mentions):
                np = NP(cls="fire", pronoun=np.pronoun, end=np.end)  # "a fire by the shed. Put it out.": what burns
            if np.cls is None and np.person_for is None:
                continue  # "search it for two climbers": who is sought names the task even if 'it' is unclear
            if np.sought is not None and np.person_for is None and kind == K.scan:
                thing = np.sought  # "sweep runway 27 for debris": the debris is scanned for, on the runway
                place = [f"in:{np.raw or np.cls}"] if np.cls and not np.pronoun and np.cls != thing.cls else []
                np = NP(cls=thing.cls, count=thing.count, qualifiers=[*thing.qualifiers, *place], raw=thing.raw,
                        words=thing.words, end=max(np.end, thing.end), pronoun=thing.pronoun,
                        searched=NP(cls=np.cls, words=np.words, count=np.count, qualifiers=np.qualifiers, raw=np.raw,
                                    end=np.end, pronoun=np.pronoun, known=np.known))
            if np.person_for is not None and kind == K.photograph and np.cls not in (None, "person"):
                np = NP(cls=np.cls, count=np.count, qualifiers=np.qualifiers, raw=np.raw, words=np.words, end=np.end)
                # "film the houses for the insurance people": who the pictures are for, not a search
            if np.person_for is not None and kind in (K.scan, K.inspect, K.patrol, K.visit, K.photograph):
                who = np.person_for
                quals = list(who.qualifiers)
                if np.cls != "person" and not np.pronoun:
                    quals.append(f"in:{np.raw or np.cls}")
                np = NP(cls=who.cls, count=who.count, qualifiers=quals)
                kind = K.scan if kind != K.visit else kind
            self.tasks.append(Task(kind=kind, np=np, sentence=s, group=g, start=start, end=max(end, np.end)))
            ids.append(len(self.tasks) - 1)
        return ids

    def _objects(self, w, i, n) -> tuple[list[NP], int]:
        t = self.t
        np = self.np(w, i, n)
        if np is None:
            return [], i
        objs, j = [np], np.end
        first_det = i < n and w[i] in DETS
        while j + 1 < n and (w[j] in {"and", "or"} or (w[j] == "," and w[j + 1] in DETS | {"and", "or"})):
            k = j + 2 if w[j] == "," and w[j + 1] in {"and", "or"} else j + 1  # "the roof, and the jet bridges too"
            if k + 1 < n and w[k] in {"also", "then"} and w[k + 1] in DETS:
                k += 1  # "every extinguisher and also the emergency lights"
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

    def task(self, kind, w, vstart, i, n, s, g):
        if kind == K.deliver:
            return self.deliver(w, vstart, i, n, s, g)
        if kind == K.pickup:
            return self.pickup(w, vstart, i, n, s, g)
        if kind == K.collect_water:
            j = i
            if j < n and w[j] in {"at", "from", "in", "up", "out"}:
                np = self.np(w, j + 1, n)
                j = np.end if np is not None else j + 1
            return self.make(kind, [NP(cls="water")], s, g, vstart), j
        while i < n and (w[i] in {"up", "out", "off", "down", "around", "round"} or (
                w[i] in {"along", "across", "over", "through", "past", "alongside"} and kind in (K.patrol, K.scan)) or (
                w[i] in {"along", "across", "through"} and kind == K.inspect and w[i - 1] in {"look", "looking"})):
            i += 1  # "patrol along the lake", "sweep across the field": the route is the object
        if i + 1 < n and w[i] in {"whether", "if", "that"} and kind in (K.inspect, K.scan, K.visit, K.photograph) and (
                w[i + 1] in DETS or w[i + 1] in {"all", "every", "each", "any"}):
            i += 1  # "check whether the smoke detectors ... are on": what is checked is its subject
        if i < n and w[i] == "for" and kind in (K.scan, K.inspect, K.patrol):  # "scan for survivors in the underpass"
            i += 1
            kind = K.scan
        objs, j = self._objects(w, i, n)
        objs = [o for o in objs]
        if not objs:
            return [], max(j, i)
        ids = self.make(kind, objs, s, g, vstart)
        if kind == K.suppress and "water" in w[i:j] and not any(x.kind == K.collect_water for x in self.tasks):
            ids = self.make(K.collect_water, [NP(cls="water")], s, g, vstart) + ids
        return ids, j

    def noun_task(self, kind, w, i, n, s, g, start):
        nxt = w[i + 1] if i + 1 < n else None
        a = i
        while a > 0 and w[a - 1] not in STOP and w[a - 1] not in {"and", "then"} and w[a - 1] not in V.INSTRUMENTS:
            a -= 1
        before = self.np(w, a, i, post=False) if a < i and not any(x in V.TASK_NOUNS for x in w[a:i]) and not all(
            x.isdigit() or x in NUMBER_WORDS for x in w[a:i]) else None  # "two passes" counts passes, names nothing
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
                return self.make(kind, objs, s, g, start), j
            return [], i + 1
        if before is not None and before.cls and (nxt is None or nxt in STOP):
            k = i + 1
            while k + 1 < n and w[k] == ",":  # "Cliff survey, sectors 3-6, lidar": a list item that selects
                item = self.np(w, k + 1, n, post=False)
                if item is None or not item.words or singular(item.words[-1]) not in V.NON_ANCHORS | V.MEASURE_HEADS | {
                        "sector", "compartment"} or not any(q.startswith("index:") for q in item.qualifiers):
                    break
                before.qualifiers.extend(q for q in item.qualifiers if q.startswith("index:"))
                k = item.end
            return self.make(kind, [before], s, g, start), k
        return [], i + 1

    def deliver(self, w, vstart, i, n, s, g):
        while i < n and w[i] in {"off", "down", "up", "back", "over"}:
            i += 1
        ce = self._clause_end(w, i, n)
        d = next((k for k in range(i, ce) if w[k] in {"to", "onto", "into", "towards", "toward"} and not (
            0 < k < n - 1 and w[k - 1].isdigit() and w[k + 1].isdigit())), None)  # "grid 23 to 41" is a range
        f = _first(w, {"from"}, i, d if d is not None else ce)
        comma = _first(w, {","}, i, d if d is not None else ce)
        with_ = _first(w, {"with", "at", "on", "onto", "beside", "near", "in", "inside"}, i, ce) if d is None else None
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
        if dest is None and item is not None and item.cls not in (None, "person", "water", "fire") and (
                any(c == "person" for c, _ in self.mentions) or any(x.np.cls == "person" for x in self.tasks)):
            dest = NP(cls="person", end=ce)  # "A hiker is stuck on the ledge. Drop a radio.": to the one in need
        if dest is None or dest.cls is None:
            return [], ce
        dest = NP(cls=dest.cls, count=dest.count, qualifiers=dest.qualifiers) if dest.pronoun else dest
        if dest.cls == "fire":  # "drop (water) on the fire": suppression, not a delivery
            return self.make(K.suppress, [dest], s, g, vstart), ce
        ids: list[int] = []
        pickup = None
        if source is not None and source.cls:
            pickup = self.make(K.pickup, [NP(cls="box", count=item.count if item else None)], s, g, vstart)[0]
            ids.append(pickup)
        else:
            paired = {x.pair for x in self.tasks if x.pair is not None}
            free = [k for k, x in enumerate(self.tasks) if x.kind == K.pickup and k not in paired]
            pickup = free[-1] if free else None
        ids += self.make(K.deliver, [dest], s, g, vstart)
        self.tasks[ids[-1]].pair = pickup
        if item is not None and item.cls is not None and not item.pronoun:
            self.tasks[ids[-1]].item = item
        return ids, ce

    def pickup(self, w, vstart, i, n, s, g):
        while i < n and w[i] in {"up", "off"}:
            i += 1
        ce = self._clause_end(w, i, n)
        d = _first(w, {"to", "onto", "into"}, i, ce)
        f = _first(w, {"from", "at"}, i, d if d is not None else ce)
        comma = _first(w, {","}, i, d if d is not None else ce)
        limit = min(x for x in (f, d, comma, ce) if x is not None)
        item = self.np(w, i, limit) if i < limit else None
        if item is not None and item.cls is None and item.pronoun in {"it", "them", "one", "ones"}:
            item = NP(cls="box", pronoun=item.pronoun, end=item.end)  # "can you fetch it and drop it at the office"
        if item is None or item.cls is None:
            return [], ce
        if item.cls == "water":
            return self.make(K.collect_water, [NP(cls="water")], s, g, vstart), ce
        carried = "uav" if item.cls == "uav" else "box"  # CONVENTIONS.md: a carried thing is a box; a drone is a uav
        ids = self.make(K.pickup, [NP(cls=carried, count=item.count, qualifiers=list(item.qualifiers))], s, g, vstart)
        if d is not None:  # "pick up the crates near the door": which crates stays with them
            dest = self.np(w, d + 1, ce)
            if dest is not None and dest.cls:
                ids += self.make(K.deliver, [dest], s, g, vstart)
                self.tasks[ids[-1]].pair = ids[0]
        return ids, ce

    def _targets(self, pos, made, what, prev):
        if not made:
            if what == "priority" and not prev:
                self.carried_priority.append(pos)  # "Urgent: a cyclist has crashed. Find him ...": the next tasks
            return list(prev)  # "Only if you have time though.": the previous sentence's tasks
        starts = sorted({self.tasks[k].start for k in made})
        if what == "optional":
            later = [x for x in starts if x > pos]
            chosen = later[0] if later else starts[-1]
        else:
            before = [x for x in starts if x <= pos]
            chosen = before[-1] if before else starts[0]
        return [k for k in made if self.tasks[k].start == chosen]

    def _instruments(self, w, made, prev):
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
