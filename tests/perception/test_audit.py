"""The semantic audit: fragments merge, duplicates go, regions may contain objects."""

from __future__ import annotations

import numpy as np

from app.domain.masks import object_mask
from app.perception.audit import audit, merge_fragments
from app.perception.instances import Instance, to_semantic_map

MPP = 0.1


def rect(label: str, x0: int, y0: int, x1: int, y1: int, score: float = 0.9, shape=(200, 200)) -> Instance:
    mask = np.zeros(shape, bool)
    mask[y0:y1, x0:x1] = True
    return Instance.from_full_mask(label, mask, score)


def test_debris_fragments_within_the_gap_become_one_object():
    """Ten pebbles 4 px (0.4 m) apart, debris merge gap 1 m: one instance covering them all."""
    pieces = [rect("rubble", 10 + 9 * k, 10, 15 + 9 * k, 15) for k in range(10)]
    kept = audit(pieces, meters_per_pixel=MPP)
    assert len(kept) == 1 and kept[0].label == "debris"
    assert kept[0].bbox == (10, 10, 96, 15) and kept[0].attributes["fragments"] == 10


def test_distant_clusters_stay_apart():
    pieces = [rect("debris", 10, 10, 20, 20), rect("debris", 12, 22, 20, 30), rect("debris", 150, 150, 160, 160)]
    assert len(merge_fragments(pieces, meters_per_pixel=MPP)) == 2


def test_objects_are_not_merged_by_proximity():
    """Two cars parked 0.2 m apart are two cars."""
    cars = [rect("car", 10, 10, 30, 50), rect("car", 32, 10, 52, 50)]
    assert len(audit(cars, meters_per_pixel=MPP)) == 2


def test_duplicates_and_spurious_instances_are_dropped():
    kept = audit(
        [rect("vehicle", 10, 10, 30, 50, 0.9), rect("tree", 11, 11, 30, 50, 0.5),  # duplicate, lower score
         rect("person", 100, 100, 101, 101, 0.9),  # 0.01 m^2: implausibly small
         rect("building", 150, 150, 190, 190, 0.1)],  # below min score
        meters_per_pixel=MPP,
    )
    assert [k.label for k in kept] == ["vehicle"]


def test_regions_may_contain_objects_and_inventory_limits_labels():
    kept = audit([rect("road", 0, 0, 200, 40), rect("car", 10, 10, 30, 30), rect("rack", 50, 50, 70, 70)],
                 meters_per_pixel=MPP, classes=["road", "vehicle"])
    assert sorted(k.label for k in kept) == ["road", "vehicle"]


def test_semantic_map_round_trips_masks_and_centroids():
    inst = rect("tree", 20, 40, 30, 60)
    smap = to_semantic_map([inst], shape=(200, 200), meters_per_pixel=MPP)
    obj = smap.objects[0]
    assert obj.id == "tree_1" and obj.bbox == (20.0, 40.0, 30.0, 60.0)
    assert obj.centroid == (2.5, 5.0)  # pixel-centre convention: (25 px, 50 px) * 0.1 m
    assert np.array_equal(object_mask(obj, (200, 200)), inst.full_mask((200, 200)))
