"""Session 8's speed work keeps the maps bit for bit: each faster stage against the computation it replaced."""

from __future__ import annotations

import numpy as np

from app.perception.photo import superpixels
from app.perception.regions import SHORT_SEGMENT, segment_sums


def test_segment_sums_are_reduceats_sums_bit_for_bit():
    """Short segments (every length up to the reduceat fallback, the pieces' case) and long ones, values over
    twelve orders of magnitude, float32 or float64 rows: the same float64 sums and sums of squares."""
    rng = np.random.default_rng(8)
    for trial in range(12):
        top = SHORT_SEGMENT + 40 if trial % 3 else 9000
        lengths = rng.integers(1, top, int(rng.integers(1, 300)))
        lengths[: min(len(lengths), 20)] = np.arange(1, min(len(lengths), 20) + 1)  # 1..20: both branches
        starts = np.r_[0, np.cumsum(lengths)[:-1]]
        n = int(lengths.sum())
        source = (rng.standard_normal((n + 30, 6)) * 10 ** rng.uniform(-6, 6, (n + 30, 6))).astype(np.float32)
        rows = rng.permutation(n + 30)[:n]
        sums, squares = segment_sums(source[rows], starts, square=True)
        values = source[rows].astype(np.float64)
        assert np.array_equal(sums, np.add.reduceat(values, starts, axis=0))
        assert np.array_equal(squares, np.add.reduceat(values**2, starts, axis=0))
        assert np.array_equal(segment_sums(source[rows], starts), sums)
        assert np.array_equal(segment_sums(values, starts), sums)  # float64 rows too
    from app.perception import regions

    lengths = np.repeat([1, 3, 16, 40], 50)  # groups summed a few segments at a time: the same sums
    starts = np.r_[0, np.cumsum(lengths)[:-1]]
    values = rng.standard_normal((int(lengths.sum()), 4))
    whole = segment_sums(values, starts, square=True)
    saved, regions.GROUP_ROWS = regions.GROUP_ROWS, 50
    try:
        chunked = segment_sums(values, starts, square=True)
    finally:
        regions.GROUP_ROWS = saved
    assert all(np.array_equal(a, b) for a, b in zip(whole, chunked))


def test_superpixel_seeds_stay_inside_the_image():
    """A float step whose arange overshoots the image by a rounding error (1194 rows at this step put a seed
    on row 1194) used to raise IndexError on the photo route (found forcing the warehouse through it)."""
    step = 4.785571142284569
    assert np.arange(step / 2, 1194, step).astype(int).max() == 1194  # the overshoot itself
    image = np.full((1194, 40, 3), 120, np.uint8)
    image[:, 20:] = 200
    labels, n = superpixels(image, meters_per_pixel=1.0, size_m=step)
    assert labels.shape == (1194, 40)
    assert labels.min() >= 0 and labels.max() < n
    seeds_down = np.arange(step / 2, 1194, step).astype(int).size - 1  # the seed row off the image is dropped
    assert n == seeds_down * np.arange(step / 2, 40, step).astype(int).size


def _drop_duplicates_pairwise(instances, *, duplicate_overlap):
    """The audit's duplicate rule as it was written before session 8: every kept instance checked in turn."""
    from app.perception.audit import REGION_CLASSES
    from app.perception.instances import overlap

    order = sorted(range(len(instances)), key=lambda i: -instances[i].score)
    kept = []
    for i in order:
        cand = instances[i]
        duplicate = False
        for other in kept:
            if (cand.label in REGION_CLASSES) != (other.label in REGION_CLASSES):
                continue
            ax0, ay0, ax1, ay1 = cand.bbox
            bx0, by0, bx1, by1 = other.bbox
            if not (ax0 < bx1 and bx0 < ax1 and ay0 < by1 and by0 < ay1):
                continue
            shared = overlap(cand, other)
            if shared and shared >= duplicate_overlap * min(cand.area, other.area):
                duplicate = True
                break
        if not duplicate:
            kept.append(cand)
    return kept


