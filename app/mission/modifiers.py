"""One unit's body read lexically: what it says about the tasks besides their objects (priority,
optional, standoff [m], "in order", manner words, UAV phrases, sensor words on the item), and
its object phrases split at connectors.

Pure functions over tokens; the rules interpreter (:mod:`.rules`) grounds what they leave.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from app.mission import lexicon
from app.mission.phrases import match_phrase
from app.mission.segmentation import Unit
from app.mission.tokens import UAV_TOKEN, Tok
from app.mission.uav_phrases import find_standoff

#: sensor words on a task's item ("thermal imagery") and the capability each needs
MODIFIER_CAPABILITIES = {"thermal": "thermal_camera", "infrared": "thermal_camera", "lidar": "scanner"}


@dataclass
class UnitModifiers:
    rest: list[Tok]  # the body's tokens no modifier claimed: the objects
    priority: int
    required: bool
    standoff_m: float | None
    in_order: bool
    capabilities: set[str]
    uavs: list[str]


def read_modifiers(unit: Unit, body: Sequence[Tok], default_standoff_m: float) -> UnitModifiers:
    """The modifiers of ``unit`` found in ``body`` (its tokens, separable particles removed)."""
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
    found = find_standoff(words, default_standoff_m)
    if found:
        a, b, standoff = found
        used[a:b] = [True] * (b - a)
    k = 0
    while k < len(words):
        if used[k]:
            k += 1
            continue
        for table in (lexicon.PRIORITY, lexicon.OPTIONAL):
            n = match_phrase(words, k, table, 6)
            if n and words[k] == "first" and n == 1 and (
                    (k + 1 < len(words) and words[k + 1] == "aid") or (k and words[k - 1] in {"the", "a", "an"})):
                n = 0  # "a first-aid kit", "the first row": a noun's modifier, not a priority
            if n and not any(used[k : k + n]):
                value = table[tuple(words[k : k + n])]
                if table is lexicon.PRIORITY:
                    priority = max(priority, value)
                else:
                    required = value
                used[k : k + n] = [True] * n
                break
        else:
            n = match_phrase(words, k, set(lexicon.IN_ORDER), 6)
            if n:
                in_order = True
                used[k : k + n] = [True] * n
            elif words[k] in lexicon.MANNER or words[k] in lexicon.ORDERED_ADJECTIVES:
                used[k] = True
        k += 1
    caps |= {MODIFIER_CAPABILITIES[w] for w in unit.item if w in MODIFIER_CAPABILITIES}
    rest = [t for t, u in zip(body, used) if not u]
    return UnitModifiers(rest=rest, priority=priority, required=required, standoff_m=standoff, in_order=in_order,
                         capabilities=caps, uavs=uavs)


def object_segments(toks: Sequence[Tok]) -> list[tuple[str, list[Tok]]]:
    """Split a body into object phrases at connectors ('the crop field and vegetation'), each with
    its relation to the one before."""
    segments: list[tuple[str, list[Tok]]] = []
    words = [t.word for t in toks]
    relation, current, i = lexicon.AND, [], 0
    while i < len(toks):
        n = match_phrase(words, i, lexicon.CONNECTORS, 4)
        if n and match_phrase(words, i, lexicon.STRICT_SPATIAL, 4) > n:  # "next to the barn": a place, not "next"
            n = 0
        if n and words[i : i + n] != ["first"] and current:
            segments.append((relation, current))
            rel = lexicon.CONNECTORS[tuple(words[i : i + n])]
            relation, current = rel, []
            i += n
            continue
        if n and not current:
            rel = lexicon.CONNECTORS[tuple(words[i : i + n])]
            relation = rel if rel != lexicon.AND else relation
            i += n
            continue
        current.append(toks[i])
        i += 1
    if current:
        segments.append((relation, current))
    return segments
