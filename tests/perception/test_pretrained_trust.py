"""The render route's trust signal: the route's map against the pretrained cue (app.perception.pretrained)."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import pytest

from app.domain.grid import OCCUPIED
from app.domain.semantic import SemanticMap
from app.perception.instances import Instance, to_semantic_map
from app.perception.occupancy import semantic_to_grid
from app.perception.pretrained import (
    CUE_BARS,
    TRUST_CORR,
    PretrainedHead,
    render_route_key,
    route_cue_agreement,
)

ROOT = Path(__file__).resolve().parents[2]
MPP, SHAPE = 0.25, (160, 160)
CELL_M = 2.0  # one cue cell is 8 x 8 pixels at 0.25 m/px


def _map(*blocks: tuple[str, slice, slice]) -> SemanticMap:
    insts = []
    for label, rows, cols in blocks:
        mask = np.zeros(SHAPE, bool)
        mask[rows, cols] = True
        insts.append(Instance.from_full_mask(label, mask, 0.9))
    return to_semantic_map(insts, shape=SHAPE, meters_per_pixel=MPP)


def _cells(*blocks: tuple[slice, slice, float], base: float = 0.05) -> np.ndarray:
    """A (20, 20) cue cell grid of P(obstacle): ``base`` with the blocks (in cells) set."""
    p = np.full((20, 20), base, np.float32)
    for rows, cols, value in blocks:
        p[rows, cols] = value
    return p


def test_agreement_is_high_where_the_map_holds_what_the_cue_sees():
    smap = _map(("building", slice(16, 64), slice(16, 64)))  # cells 2-7 x 2-7
    agree = route_cue_agreement(smap, _cells((slice(2, 8), slice(2, 8), 0.95)), CELL_M, MPP, SHAPE)
    apart = route_cue_agreement(smap, _cells((slice(12, 18), slice(12, 18), 0.95)), CELL_M, MPP, SHAPE)
    assert agree > 0.9 and apart < 0.0
    empty = SemanticMap(image_size=(SHAPE[1], SHAPE[0]), meters_per_pixel=MPP, objects=[])
    assert route_cue_agreement(empty, _cells((slice(2, 8), slice(2, 8), 0.95)), CELL_M, MPP, SHAPE) == 0.0


def test_render_route_key_keeps_agreeing_and_indoor_maps_on_the_render_bars():
    building = ("building", slice(16, 64), slice(16, 64))
    seen_elsewhere = _cells((slice(12, 18), slice(12, 18), 0.95))
    assert render_route_key(_map(building), _cells((slice(2, 8), slice(2, 8), 0.95)), CELL_M, MPP, SHAPE) == "render"
    assert render_route_key(_map(building), seen_elsewhere, CELL_M, MPP, SHAPE) == "render_other"
    # indoors the head (trained outdoors) says nothing about the look: the render bars stay
    indoor = _map(building, ("rack", slice(100, 120), slice(10, 150)))
    assert render_route_key(indoor, seen_elsewhere, CELL_M, MPP, SHAPE) == "render"
    assert CUE_BARS["render_other"] == CUE_BARS["synthetic"] and TRUST_CORR < 0.57


@pytest.fixture(scope="module")
def head():
    return PretrainedHead()


def _fused(head, monkeypatch, smap, p_cells):
    """``head.fuse_route`` on the render route with the head's cell probabilities replaced by ``p_cells``."""
    obstacle = int(np.flatnonzero(head.obstacle)[0])

    def fake(_image, _mpp, _route=None):
        probs = np.zeros((*p_cells.shape, len(head.model.classes)), np.float32)
        probs[..., obstacle] = p_cells
        probs[..., head.model.classes.index("ground")] = 1 - p_cells
        return probs, CELL_M

    monkeypatch.setattr(head, "probabilities", fake)
    return head.fuse_route(smap, np.zeros((*SHAPE, 3), np.uint8), MPP, "render")


def test_fuse_route_takes_a_disagreeing_render_image_for_another_look(head, monkeypatch):
    building = ("building", slice(16, 64), slice(16, 64))
    unseen = (slice(12, 18), slice(12, 18), 0.75)  # the route leaves it free; under the render bar 0.95
    # agreeing: the map holds the cue's big block, so the 0.75 block stays under the render bar
    smap = _map(building)
    agreeing = _fused(head, monkeypatch, smap, _cells((slice(2, 8), slice(2, 8), 0.99), unseen))
    assert len(agreeing.objects) == len(smap.objects)
    # disagreeing: the cue sees the block the route missed, at the synthetic route's bars
    other = _fused(head, monkeypatch, smap, _cells(unseen))
    added = [o for o in other.objects if o.attributes.get("cue_route")]
    assert added and {o.attributes["cue_route"] for o in added} == {"render_other"}
    before = semantic_to_grid(smap, shape=SHAPE, meters_per_pixel=MPP).cells
    after = semantic_to_grid(other, shape=SHAPE, meters_per_pixel=MPP).cells
    assert (after >= before).all()  # never frees a cell
    assert (after[100:140, 100:140] >= OCCUPIED).all()


def test_the_project_renders_keep_the_render_bars():
    """Two of the built-in scenes, outdoor and indoor, through the default's route map and the head."""
    import json

    from app.perception.classical import ClassicalSegmenter
    from app.perception.scene import perceive_scene

    seg, head = ClassicalSegmenter(pretrained_cue=False), PretrainedHead()
    for name in ("small_city", "warehouse"):
        d = ROOT / "scenarios" / name
        meta = json.loads((d / "scenario.json").read_text())
        mpp = float(meta["meters_per_pixel"])
        image = cv2.cvtColor(cv2.imread(str(d / "image.png")), cv2.COLOR_BGR2RGB)
        assert seg.route(image) == "render"
        smap = perceive_scene(seg, image, meters_per_pixel=mpp, scene_profile=meta.get("scene_profile"))
        probs, cell_m = head.probabilities(image, mpp)
        p_cells = probs[..., head.obstacle].sum(axis=2)
        assert render_route_key(smap, p_cells, cell_m, mpp, image.shape[:2]) == "render", name