def test_drop_duplicates_keeps_what_the_pairwise_rule_kept():
    """Crowded random instances (objects and regions, nested, touching, repeated scores): the same instances
    kept, in the same order."""
    from app.perception.audit import drop_duplicates
    from app.perception.instances import Instance

    rng = np.random.default_rng(3)
    labels = ["vehicle", "person", "building", "road", "grass", "smoke", "debris"]
    for _trial in range(20):
        instances = []
        for _ in range(int(rng.integers(0, 120))):
            h, w = (int(v) for v in rng.integers(1, 30, 2))
            mask = rng.random((h, w)) < rng.uniform(0.3, 1.0)
            mask[h // 2, w // 2] = True
            instances.append(Instance(str(rng.choice(labels)), mask, int(rng.integers(0, 80)), int(rng.integers(0, 80)),
                                      float(rng.choice([0.5, 0.7, rng.random()]))))
        for share in (0.3, 0.6):
            fast = drop_duplicates(instances, duplicate_overlap=share)
            slow = _drop_duplicates_pairwise(instances, duplicate_overlap=share)
            assert [id(i) for i in fast] == [id(i) for i in slow]


def _rle_counts_loop(inst, shape):
    """The run lengths as encode_crop_rle computed them before session 8 (a Python loop over the runs)."""
    rows, cols = shape
    padded = np.zeros((inst.mask.shape[0], inst.mask.shape[1] + 2), dtype=np.int8)
    padded[:, 1:-1] = inst.mask
    row_idx, col_idx = np.nonzero(np.diff(padded, axis=1))
    flat = (row_idx + inst.y0) * cols + col_idx + inst.x0
    counts, join = [], False
    for run in np.diff(np.concatenate(([0], flat, [rows * cols]))).tolist():
        if run == 0 and counts:
            join = True
        elif join:
            counts[-1] += run
            join = False
        else:
            counts.append(run)
    return counts


def test_run_lengths_are_the_loops_and_decode_to_the_mask():
    """Masks touching every border, full rows that join across row ends, the whole image, an empty crop."""
    from app.domain.masks import decode_rle
    from app.perception.instances import Instance, encode_crop_rle

    rng = np.random.default_rng(5)
    shape = (23, 17)
    cases = [Instance("x", np.ones(shape, bool), 0, 0, 1.0), Instance("x", np.zeros((3, 4), bool), 2, 2, 1.0)]
    for _ in range(300):
        h, w = int(rng.integers(1, shape[0] + 1)), int(rng.integers(1, shape[1] + 1))
        mask = rng.random((h, w)) < rng.choice([0.1, 0.5, 0.95])
        mask[rng.random(h) < 0.3] = True  # full rows: runs that end at the row end and go on in the next row
        cases.append(Instance("x", mask, int(rng.integers(0, shape[1] - w + 1)), int(rng.integers(0, shape[0] - h + 1)), 1.0))
    for inst in cases:
        rle = encode_crop_rle(inst, shape)
        assert rle.counts == _rle_counts_loop(inst, shape)
        assert np.array_equal(decode_rle(rle), inst.full_mask(shape))


def test_feature_planes_are_interleaved_as_an_assignment_would():
    """One cv2.merge gives what a float32 assignment per plane gave (float64 planes rounded the same way);
    the photo features begin with the pixel features, bit for bit (they share their planes now)."""
    from app.perception.features import FEATURE_NAMES, _interleave, photo_features, pixel_features

    rng = np.random.default_rng(2)
    planes = [rng.random((37, 29)), rng.random((37, 29), dtype=np.float32), rng.random((37, 58))[:, ::2]]
    out = np.empty((37, 29, 3), np.float32)
    for k, p in enumerate(planes):
        out[..., k] = p
    assert _interleave(planes).tobytes() == out.tobytes()
    image = rng.integers(0, 256, (90, 70, 3), dtype=np.uint8)
    image[20:50, 10:40] = (40, 160, 60)
    pixel, photo = pixel_features(image, 0.1), photo_features(image, 0.1)
    assert pixel.shape == (90, 70, len(FEATURE_NAMES)) and pixel.dtype == np.float32
    assert photo[..., : len(FEATURE_NAMES)].tobytes() == pixel.tobytes()


def test_zero_padded_is_np_pad():
    from app.perception.instances import zero_padded

    rng = np.random.default_rng(4)
    for mask in (rng.random((13, 7)) < 0.5, (rng.random((5, 9)) < 0.5).astype(np.uint8) * 255, np.ones((1, 1), bool)):
        for width in (1, 3):
            expected = np.pad(mask.astype(np.uint8), width)
            got = zero_padded(mask, width)
            assert got.dtype == expected.dtype and np.array_equal(got, expected)


def test_channel_sum_is_the_fancy_index_sum_bit_for_bit():
    """Session 10: :func:`channel_sum` against the expression it replaced, masks and index lists, on the
    shapes the default sums (a megapixel's 26 classes, the photo route's 7, one cue cell grid's 8)."""
    from app.perception.features import channel_sum

    rng = np.random.default_rng(10)
    for shape, picks in [((300, 280, 26), 14), ((257, 301, 7), 3), ((40, 50, 8), 4), ((30, 20, 5), 1)]:
        stack = (rng.random(shape, dtype=np.float32) * 10 ** rng.uniform(-4, 1, shape)).astype(np.float32)
        mask = np.zeros(shape[2], bool)
        mask[rng.choice(shape[2], picks, replace=False)] = True
        assert np.array_equal(channel_sum(stack, mask), stack[..., mask].sum(axis=2))
        order = list(rng.permutation(np.flatnonzero(mask)))
        assert np.array_equal(channel_sum(stack, order), stack[..., order].sum(axis=2))
    assert np.array_equal(channel_sum(stack, np.zeros(5, bool)), np.zeros((30, 20), np.float32))


def test_calibration_plane_by_plane_is_the_masked_multiply():
    """Session 10: ``calibrate_obstacle`` scales plane by plane; the same products as the masked in-place multiply."""
    from app.perception.photo import calibrate_obstacle

    rng = np.random.default_rng(11)
    probs = rng.random((120, 130, 7), dtype=np.float32)
    probs /= probs.sum(axis=2, keepdims=True)
    knots_x, knots_y = np.linspace(0, 1, 9), np.sqrt(np.linspace(0, 1, 9))
    occupied = [1, 5, 6]
    occ = np.zeros(7, bool)
    occ[occupied] = True
    before = probs.copy()
    p = before[..., occ].sum(axis=2)
    q = np.interp(p, knots_x, knots_y).astype(np.float32)
    before[..., occ] *= (q / np.maximum(p, 1e-6))[..., None]
    before[..., ~occ] *= ((1 - q) / np.maximum(1 - p, 1e-6))[..., None]
    assert np.array_equal(calibrate_obstacle(probs, knots_x, knots_y, occupied), before)
