"""A task card (:mod:`.cards`) read into one mission: each item read alone by the ordinary readers, then the order,
the pairs and the notes that the card's layout gives (labels, priority, optional and standoff columns) set on the
tasks the item was read into. An item that cannot be read does not make the card fail: it is reported with its
words and the card flies without it; only a card none of whose items can be read is refused."""

from __future__ import annotations

from collections.abc import Callable

from app.domain.mission import MissionSpec, TaskSpec
from app.domain.tasks import TaskKind
from app.errors import GroundingError
from app.mission.cards import Card
from app.mission.reader_phrases import Reading

#: how one text is read (``RulesInterpreter.read``): text, scene_classes=..., existing_ids=... -> Reading
Reader = Callable[..., Reading]


def _read_item(read: Reader, texts: list[str], scene_classes, existing_ids) -> tuple[Reading | None, GroundingError | None]:
    """The first of an item's readings (its whole words, then its words without the notes) that reads."""
    first: GroundingError | None = None
    for text in texts:
        try:
            return read(text, scene_classes=scene_classes, existing_ids=existing_ids), None
        except GroundingError as exc:
            first = first or exc
    return None, first


def read_card(read: Reader, card: Card, scene_classes, existing_ids) -> Reading:
    """A task card: each item read alone, as the sentence it abbreviates (an item's words never bind another
    item's: "inspect hook block" after "scan stockpiles" is the hook block), then the order between items set
    from their labels ("after 1", "found in [2]"): an item starts unordered unless it names the item it follows,
    and a task after a pair follows both. A load and its use in the items that follow pair as in prose (a
    pickup with the next delivery, water with the next suppression). The notes that are no item (avoid zones,
    the end of the flight) are read with the items. A column the layout marks (priority, optional, standoff) is
    set on the item's tasks."""
    warnings = [f"ignored {r!r} (a work order's reference)" for r in card.references]
    warnings.append(f"read a task card of {len(card.items)} items, one task to a line")
    tasks: list[TaskSpec] = []
    of_item: list[list[str]] = []
    taken = set(existing_ids)
    refused: list[GroundingError] = []
    for item in card.items:
        alone, error = _read_item(read, [item.text, *item.fallbacks], scene_classes, existing_ids)
        if alone is None:
            refused.append(error)
            warnings.append(f"could not read the card line {item.source!r}: {error}")
            of_item.append([])
            continue
        warnings.extend(alone.warnings)
        rename: dict[str, str] = {}
        for task in alone.spec.tasks:
            new, n = task.id, 2
            while new in taken:
                new, n = f"{task.id}_{n}", n + 1
            rename[task.id] = new
            taken.add(new)
        for task in alone.spec.tasks:
            update = {"id": rename[task.id], "after": [rename.get(a, a) for a in task.after],
                      "pair_with": rename.get(task.pair_with, task.pair_with) if task.pair_with else None}
            if item.priority is not None and not task.priority:
                update["priority"] = item.priority
            if item.optional:
                update["required"] = False
            if item.standoff is not None and task.standoff_m is None:
                update["standoff_m"] = item.standoff
            tasks.append(task.model_copy(update=update))
        of_item.append([rename[t.id] for t in alone.spec.tasks])
    if not tasks:
        raise refused[0]
    by_id = {t.id: t for t in tasks}
    update: dict[str, dict] = {}
    partner = {t.id: t.pair_with for t in tasks if t.pair_with} | {t.pair_with: t.id for t in tasks if t.pair_with}
    loads = {TaskKind.deliver: TaskKind.pickup, TaskKind.suppress: TaskKind.collect_water}
    for k in range(len(card.items)):
        for tid in of_item[k]:
            load = loads.get(by_id[tid].kind)
            if load is None or tid in partner or any(by_id[f].kind == load for f in of_item[k]):
                continue
            before = [f for ids in of_item[:k] for f in ids if by_id[f].kind == load and f not in partner]
            if before:
                update.setdefault(tid, {})["pair_with"] = before[-1]
                partner[tid], partner[before[-1]] = before[-1], tid
    for k, item in enumerate(card.items):
        follows: list[str] = []
        for ref in item.refs:
            earlier = card.resolve(ref)
            if earlier is None or earlier is item:
                continue
            for tid in of_item[earlier.ordinal - 1]:
                follows += [tid] + ([partner[tid]] if tid in partner else [])
        for tid in of_item[k]:
            after = list(dict.fromkeys(by_id[tid].after + [f for f in follows if f not in of_item[k]]))
            if after != by_id[tid].after:
                update.setdefault(tid, {})["after"] = after
    tasks = [t.model_copy(update=update[t.id]) if t.id in update else t for t in tasks]
    avoid, home = [], True
    sentences = card.sentences()
    notes = sentences[len(card.items):]
    if notes:
        read_items = [s for s, ids in zip(sentences, of_item) if ids]
        for text in (" ".join([*read_items, *notes]), " ".join([read_items[0], *notes])):
            try:
                whole = read(text, scene_classes=scene_classes, existing_ids=existing_ids).spec
            except GroundingError:
                continue
            avoid, home = list(whole.avoid), whole.return_home
            break
        else:  # some note cannot be read: each read alone with the first item, the ones that cannot named
            for note in notes:
                try:
                    alone = read(f"{read_items[0]} {note}", scene_classes=scene_classes,
                                 existing_ids=existing_ids).spec
                except GroundingError as exc:
                    warnings.append(f"could not read the card line {note!r}: {exc}")
                    continue
                avoid += [z for z in alone.avoid if z not in avoid]
                home = home and alone.return_home
    return Reading(MissionSpec(tasks=tasks, avoid=avoid, return_home=home), warnings)
