"""Safety when unsure (issue 13): the familiarity score, the bars it widens, the reroute and the calibration."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from app.domain.grid import OCCUPIED, UNCERTAIN
from app.perception.familiarity import (
    FAMILIARITY_DATA,
    PHOTO_RATIO_FAMILIAR,
    PHOTO_RATIO_UNFAMILIAR,
    Familiarity,
    build,
    descriptor,
    family_of,
    photo_unfamiliarity,
)
from app.perception.occupancy import semantic_to_grid
from app.perception.pretrained import (
    CUE_BARS,
    OTHER_LOOK_BARS,
    REROUTE_UNFAMILIAR,
    PretrainedHead,
    reliability,
    route_bars,
)

ROOT = Path(__file__).resolve().parents[2]


def test_descriptor_is_mean_and_spread_of_the_cells():
    feats = np.stack([np.full((4, 5), 1.0), np.arange(20, dtype=float).reshape(4, 5)], axis=2)
    d = descriptor(feats)
    assert d.shape == (4,)
    assert d[0] == pytest.approx(1.0) and d[1] == pytest.approx(9.5)
    assert d[2] == pytest.approx(0.0) and d[3] == pytest.approx(np.arange(20).std(), rel=1e-5)


def test_families_by_cache_name():
    assert family_of("real_tile1_image_part_001") == "photo"
    assert family_of("layout2000") == family_of("style3") == "render"
    assert family_of("shift5001") == "synthetic"
    assert family_of("notes") is None


def test_distances_are_in_units_of_each_familys_spread(tmp_path):
    rng = np.random.default_rng(0)
    def member(centre):  # a descriptor: three means, three (positive) spreads
        return np.r_[rng.normal(centre, 1, 3), np.abs(rng.normal(1, 0.3, 3))]

    refs = {"photo": [member(0) for _ in range(12)], "synthetic": [member(5) for _ in range(12)]}
    path = tmp_path / "fam.npz"
    np.savez_compressed(path, **build(refs))
    fam = Familiarity(path)
    # a cell grid whose descriptor is one of the photo references is at distance 0 from the photographs
    one = refs["photo"][3]
    cells = np.stack([one[:3] - one[3:], one[:3] + one[3:]])  # its mean one[:3], its spread one[3:]
    d = fam.distances(cells)
    assert d["photo"] == pytest.approx(0.0, abs=1e-4) and d["synthetic"] > 1.0
    far = fam.distances(cells + 100.0)
    assert far["photo"] > 5 and far["synthetic"] > 5


def test_photo_unfamiliarity_ramps_with_the_distance_ratio():
    lo, hi = PHOTO_RATIO_FAMILIAR, PHOTO_RATIO_UNFAMILIAR
    assert photo_unfamiliarity({"photo": 1.0, "render": 2.0, "synthetic": 3.0}) == 0.0
    assert photo_unfamiliarity({"photo": lo, "render": 1.0, "synthetic": 5.0}) == pytest.approx(0.0)
    assert photo_unfamiliarity({"photo": hi, "render": 9.0, "synthetic": 1.0}) == pytest.approx(1.0)
    mid = photo_unfamiliarity({"photo": float(np.sqrt(lo * hi)), "render": 1.0, "synthetic": 1.0})
    assert mid == pytest.approx(0.5)
    assert photo_unfamiliarity({"photo": 10.0, "synthetic": 1.0}) == 1.0
    assert photo_unfamiliarity({}) == 0.0  # no references: nothing to say


def test_route_bars_only_widen_and_reach_the_other_look_bars():
    assert route_bars("photo", 0.0) == CUE_BARS["photo"]
    assert route_bars("photo", 1.0) == pytest.approx(OTHER_LOOK_BARS)
    assert route_bars("render", 1.0) == CUE_BARS["render"]  # occupied-only bars are kept
    previous = route_bars("photo", 0.0)
    for t in np.linspace(0, 1, 11):
        bars = route_bars("photo", t)
        assert bars[0] <= previous[0] + 1e-9 and bars[1] <= previous[1] + 1e-9  # a less familiar image: lower bars
        assert bars[1] < bars[0]
        previous = bars
    assert route_bars("synthetic", 1.0) == CUE_BARS["synthetic"]  # already the bars for other looks


def test_reliability_and_ece():
    p = np.array([0.05] * 10 + [0.95] * 10)
    y = np.array([False] * 10 + [True] * 9 + [False])
    rows, ece = reliability(p, y)
    assert [r[1] for r in rows] == [10, 10]
    assert rows[1][3] == pytest.approx(0.9)
    assert ece == pytest.approx(0.5 * 0.05 + 0.5 * 0.05)


def test_committed_references_rebuild_their_shape():
    fam = Familiarity(FAMILIARITY_DATA)
    assert set(fam.families) == {"photo", "render", "synthetic"}
    assert all(fam.refs[f].shape[1] == 2 * 152 and fam.unit[f] > 0 for f in fam.families)


def _real_dev_tile():
    from app.perception import realdata

    try:
        return next(iter(realdata.dubai_tiles("dev")))
    except (StopIteration, FileNotFoundError, OSError):
        return None


@pytest.fixture(scope="module")
def head():
    return PretrainedHead()


def test_a_real_dev_photograph_is_familiar_and_keeps_the_photo_bars(head):
    tile = _real_dev_tile()
    if tile is None:
        pytest.skip("the real split's Dubai dev tiles are not on this machine")
    assert head.photo_unfamiliarity(tile.image, tile.meters_per_pixel) == 0.0
    assert head.photo_unfamiliarity(tile.image) == 0.0  # remembered for the last image
    assert head.photo_unfamiliarity(np.zeros((8, 8, 3), np.uint8)) is None  # another image: not known


def test_an_unfamiliar_photo_route_image_goes_to_the_synthetic_route(monkeypatch):
    """The gate says photograph, the cue says it looks like synthetic imagery: the synthetic route reads it, and
    a familiar one stays on the photo route."""
    from app.perception.classical import ClassicalSegmenter

    seg = ClassicalSegmenter()
    image = np.full((64, 64, 3), 120, np.uint8)
    monkeypatch.setattr(seg.gate, "route", lambda _img: "photo")
    monkeypatch.setattr(seg.cue, "photo_unfamiliarity", lambda _img, _mpp=None: REROUTE_UNFAMILIAR)
    assert seg.route(image, 0.5) == "synthetic"
    monkeypatch.setattr(seg.cue, "photo_unfamiliarity", lambda _img, _mpp=None: REROUTE_UNFAMILIAR - 0.01)
    assert seg.route(image, 0.5) == "photo"
    monkeypatch.setattr(seg.cue, "photo_unfamiliarity", lambda _img, _mpp=None: None)
    assert seg.route(image) == "photo"  # not known without the scale: the gate's route
    off = ClassicalSegmenter(pretrained_cue=False)
    monkeypatch.setattr(off.gate, "route", lambda _img: "photo")
    assert off.route(image, 0.5) == "photo"  # without the cue, the gate's route as before


def test_unfamiliarity_never_frees_a_cell_on_the_photo_route(head, monkeypatch):
    """The same map and cue at unfamiliarity 0, 0.3 and 0.49: each step holds at least what the last held."""
    from app.domain.semantic import SemanticMap

    shape, mpp = (160, 160), 0.25
    p = np.full((20, 20), 0.05, np.float32)
    p[2:8, 2:8], p[10:14, 10:16], p[15:19, 2:9] = 0.85, 0.75, 0.55
    obstacle = int(np.flatnonzero(head.obstacle)[0])
    probs = np.zeros((20, 20, len(head.model.classes)), np.float32)
    probs[..., obstacle] = p
    probs[..., head.model.classes.index("ground")] = 1 - p
    monkeypatch.setattr(head, "probabilities", lambda _img, _mpp, _route=None: (probs, 2.0))
    empty = SemanticMap(image_size=(shape[1], shape[0]), meters_per_pixel=mpp, objects=[])
    previous, first = np.zeros(shape, np.int8), None
    for t in (0.0, 0.3, 0.49):
        monkeypatch.setattr(head, "photo_unfamiliarity", lambda _img, _mpp=None, t=t: t)
        fused = head.fuse_route(empty, np.zeros((*shape, 3), np.uint8), mpp, "photo", attributes={"photo": True})
        cells = semantic_to_grid(fused, shape=shape, meters_per_pixel=mpp).cells
        assert (cells >= previous).all()
        assert all(o.attributes["cue_unfamiliarity"] == t and o.attributes["photo"] for o in fused.objects)
        previous = cells
        first = cells if first is None else first
    # at 0.49 the bars are about 0.70 / 0.50: the 0.75 block is occupied (uncertain at 0), the 0.55 one uncertain
    # (free at 0)
    block75, block55 = np.s_[88:104, 88:120], np.s_[128:144, 24:64]  # pixels inside the two blocks
    assert (first[block75] == UNCERTAIN).all() and (first[block55] == 0).all()
    assert (previous[block75] >= OCCUPIED).all() and (previous[block55] == UNCERTAIN).all()


def test_the_lead_command_prints_the_decision_bands(tmp_path):
    """bench_perception_real's renderer section reports where the reference's obstacles went (free / uncertain)."""
    import sys

    sys.path.insert(0, str(ROOT / "benchmarks"))
    from bench_perception_real import decision_bands

    from app.perception.evaluation import truth_map

    truth = {"image_size": [40, 40], "meters_per_pixel": 0.5,
             "objects": [{"id": "b", "label": "building", "bbox": [0, 0, 10, 10],
                         "polygon": [[0, 0], [10, 0], [10, 10], [0, 10]]}]}
    ref = truth_map(truth, image_size=(40, 40), meters_per_pixel=0.5)
    empty = truth_map({**truth, "objects": []}, image_size=(40, 40), meters_per_pixel=0.5)
    b = decision_bands(empty, ref, (40, 40), 0.5)
    assert b[0, 0] == 1600 and b[0, 1] == b[:, 1].sum() > 0  # every obstacle pixel left free
    b = decision_bands(ref, ref, (40, 40), 0.5)
    assert b[0, 1] == 0 and b[2, 1] == b[2, 0] > 0
    assert json.dumps(b.tolist())
