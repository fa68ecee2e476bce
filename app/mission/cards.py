"""Task cards: a work order written one item to a line (or one item to a "|"-separated segment).

Every writer of work orders invents a notation of their own, but the shapes repeat: a title line with a
reference ("SAR TASKING 44-B", "PV O&M TICKET 3310"), then one task per line behind a label of some kind ("1)",
"[2]", "#3", "A.", "T1", "Task B:", "ITEM 2", "STEP 3", "PHASE 1:", "- ", "> ", "[ ] 1", "01 |"), the task
written as a verb and its object with notes after a colon, a dash or in columns ("INSPECT | hook block | zoom,
standoff 5 m", "DELIVER: picking bins -> crew", "IR inspection - trackers T20..T35"), an order between items by
their labels ("after 1", "(after T2)", "after item 1", "after #1", "after 1 & 2", "found in [1]", "after scan"),
and lines of the form "KEY: value" for the zones to avoid ("NFZ:", "NO-FLY:", "AVOID:", "constraints:") and the
end of the flight ("RTB", "Return: base", "End: land at Gate 2 pad"). This module reads that layout only: each
item becomes one sentence in words, the order between items is kept by label, and the sentences are read by the
ordinary readers (:mod:`.rules`). Nothing here knows a writer's words for things.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field

from app.mission import lexicon
from app.mission.naming import normalise_label
from app.mission.phrases import singular

#: a label opening an item line: "1)", "1.", "(1)", "[1]", "#1", "A.", "A:", "T1", "Task A:", "ITEM 1", "STEP 2",
#: "PHASE 3:", "01 |", a bullet ("-", ">", "*", "•") and a checkbox "[ ]" before any of them
_LABEL = re.compile(
    r"^\s*(?:[-*•>]\s+|\[\s?\]\s*)?"
    r"(?:\[(?P<br>\w{1,3})\]|\((?P<pa>\w{1,3})\)|#\s?(?P<ha>\d{1,3})"
    r"|(?P<wd>item|step|task|phase|job|no\.?|line|stage|op)\s*(?P<wn>[A-Za-z]?\d{1,3}\b|(?<=\s)[A-Za-z]\b)"
    r"|(?P<tn>T\d{1,2})\b|(?P<nu>\d{1,3})(?:[.)]|\b)|(?P<le>[A-Ha-h])[.):])"
    r"\s*[:.)|-]?\s*", re.IGNORECASE)
_BULLET = re.compile(r"^\s*(?:[-*•>]|\[\s?\])\s+")
#: "KEY: value" lines that say what to avoid or how the flight ends
_AVOID_KEY = re.compile(r"^\s*(?:no[- ]?fly(?:\s+zones?)?|nfz|avoid(?:ance)?|keep[- ]out|exclusions?|hazards?|"
                        r"restrictions?|constraints?)\s*[:=-]\s*", re.IGNORECASE)
_END_KEY = re.compile(r"^\s*(?:return|rtb|rth|end|finish|recovery|recover|home|on completion|after completion|"
                      r"completion)\s*[:=-]\s*", re.IGNORECASE)
_NONE = re.compile(r"^\s*(?:none|nil|n/?a|-)\s*[.;]?\s*", re.IGNORECASE)
_YES = re.compile(r"^\s*(?:yes|y|true|base|home(?:\s+\w+)?|dock|launch(?:\s+\w+)?|pad|on completion)\s*[.;]?\s*$",
                  re.IGNORECASE)
#: an order between items by label, with its brackets: "(after 1)", "after item 1", "after #1", "after T2",
#: "after 1 & 2", "after phase 1", "after step 2", "after A", "after visit"
_REF = r"(?:(?:item|step|task|phase|job|line|stage|no\.?)\s*)?(?:#\s?|\[)?(?:[A-Za-z]?\d{1,3}|[A-Za-z]{1,10})\]?"
_AFTER = re.compile(rf"[,;]?\s*\(?\s*\b(?:only\s+)?after\s+(?P<refs>{_REF}(?:\s*(?:&|and|,|\+|/)\s*{_REF})*)"
                    rf"(?=\s*[),;]|\s*$)\s*\)?", re.IGNORECASE)
#: "found in [1]", "located in 2", "from [1]": the things an earlier item found, so this item comes after it
_FOUND_IN = re.compile(r"\s*\b(?:found|located|identified|flagged|seen|detected)\s+(?:in|by|during)\s+"
                       rf"(?P<refs>{_REF})(?=\s*[),;]|\s*$)", re.IGNORECASE)
#: "(same a/c as T1)", "(same drone)", "same unit", "same aircraft": one UAV for both (a pair with the load before)
_SAME_UAV = re.compile(r"[,;]?\s*\b(?:same|one|single)\s+(?:a/c|ac|aircraft|drone|uav|unit|airframe|platform|asset|"
                       r"vehicle|ship)(?:\s+as\s+\S+)?", re.IGNORECASE)
#: "same berths", "same section", "same zone": the place of the item before, said again
_SAME_PLACE = re.compile(r"[,;]\s*same\s+[A-Za-z]+\b(?:\s+[A-Za-z]+\b)?(?=\s*[,;)]|\s*$)", re.IGNORECASE)
#: a column note that makes the task optional: one of the lexicon's optional phrases, or a card's shorthand
_OPTIONAL_NOTES = frozenset(p.strip("()") for p, required in lexicon.OPTIONAL_PHRASES.items() if not required) | {
    "if time", "if able", "low priority"}
#: a parenthesis that is a note on the task, said as a clause of it: a priority, an optional mark, a standoff
_NOTE_BRACKET = re.compile(r"\s*\(([^()]*\b(?:priority|urgent|asap|optional|if time|if possible|standoff|"
                           r"\d+\s?m)\b[^()]*)\)\s*,?", re.IGNORECASE)
#: a range of ids written before the noun it selects: "PATROL J13-J15 carriageway", "INSPECT 3-6 bays"
_RANGE_FIRST = re.compile(r"^(\s*[A-Za-z]+\s+)([A-Z]{0,2}\d{1,4}\s*(?:-|–|to)\s*[A-Z]{0,2}\d{1,4})\s+([a-z][a-z-]*\b)")
#: "hotspots x4", "missing walkers x2": a count written after the things
_MULTIPLIER = re.compile(r"\s+[x×](\d{1,3})\b")
_NP_STOP = frozenset({"for", "of", "to", "at", "in", "on", "with", "from", "the", "a", "an", "and", "by", "near"})
_TASK_WORDS = frozenset(lexicon.VERBS) | frozenset(lexicon.TASK_NOUNS)


def _key(label: str) -> str:
    """"#01", "[1]", "item 1", "T1" -> one spelling of the label: "1", "t1"; a letter in lower case."""
    label = re.sub(r"^(?:item|step|task|phase|job|line|stage|no\.?)\s*", "", label.strip().strip("#[]() "),
                   flags=re.IGNORECASE)
    label = label.lower().strip("#[]() ")
    return label.lstrip("0") or label


@dataclass
class Item:
    """One task line: its label, its place among the items, its words and the items it comes after."""

    label: str | None
    ordinal: int
    text: str
    refs: list[str] = field(default_factory=list)
    same_uav: bool = False


@dataclass
class Card:
    """A task card read as its items, the lines that are not items (avoid zones, the end of the flight), and
    the title dropped as a reference."""

    items: list[Item]
    tail: list[str]
    references: list[str]

    def sentences(self) -> list[str]:
        return [_sentence(i.text) for i in self.items] + [_sentence(t) for t in self.tail]

    def resolve(self, ref: str) -> Item | None:
        """The item a reference names: by label, else by its place ("after 1" over bullets), else by the task word
        it opens with ("after scan", "after visit")."""
        ref = _key(ref)
        for item in self.items:
            if item.label is not None and _key(item.label) == ref:
                return item
        if ref.isdigit() and all(i.label is None or not _key(i.label).isdigit() for i in self.items):
            n = int(ref)
            return self.items[n - 1] if 0 < n <= len(self.items) else None
        for item in self.items:
            first = re.findall(r"[a-z]+", item.text.lower())
            if any(w == ref or w.startswith(ref) and len(ref) >= 4 for w in first[:3]):
                return item
        return None


#: a line that states an order over labels: "B after A", "(a) before (b)", "seq T1>T2>T3", "Order: 1 > 3", "T1>T2"
_LBL = r"(?:\(?[A-Za-z]?\d{1,2}\)?|\(?[A-Ha-h]\)?|(?:task|item|step)\s+\w{1,3})"
_PAIR_ORDER = re.compile(rf"^\s*({_LBL})\s+(after|before)\s+({_LBL})\s*[.;]?\s*$", re.IGNORECASE)
_CHAIN_ORDER = re.compile(rf"^\s*(?:(?:seq(?:uence)?|order)\s*:?\s*)?({_LBL}(?:\s*(?:>|->|,|then)\s*{_LBL})+)\s*[.;]?\s*$",
                          re.IGNORECASE)


def _stated_order(line: str) -> list[tuple[str, str]] | None:
    """(earlier, later) label pairs of a line that only states an order, or None."""
    m = _PAIR_ORDER.match(line)
    if m:
        first, second = (m.group(3), m.group(1)) if m.group(2).lower() == "after" else (m.group(1), m.group(3))
        return [(first.strip("() "), second.strip("() "))]
    m = _CHAIN_ORDER.match(line)
    if m:
        steps = [x.strip("() ") for x in re.split(r"\s*(?:>|->|,|then)\s*", m.group(1)) if x.strip()]
        return list(zip(steps, steps[1:]))
    return None


def _sentence(text: str) -> str:
    text = text.strip().rstrip(";,")
    return text if text.endswith((".", "!", "?")) else f"{text}."


def _task_word(word: str) -> bool:
    w = word.lower().strip(":,.()-")
    return w in _TASK_WORDS or w.removesuffix("s") in _TASK_WORDS or w == "photo"


def _opens_task(text: str) -> bool:
    """An item's words open with a task word, perhaps after an instrument ("IR SCAN nacelle", "THERMAL SCAN")."""
    words = re.findall(r"[A-Za-z][\w/-]*", text)[:3]
    return any(_task_word(w) for w in words)


