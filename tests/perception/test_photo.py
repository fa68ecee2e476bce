"""Perception on imagery the project did not draw (issue 13): the render / photo gate, the photo path's
safety rule, big-image reduction, and one real Dubai tile end to end.

The real tile comes from ``../shared/data/real`` beside the checkout (skipped when absent). Quality
floors are loose regression guards; the measured figures are in ``benchmarks/bench_perception_real.py``.
"""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import pytest
from real_tiles import REAL_TILE, needs_real

from app.config import Settings
from app.domain.grid import OCCUPIED
from app.domain.semantic import SemanticMap, SemanticObject
from app.perception.factory import build_perception
from app.perception.gate import Gate
from app.perception.occupancy import semantic_to_grid
from app.perception.photo import (
    PhotoSegmenter,
    calibrate_obstacle,
    segment_features,
    segment_probabilities,
    segment_tables,
    superpixels,
)
from app.perception.realdata import dubai_labels, read_rgb, real_root
from app.perception.reduction import REDUCED_ATTRIBUTE, reduction_warning, restore_map
from app.perception.scene import perceive_scene

SCENARIOS = Path(__file__).resolve().parents[2] / "scenarios"


@pytest.fixture(scope="module")
def backend():
    return build_perception(Settings())


@pytest.mark.parametrize("name", ["agriculture", "earthquake_office", "fire_outbreak", "indoor_arena", "small_city",
                                  "warehouse"])
def test_gate_reads_the_committed_renders_as_renders(name):
    """The project's own scenes keep the render path (Table I unchanged by the photo model), with margin."""
    path = SCENARIOS / name / "image.png"
    if not path.is_file():
        pytest.skip("scenario not built")
    assert Gate().render_probability(read_rgb(path)) >= 0.95


@needs_real
@pytest.mark.parametrize("degrade", ["as_is", "gaussian", "bilateral", "reduced", "jpeg"])
def test_gate_sends_a_smoothed_photograph_to_the_photo_path(degrade):
    """The gate errs to the photo side: a real photograph stays a photograph when it is smoothed, reduced
    and enlarged again, or compressed (a smooth photograph read as a render is read inside out). The tile
    is a training tile: this guards the rule, the held-out figures are in the benchmark."""
    image = read_rgb(REAL_TILE / "images" / "image_part_003.jpg")
    if degrade == "gaussian":
        image = cv2.GaussianBlur(image, (0, 0), 2.0)
    elif degrade == "bilateral":
        image = cv2.bilateralFilter(image, 7, 50, 5)
    elif degrade == "reduced":
        small = cv2.resize(image, None, fx=0.3, fy=0.3, interpolation=cv2.INTER_AREA)
        image = cv2.resize(small, (image.shape[1], image.shape[0]), interpolation=cv2.INTER_LINEAR)
    elif degrade == "jpeg":
        image = cv2.imdecode(cv2.imencode(".jpg", image, [cv2.IMWRITE_JPEG_QUALITY, 30])[1], cv2.IMREAD_COLOR)
    assert not Gate().is_render(image)


@needs_real
def test_gate_takes_the_least_render_like_crop():
    """One photographic quadrant makes a large image a photo, however render-like the rest is."""
    gate = Gate()
    render = read_rgb(SCENARIOS / "small_city" / "image.png")
    photo = read_rgb(REAL_TILE / "images" / "image_part_003.jpg")
    mixed = render.copy()
    h, w = min(photo.shape[0], render.shape[0]) // 2, min(photo.shape[1], render.shape[1]) // 2
    mixed[:h, :w] = photo[:h, :w]
    assert gate.is_render(render)
    assert not gate.is_render(mixed)


def test_photo_path_never_leaves_an_unsure_cell_free():
    """Every cell whose obstacle probability reaches the uncertain bar is uncertain or occupied after Phi."""
    seg = PhotoSegmenter()
    rng = np.random.default_rng(3)
    image = cv2.GaussianBlur((rng.random((120, 160, 3)) * 255).astype(np.uint8), (0, 0), 2)
    probs, _, _ = seg.probabilities(image, 0.5)
    p_occ = probs[..., [seg.model.classes.index(c) for c in ("building", "tree", "obstacle")]].sum(axis=2)
    smap = seg.perceive(image, meters_per_pixel=0.5, classes=[])
    cells = semantic_to_grid(smap, shape=image.shape[:2], meters_per_pixel=0.5).cells
    assert (cells[p_occ >= seg.uncertain_at] > 0).all()


