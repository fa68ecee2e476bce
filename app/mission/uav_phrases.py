"""UAV phrases and standoffs of mission language: who flies a task ('with the two camera UAVs',
'BigDrone_1') and how far from its target it stays ('from 3 m away').

Pure functions over token lists (lower-case words), like :mod:`.phrases`.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from app.mission import lexicon
from app.mission.phrases import match_phrase, word_number


@dataclass
class UAVPhrase:
    """'with the two camera-and-indicator UAVs', 'the heavy UAV should', 'BigDrone_1'."""

    capabilities: list[str]
    uavs: list[str]
    subject: bool  # it names who does the *next* clause
    text: str


def find_uav_phrases(words: list[str], originals: list[str]) -> list[tuple[int, int, UAVPhrase]]:
    """Spans [start, end) of UAV phrases, left to right, non-overlapping."""
    spans: list[tuple[int, int, UAVPhrase]] = []
    j = 0
    while j < len(words):
        w = words[j]
        named = _uav_id(originals[j])
        if w not in lexicon.UAV_NOUNS and not named:
            j += 1
            continue
        caps: list[str] = []
        uavs = [originals[j]] if named else []
        start = j
        k = j - 1
        while k >= 0 and (words[k] in lexicon.CAPABILITY_WORDS or words[k] in lexicon.UAV_PHRASE_NEUTRAL or word_number(words[k])
                          or _uav_id(originals[k])):
            k -= 1
        start = k + 1
        while start < j and words[start] in {"and", ","}:
            start += 1
        if spans and start < spans[-1][1]:
            start = spans[-1][1]
        for m in range(start, j):
            caps.extend(lexicon.CAPABILITY_WORDS.get(words[m], ()))
            if _uav_id(originals[m]):
                uavs.append(originals[m])
        lead = start > 0 and words[start - 1] in lexicon.UAV_PHRASE_LEAD
        if lead:
            start -= 1
        end = j + 1
        # forward: "drones equipped with cameras", "UAVs carrying water tanks"
        fw = match_phrase(words, end, {("with",), ("equipped", "with"), ("fitted", "with"), ("carrying",),
                                       ("that", "have"), ("having",), ("that", "carry"), ("which", "have")}, 3)
        if fw:
            m = end + fw
            got = []
            while m < len(words) and (words[m] in lexicon.CAPABILITY_WORDS or words[m] in {"and", ",", "a", "an", "kit",
                                                                                     "kits", "the"}):
                got.extend(lexicon.CAPABILITY_WORDS.get(words[m], ()))
                m += 1
            if got:
                caps.extend(got)
                end = m
        tail = match_phrase(words, end, set(lexicon.UAV_PHRASE_TAIL), 2)
        subject = (not lead and start == 0) or tail > 0 or (lead and words[start] in {
            "have", "send", "let", "assign", "task", "deploy", "dispatch", "get", "use", "employ", "utilise", "utilize"})
        if lead and words[start] in {"with", "using", "by", "via", "on"} and tail and words[end] == "to":
            subject = False  # "with the heavy UAV to the office": a destination follows, not a clause
            tail = 0
        end += tail
        spans.append((start, end, UAVPhrase(sorted(set(caps)), uavs, subject, " ".join(originals[start:end]))))
        j = end
    return spans


def _uav_id(original: str) -> bool:
    """A fleet id as written in missions: BigDrone_3, SmallDrone_2, UAV_1, uav-4."""
    low = original.lower()
    return any(low.startswith(p) for p in ("bigdrone", "smalldrone", "drone_", "uav_", "uav-")) and any(
        c.isdigit() for c in low
    )


STANDOFF_FILLER = frozenset({
    "from", "at", "with", "keeping", "keep", "maintain", "maintaining", "a", "an", "of", "the", "safe", "small",
    "standoff", "stand", "off", "distance", "away", "afar", "least", "position", "point", "range", "some", "short",
})


def find_standoff(words: Sequence[str], default_m: float) -> tuple[int, int, float] | None:
    """A standoff phrase ('from a standoff distance', 'from 3 m away', 'at a 2 m standoff'): (start, end, metres)."""
    for k, w in enumerate(words):
        if w not in lexicon.STANDOFF_WORDS:
            continue
        start = end = k
        while start > 0 and (words[start - 1] in STANDOFF_FILLER or words[start - 1] in lexicon.LENGTH_UNITS
                             or _is_float(words[start - 1])):
            start -= 1
        while end + 1 < len(words) and (words[end + 1] in STANDOFF_FILLER or words[end + 1] in lexicon.LENGTH_UNITS
                                        or _is_float(words[end + 1])):
            end += 1
        span = words[start : end + 1]
        if w in {"away", "distance"} and not any(_is_float(x) for x in span) and not {"standoff", "afar", "from"} & set(
            span
        ):
            continue
        metres = default_m
        for a, b in zip(span, [*span[1:], ""]):
            if _is_float(a):
                metres = float(a) * lexicon.LENGTH_UNITS.get(b, 1.0)
        return start, end + 1, metres
    return None


def _is_float(word: str) -> bool:
    try:
        float(word)
    except ValueError:
        return False
    return True