def _columns(body: str) -> str:
    """"INSPECT | hook block | zoom, standoff 5 m" -> "INSPECT hook block, with zoom, standoff 5 m": columns of a
    table row in words. The first column that is a task word is the verb, the next the object, the rest notes."""
    cols = [c.strip() for c in body.split("|") if c.strip()]
    if len(cols) < 2:
        return body
    verb = next((k for k, c in enumerate(cols) if _opens_task(c) and len(c.split()) <= 3), None)
    if verb is None:
        return ", ".join(cols)
    out = [cols[verb]]
    if verb + 1 < len(cols):
        out.append(cols[verb + 1])
    text = " ".join(out)
    for note in cols[:verb] + cols[verb + 2:]:
        text += f", {_note(note)}"
    return text


def _note(note: str) -> str:
    words = re.findall(r"[a-z0-9]+", note.lower())
    if " ".join(note.lower().strip().strip("()").split()) in _OPTIONAL_NOTES:
        return "if time permits"
    if words and all(w in lexicon.INSTRUMENTS or w in {"cam", "and"} for w in words):
        return f"with {note}"
    return note


def _dash_object(body: str) -> str:
    """"SCAN (lidar) - ballast shoulder", "IR inspection - trackers T20..T35", "TASK 1 INSPECT - RAS pump house roof":
    a dash or colon between the task word and its object. After a verb it goes; after a task noun it is "of"."""
    m = re.match(r"^([^:|]{1,40}?)\s*(?:\s-\s|:\s*|\s–\s)(?=\S)", body)
    if not m or not _opens_task(m.group(1)):
        return body
    head = m.group(1)
    sensors = [w for w in head.split()[1:] if w.lower() in lexicon.INSTRUMENTS]  # "SCAN multispectral: blocks 1-6"
    if sensors and _task_word(head.split()[0]):
        head = " ".join(w for w in head.split() if w not in sensors)
        return f"{head} {body[m.end():]} with {' and '.join(sensors)}"
    last = re.sub(r"\s*\([^)]*\)\s*$", "", head).split()[-1].lower() if head.split() else ""
    joint = " of " if last in lexicon.TASK_NOUNS and last not in lexicon.VERBS else " "
    return f"{head}{joint}{body[m.end():]}"