def test_restored_map_is_in_the_full_frame_and_warns():
    """A map perceived on a half-size copy comes back with full-size boxes, paints full-size cells, and
    says so in a warning."""
    mask = np.zeros((50, 40), bool)
    mask[10:20, 5:15] = True
    from app.domain.masks import encode_rle

    small = SemanticMap(image_size=(40, 50), meters_per_pixel=2.0, objects=[
        SemanticObject(id="building_1", label="building", bbox=(5, 10, 15, 20), mask_rle=encode_rle(mask))])
    full = restore_map(small, shape=(100, 80), meters_per_pixel=1.0, factor=2.0, reduced_mpp=2.0)
    assert full.objects[0].bbox == (10, 20, 30, 40)
    assert full.objects[0].attributes[REDUCED_ATTRIBUTE] == 2.0
    cells = semantic_to_grid(full, shape=(100, 80), meters_per_pixel=1.0).cells
    assert (cells[20:40, 10:30] >= OCCUPIED).all() and (cells >= OCCUPIED).sum() == 400
    assert "downsampled" in reduction_warning(full)


def test_big_image_is_perceived_reduced(backend):
    """An image longer than the full-side limit is perceived on a reduced copy (bounded memory)."""
    seg = build_perception(Settings(perception_max_full_side_px=256))
    image = np.full((600, 500, 3), 120, np.uint8)
    image[100:300, 100:300] = (200, 60, 60)
    smap = seg.perceive(image, meters_per_pixel=0.5, classes=["building"])
    assert smap.image_size == (500, 600)
    assert all(o.attributes.get(REDUCED_ATTRIBUTE) for o in smap.objects)


@needs_real
def test_real_dubai_tile_end_to_end(backend):
    """A real satellite photograph goes to the photo path; building pixels end occupied or uncertain (never
    mostly free), most road and bare land stays flyable (measured on this training tile: 90 % of building
    pixels occupied, 99.6 % occupied or uncertain, 94 % of road and land flyable)."""
    image = read_rgb(REAL_TILE / "images" / "image_part_001.jpg")
    labels = dubai_labels(read_rgb(REAL_TILE / "masks" / "image_part_001.png"))
    assert backend.uses_photo_path(image)
    smap = perceive_scene(backend, image, meters_per_pixel=1.0, scene_profile="outdoor satellite image")
    assert smap.objects and all(o.attributes.get("photo") for o in smap.objects)
    cells = semantic_to_grid(smap, shape=image.shape[:2], meters_per_pixel=1.0).cells
    occupied = cells >= OCCUPIED
    assert occupied[labels == 1].mean() >= 0.7
    assert (cells > 0)[labels == 1].mean() >= 0.9
    assert (~occupied)[np.isin(labels, (2, 3))].mean() >= 0.8


@needs_real
def test_residential_block_is_built_up_as_a_whole(backend):
    """A residential block (houses, gardens and driveways labelled building as a whole) is occupied as a
    whole by the segment stage, the streets and open land around it stay mostly flyable. Tile 4 part 8 is a
    dev image (the decision bars were set on it): a regression guard, not a held-out figure (measured:
    96 % of its building pixels occupied, 70 % of road and land flyable; the dev parts pooled: 90 % / 81 %)."""
    tile = real_root() / "dubai" / "tile4"
    if not (tile / "images" / "image_part_008.jpg").is_file():
        pytest.skip("tile 4 not on this machine")
    image = read_rgb(tile / "images" / "image_part_008.jpg")
    labels = dubai_labels(read_rgb(tile / "masks" / "image_part_008.png"))
    smap = perceive_scene(backend, image, meters_per_pixel=1.0, scene_profile="outdoor satellite image")
    occupied = semantic_to_grid(smap, shape=image.shape[:2], meters_per_pixel=1.0).cells >= OCCUPIED
    assert occupied[labels == 1].mean() >= 0.9
    assert (~occupied)[np.isin(labels, (2, 3))].mean() >= 0.65


def test_block_fill_only_adds_unsure_cells_off_the_road():
    """The block stage closes the gaps between occupied roofs (a garden between houses), only adds occupied
    cells, and never fills a cell that is sure of road, nor one that is confidently open."""
    seg = PhotoSegmenter()
    k = seg.model.classes.index
    probs = np.zeros((60, 80, len(seg.model.classes)), np.float32)
    probs[..., k("open")] = 1.0
    for x0 in (10, 22):  # two roofs 4 px apart, a garden between them
        probs[20:30, x0 : x0 + 8] = 0
        probs[20:30, x0 : x0 + 8, k("building")] = 0.9
        probs[20:30, x0 : x0 + 8, k("open")] = 0.1
    probs[20:30, 18:22] = 0
    probs[20:30, 18:20, k("building")], probs[20:30, 18:20, k("open")] = 0.35, 0.65  # unsure garden
    probs[20:30, 20:22, k("road")], probs[20:30, 20:22, k("building")] = 0.6, 0.4  # a driveway sure of road
    occupied = probs[..., [k("building"), k("tree"), k("obstacle")]].sum(axis=2) >= seg.occupied_at
    seg.block_close_m = 3.0
    fill = seg.block_fill(probs, occupied, 1.0)
    assert fill[21:29, 18:20].all()  # the gap between the roofs (a disc closing rounds the corners)
    assert not fill[20:30, 20:22].any()
    assert not (fill & occupied).any()
    assert not fill[:15].any() and not fill[35:].any()


