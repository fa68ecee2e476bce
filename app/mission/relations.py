"""Relations between drafted tasks: precedence from connectors, same-UAV pairs (pickup -> deliver,
collect water -> suppress), and the order a pair imposes on what comes before and after it.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

from app.domain.tasks import TaskKind
from app.mission import lexicon
from app.mission.phrases import NounPhrase, singular

#: the kinds whose leaves open a same-UAV pair, and the kind they pair with
PAIRS = {TaskKind.suppress: TaskKind.collect_water, TaskKind.deliver: TaskKind.pickup}


@dataclass
class Draft:
    """A task as the parse drafts it; ``after`` and ``pair_with`` index other drafts."""

    kind: TaskKind
    phrase: NounPhrase | None
    unit: int
    item: str | None = None
    source_phrase: NounPhrase | None = None  # where a delivered item is picked up from
    capabilities: set[str] = field(default_factory=set)
    uavs: list[str] = field(default_factory=list)
    priority: int = 0
    required: bool = True
    standoff_m: float | None = None
    after: set[int] = field(default_factory=set)
    pair_with: int | None = None
    np_item: NounPhrase | None = None  # what a delivery carries, as written
    text: str = ""
    id: str = ""


def order_by_connectors(drafts: list[Draft], entries: list[tuple[str, list[int], bool]]) -> None:
    """Precedence from connectors: 'then'/'before' start a group after the current one, 'after'
    one before it; 'and' joins the current group and inherits its constraints."""
    groups: list[dict[str, list[int]]] = []  # members, preds (ids before), succs (ids after)
    previous_ids: list[int] = []
    for relation, ids, _sentence_start in entries:
        if len(ids) == 1 and len(previous_ids) == 1:
            a, b = drafts[previous_ids[0]].kind, drafts[ids[0]].kind
            if PAIRS.get(b) == a or PAIRS.get(a) == b:
                relation = lexicon.AND  # "pick up X and then deliver it": the pair orders them, nothing else
        previous_ids = ids
        if groups and relation != lexicon.AND:
            last = groups[-1]
            if relation == lexicon.SEQ:
                groups.append({"members": [], "preds": list(last["members"]), "succs": []})
            else:
                groups.append({"members": [], "preds": [], "succs": list(last["members"])})
        elif not groups:
            groups.append({"members": [], "preds": [], "succs": []})
        group = groups[-1]
        for d in ids:
            group["members"].append(d)
            drafts[d].after.update(group["preds"])
            for later in group["succs"]:
                drafts[later].after.add(d)

def _anchor(phrase: NounPhrase) -> str:
    """The source as written ("near:site_office"): grounding finds the object called so among its class."""
    raw = phrase.raw if phrase.raw and phrase.raw != "position" else phrase.cls
    words = raw.split("_")
    return "_".join([*words[:-1], singular(words[-1])])


def pair_up(drafts: list[Draft], pickable: Callable[[NounPhrase], bool]) -> None:
    """Each delivery pairs with a pickup the words state (drafting one only where they name a source: "from the
    depot"), each suppression with a water collection; the pair orders its halves, so precedence between them goes.
    A delivery whose words name no source stays a delivery alone (CONVENTIONS.md, session 7): grounding, which
    knows the map, takes the load from a matching object there or has it loaded at home
    (:func:`app.mission.grounding.draft_pickups`)."""
    for k, d in enumerate(drafts):
        first_kind = PAIRS.get(d.kind)
        if first_kind is None:
            continue
        item_np = d.np_item
        if d.kind == TaskKind.deliver:
            candidates = [j for j, o in enumerate(drafts) if o.kind == first_kind and o.pair_with is None
                          and not any(x.pair_with == j for x in drafts)]
            mine = None
            if candidates:
                mine = min(candidates, key=lambda j: abs(j - k))
            elif d.source_phrase is not None and d.source_phrase.cls:
                # "the hard hats from the container": the carried thing (a box unless it is a listed class that can be
                # carried, a drone), near the source; grounding takes the source itself when the map lacks the thing
                named = item_np is not None and not item_np.pronoun and item_np.cls is not None
                phrase = NounPhrase(cls=item_np.cls if named and pickable(item_np) else "box",
                                    raw=item_np.raw if named else "box", count=item_np.count if named else None,
                                    qualifiers=[*(item_np.qualifiers if named else []), f"near:{_anchor(d.source_phrase)}"])
                drafts.append(Draft(kind=TaskKind.pickup, phrase=phrase, unit=d.unit, capabilities=set(d.capabilities),
                                    uavs=list(d.uavs), priority=d.priority, required=d.required, text=d.text,
                                    after=set(d.after)))
                mine = len(drafts) - 1
            if mine is None:
                continue
            d.pair_with = mine
            if d.item is None and drafts[mine].phrase is not None:
                d.item = drafts[mine].phrase.raw.replace("_", " ")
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


def order_around_pairs(drafts: list[Draft]) -> None:
    """A pair is one coupled job: what follows its second half follows its first too ("transfer the crate
    ..., then photograph the racks"), and what precedes its first half precedes its second."""
    for k, second in enumerate(drafts):
        if second.pair_with is None:
            continue
        first_id, first = second.pair_with, drafts[second.pair_with]
        for j, other in enumerate(drafts):
            if k in other.after and j != first_id and j not in first.after:
                other.after.add(first_id)
        second.after |= {j for j in first.after if j != k and k not in drafts[j].after}