def _item_text(body: str) -> tuple[str, list[str], bool]:
    """The item's words as a sentence, the labels it comes after, and whether it says "the same UAV"."""
    refs: list[str] = []
    body = body.replace("->", " to ").replace("→", " to ").replace(" @ ", " at ").replace("@", " at ")
    body = re.sub(r"^\s*task\s*:\s*", "", body, flags=re.IGNORECASE)  # "- task: survey ..."
    same_uav = bool(_SAME_UAV.search(body))
    body = _SAME_UAV.sub("", body)
    body = re.sub(r"\(\s*[,;]?\s*", "(", body)
    body = re.sub(r"\(\s*\)|\((?![^()]*\))", "", body)  # what is left of "(same drone)", an unclosed "("
    for pattern in (_AFTER, _FOUND_IN):
        for m in pattern.finditer(body):
            refs.extend(r for r in re.split(r"\s*(?:&|and|,|\+|/)\s*", m.group("refs")) if r.strip())
        body = pattern.sub("", body)
    body = re.sub(r"(?<=\w)\(s\)", "s", body)  # "person(s)"
    body = re.sub(r"^\s*pick-?up\b", "pick up", body, flags=re.IGNORECASE)  # "PICKUP: sample crate"
    body = _columns(body)
    body = _SAME_PLACE.sub("", body)
    body = re.sub(r"\bsame\s+(?=[a-z])", "the ", body, flags=re.IGNORECASE)  # "to same persons"
    body = _NOTE_BRACKET.sub(lambda b: f", {b.group(1)},", body)  # "(top priority)", "(standoff 8m)", "(optional)"
    body = _dash_object(body)
    body = _RANGE_FIRST.sub(r"\1\3 \2", body)  # "PATROL J13-J15 carriageway": the range selects, the noun names
    body = re.sub(r"\b(\d+(?:\.\d+)?)m\b", r"\1 m", body)  # "standoff 8m", "30m"
    body = _sought(body)
    body = _multiplier(body)
    body = re.sub(r"\s+\+\s+", " and ", body)  # "VISIT + MARK located persons"
    body = re.sub(r",\s*(?:optional|if time)\s*(?=[,;]|$)", ", if time permits", body, flags=re.IGNORECASE)
    body = re.sub(r"\s{2,}", " ", body).strip(" ,;")
    return body, refs, same_uav