def test_superpixels_cover_the_image_and_follow_an_edge():
    """Every pixel belongs to one superpixel, the seeds are spaced in metres, and a superpixel does not
    straddle a sharp roof edge (the segment stage's features are a roof's, not a roof's and its street's)."""
    image = np.full((120, 160, 3), 60, np.uint8)
    image[:, 83:] = 200  # the edge falls between two seeds of the 12 m grid (step 6 px at 2 m/px)
    labels, n = superpixels(image, 2.0)
    assert labels.shape == image.shape[:2] and labels.min() >= 0 and labels.max() < n
    assert n == len(np.arange(3, 120, 6)) * len(np.arange(3, 160, 6))
    straddle = [k for k in np.unique(labels) if 0.1 < (image[..., 0][labels == k] == 200).mean() < 0.9]
    assert not straddle
    coarse, nc = superpixels(image, 2.0, 40.0)
    assert nc < n and coarse.max() < nc
    tiny, nt = superpixels(image[:5, :7], 2.0, 40.0)  # smaller than half a seed step: one superpixel
    assert nt == 1 and (tiny == 0).all()


def test_segment_features_are_finite_and_in_metres():
    """The segment stage's inputs: the pixel's probabilities first, then its superpixel's and block's
    features, finite; the same scene at half the resolution gives the same superpixel count (metres)."""
    seg = PhotoSegmenter()
    rng = np.random.default_rng(5)
    image = cv2.GaussianBlur((rng.random((160, 200, 3)) * 255).astype(np.uint8), (0, 0), 1.5)
    probs, kept = seg.stages(image, 1.0)
    feats = segment_features(image, probs, kept, 1.0)
    assert feats.shape[:2] == image.shape[:2] and np.isfinite(feats).all()
    assert np.allclose(feats[..., : probs.shape[2]], probs)
    fast = segment_probabilities(seg.segment, probs, segment_tables(image, probs, kept, 1.0), batch=5000)
    slow = seg.segment.probabilities(feats.reshape(-1, feats.shape[2])).reshape(fast.shape)
    assert np.abs(fast - slow).max() < 1e-4  # the factored first layer is the same model
    half = cv2.resize(image, (100, 80), interpolation=cv2.INTER_AREA)
    assert superpixels(half, 2.0)[1] == superpixels(image, 1.0)[1]


def test_obstacle_calibration_keeps_each_pixel_a_distribution():
    """The isotonic map moves the summed obstacle probability onto its knots and the classes still sum to
    one; a non-decreasing map keeps the order of two pixels (the decision bars stay meaningful)."""
    rng = np.random.default_rng(2)
    probs = rng.dirichlet(np.ones(7), size=(30, 40)).astype(np.float32)
    occ = [1, 5, 6]
    before = probs[..., occ].sum(axis=2)
    kx = np.array([0.0, 0.5, 0.8, 1.0], np.float32)
    ky = np.array([0.0, 0.4, 0.6, 0.9], np.float32)
    out = calibrate_obstacle(probs.copy(), kx, ky, occ)
    assert np.allclose(out.sum(axis=2), 1.0, atol=1e-5)
    assert np.allclose(out[..., occ].sum(axis=2), np.interp(before, kx, ky), atol=1e-5)
    order = np.argsort(before.ravel())
    assert (np.diff(out[..., occ].sum(axis=2).ravel()[order]) >= -1e-6).all()


def test_isotonic_fit_is_monotone_and_recovers_a_known_curve():
    """Pool adjacent violators on noisy labels drawn from a known over-confident curve (observed = p^2):
    the knots never decrease and lie near the curve."""
    from tools.perception.photo_training import isotonic

    rng = np.random.default_rng(4)
    p = rng.random(40_000)
    y = rng.random(40_000) < p**2
    kx, ky = isotonic(p, y.astype(float))
    assert kx[0] == 0.0 and kx[-1] == 1.0 and (np.diff(ky) >= 0).all()
    inner = (kx > 0.1) & (kx < 0.9)
    assert np.abs(ky[inner] - kx[inner] ** 2).max() < 0.08


def test_shipped_calibration_is_monotone_and_loaded():
    """The committed isotonic map (fitted on the dev parts) is non-decreasing on [0, 1] and the segmenter
    applies it after its three stages."""
    seg = PhotoSegmenter()
    assert seg.segment is not None and seg.calibration is not None
    kx, ky = seg.calibration
    assert kx[0] == 0.0 and kx[-1] == 1.0 and (np.diff(kx) > 0).all() and (np.diff(ky) >= 0).all()