def _multiplier(body: str) -> str:
    """"SUPPRESS hotspots x4, sector C" -> "SUPPRESS 4 hotspots, sector C": the count goes before its noun phrase
    (the words back to a mark, a preposition or the task word)."""
    m = _MULTIPLIER.search(body)
    if m is None:
        return body
    words = body[:m.start()].split(" ")
    k = len(words)
    while k > 0 and re.fullmatch(r"[A-Za-z][\w-]*", words[k - 1]) and words[k - 1].lower() not in _NP_STOP and not (
            _task_word(words[k - 1]) and k - 1 <= 1):
        k -= 1
    if k == len(words):
        return body[:m.start()] + body[m.end():]
    return " ".join([*words[:k], m.group(1), *words[k:]]) + body[m.end():]


def _people(words: str) -> bool:
    return any(normalise_label(singular(w)) == "person" for w in re.findall(r"[a-z]+", words.lower()))


def _sought(body: str) -> str:
    """"SCAN quarry basin - target: persons, trapped", "scan (thermal) - Lower Marsh district, persons stranded",
    "THERMAL SCAN, Coire Dubh - missing walkers x2": in a search, a note after the place that names people is what
    is sought: "scan quarry basin for persons trapped"."""
    if _kind(body) != "scan" or re.search(r"\bfor\b", body, re.IGNORECASE):
        return body
    parts = re.split(r"\s+-\s+|\s*,\s*|\s*\btargets?\s*:\s*", body)
    for k, part in enumerate(parts[1:], 1):
        if _people(part):
            rest = [p for p in parts[k + 1:] if p.strip()]
            sought = " ".join([part, *rest]) if all(len(p.split()) == 1 for p in rest) else part
            place = [p for p in parts[:k] if p.strip()]
            tail = [p for p in rest if p not in sought.split()]
            return ", ".join([f"{' '.join(place)} for {sought}", *tail])
    return body


def _kind(body: str) -> str | None:
    for w in re.findall(r"[a-z]+", body.lower())[:3]:
        for form in (w, w.removesuffix("s")):
            if form in lexicon.VERBS:
                return lexicon.VERBS[form].value
            if form in lexicon.TASK_NOUNS:
                return lexicon.TASK_NOUNS[form].value
    return None


def _tail_line(line: str) -> str | None:
    """A line that is no item: an avoid list, the end of the flight, or another note read as it is."""
    m = _AVOID_KEY.match(line)
    if m:
        rest = line[m.end():]
        if _NONE.match(rest):
            rest = _NONE.sub("", rest, count=1).strip()
            return rest or None
        first = rest.split()[0].lower() if rest.split() else ""
        if first in {"stay", "keep", "avoid", "no", "do", "don't", "never"}:
            return rest
        return f"Avoid {rest}"
    m = _END_KEY.match(line)
    if m:
        rest = line[m.end():].strip()
        if not rest or _YES.match(rest):
            return "Return to base"
        if re.match(r"^\s*(?:no|n|false)\s*\.?\s*$", rest, re.IGNORECASE):
            return "Do not return"
        return rest
    return line


def task_card(text: str) -> Card | None:
    """The items of a work order laid out one to a line (or one to a " | " segment behind labels), or None when
    the text is not laid out so. At least two lines must be items with a task word."""
    lines = [ln.strip() for ln in text.splitlines() if ln.strip()]
    if len(lines) < 2:
        segments = [s.strip() for s in re.split(r"\s+\|\s+", text) if s.strip()]
        labelled = [s for s in segments if _LABEL.match(s) and not _BULLET.match(s) and _opens_task(_LABEL.sub("", s, 1))]
        if len(labelled) < 2:
            return None
        lines = segments
    items: list[Item] = []
    tail: list[str] = []
    references: list[str] = []
    marked = 0
    orders: list[tuple[str, str]] = []
    for k, line in enumerate(lines):
        stated = _stated_order(line)
        if stated and items:
            orders.extend(stated)
            continue
        m = _LABEL.match(line)
        label = None
        body = line
        if m and (m.end() < len(line)):
            label = next((m.group(g) for g in ("br", "pa", "ha", "wn", "tn", "nu", "le") if m.group(g)), None)
            body = line[m.end():]
        elif _BULLET.match(line):
            body = _BULLET.sub("", line, 1)
        if _AVOID_KEY.match(body) or _END_KEY.match(body):
            note = _tail_line(body)
            if note:
                tail.append(note)
            continue
        if not _opens_task(re.sub(r"^\s*task\s*:\s*", "", body, flags=re.IGNORECASE)) or (
                "|" in body and not any(_opens_task(c) and len(c.split()) <= 3 for c in body.split("|"))):
            if not items and not m and not _BULLET.match(line) or "|" in body:
                references.append(line)  # the title line, a table's header row
            else:
                tail.append(body)
            continue
        if not items and not m and not _BULLET.match(line) and k == 0 and len(lines) > 2 and re.search(r"\d", line):
            references.append(line)  # "SAR TASKING 44-B" may hold a task word ("TASKING") but is the title
            continue
        words, refs, same = _item_text(body)
        items.append(Item(label if m else None, len(items) + 1, words, refs, same))
        marked += bool(m or _BULLET.match(line))
    if len(items) < 2 or marked < 2:  # lines of prose are sentences, not a card
        return None
    card = Card(items, tail, references)
    for first, second in orders:
        later = card.resolve(second)
        if later is not None and card.resolve(first) is not None:
            later.refs.append(first)
    return card
