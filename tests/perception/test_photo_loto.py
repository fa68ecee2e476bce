"""Leave-one-tile-out model selection of the photo route (issue 13): the pool of the split's train and dev
parts, the held-out groups, misstated-scale examples and the out-of-fold calibration."""

from __future__ import annotations

import json

import numpy as np
import pytest

from app.perception.realdata import pool_tiles, real_root, split
from tools.perception.photo_loto import FOLDS, out_of_fold_pixels, summary
from tools.perception.photo_training import MISSTATED_SCALES, PHOTO_CLASSES, Pool, real_examples

needs_dubai = pytest.mark.skipif(not (real_root() / "dubai" / "tile1" / "images").is_dir(),
                                 reason="real imagery (../shared/data/real) not beside this checkout")


def _split_tiles(part: str) -> set[str]:
    return {e if isinstance(e, str) else e["tile"] for e in split()["dubai"].get(part, [])}


def test_folds_hold_out_every_pooled_group_once_and_never_a_test_or_spent_part():
    """Each pooled Dubai tile and NEON image is held out by exactly one fold; no fold names a test or
    spent part (those are never read by model selection)."""
    groups = [g for fold in FOLDS for g in fold]
    assert len(groups) == len(set(groups))
    pooled = _split_tiles("train") | _split_tiles("dev")
    neon = {e["image"].rsplit(".", 1)[0] for p in ("train", "dev") for e in split()["neon"][p]}
    assert set(groups) == pooled | neon
    barred = _split_tiles("test") | _split_tiles("spent")
    barred |= {e["image"].rsplit(".", 1)[0] for p in ("test", "spent") for e in split()["neon"][p]}
    assert not barred & set(groups)


@needs_dubai
def test_pool_reads_train_and_dev_once_and_leaves_out_the_held_out_group():
    """The pool has every image of tiles 1-4 once (tile 4's train and dev parts joined) and none of tile 7;
    a held-out tile is absent."""
    names = [t.name for g, t in pool_tiles(["2019_YELL_2_528000_4978000_image_crop2", "SOAP_061"])]
    assert len(names) == len(set(names))
    assert sum(n.startswith("tile4/") for n in names) == 9
    assert not any(n.startswith("tile7/") for n in names)
    held = [g for g, _t in pool_tiles(["tile4", "2019_YELL_2_528000_4978000_image_crop2", "SOAP_061"])]
    assert "tile4" not in held and "tile1" in held


def test_pool_joins_a_neon_image_split_by_columns(tmp_path):
    """The YELL crop is split by columns between train and dev: the pool reads it whole, with every crown."""
    entry = next(e for e in split()["neon"]["train"] if "YELL" in e["image"])
    from app.perception.realdata import neon_root

    path = neon_root() / entry["image"]
    if not path.is_file():
        pytest.skip("deepforest data not unpacked")
    tiles = {g: t for g, t in pool_tiles(["tile1", "tile2", "tile3", "tile4", "SOAP_061"])}
    yell = tiles[path.stem]
    from app.perception.realdata import voc_boxes

    assert yell.name.endswith("[0.0:1.0]") and len(yell.crowns) == len(voc_boxes(path.with_suffix(".xml")))


@needs_dubai
def test_misstated_examples_are_resized_with_the_stated_scale_kept():
    """A misstated-scale example is the image resized by the factor, labelled at the stated m/px (the user's
    guess), beside the correctly stated ones."""
    rng = np.random.default_rng(0)
    hold = [g for fold in FOLDS for g in fold if g != "tile2"]
    ex = list(real_examples(Pool(hold), rng, scales=(1.0,), misstated=MISSTATED_SCALES, augment=False))
    assert len(ex) == 9 * (1 + len(MISSTATED_SCALES))
    base, *miss = ex[: 1 + len(MISSTATED_SCALES)]
    for (image, mpp, labels), s in zip(miss, MISSTATED_SCALES):
        assert mpp == base[1]
        assert abs(image.shape[1] - base[0].shape[1] * s) <= 1 and labels.shape == image.shape[:2]


def test_out_of_fold_pixels_pool_the_folds_caches(tmp_path):
    """The calibration's pixels are the folds' own held-out pixels (cached per fold), obstacle = building,
    tree or small obstacle."""
    k = len(PHOTO_CLASSES)
    folds = []
    for i in range(2):
        d = tmp_path / f"fold{i}"
        d.mkdir()
        (d / "fold.json").write_text(json.dumps({"hold_out": list(FOLDS[i])}))
        probs = np.full((3, k), 1 / k, np.float32)
        np.savez(d / "oof.npz", probs=probs, y=np.array([0, PHOTO_CLASSES.index("tree"), 2]))
        folds.append(d)
    p, truth, probs, y = out_of_fold_pixels(folds)
    assert len(p) == 6 and np.allclose(p, 3 / k) and probs.shape == (6, k) and y.tolist() == [0, 5, 2] * 2
    assert truth.tolist() == [False, True, False] * 2


def test_summary_pools_pixels_and_crowns():
    """Dubai figures are pooled over pixels (a big image weighs more), NEON centres over crowns."""
    dubai = {"dubai": True, "n_building": 100, "n_open": 100, "building_occupied": 1.0, "open_flyable": 0.5,
             **{f"{w}_{c}": 1 for w in ("inter", "union") for c in ("building", "land", "road", "vegetation", "water")}}
    small = {**dubai, "n_building": 300, "building_occupied": 0.0}
    neon = {"dubai": False, "n_crowns": 3, "centres_occupied": 1.0, "centres_in_tree": 1.0, "occupied_share": 0.5,
            "crown_share": 0.2}
    text = summary([dubai, small, neon], ("ignore", "building", "land", "road", "vegetation", "water"))
    assert "building occupied 25.0 %" in text and "road+land flyable 50.0 %" in text
    assert "centres occupied 100.0 %" in text and "+30.0 pts" in text


def test_bench_scores_the_neon_test_part_from_its_wheel_folder(tmp_path, monkeypatch, capsys):
    """The lead's end-of-session command (``--part test``) reads the NEON test tile from its wheel's folder and
    scores it. Run on a drawn stand-in under the test tile's file names (never the real tile): dark round
    crowns on sand, listed in a ``*_truth.csv`` as deepforest writes it."""
    import copy

    import cv2

    import benchmarks.bench_perception_real as bench
    from app.perception import realdata
    from benchmarks.bench_perception_real import main

    # the tile that was session 6's test part (spent since it was scored); its entry names its wheel and truth csv
    entry = next(e for e in split()["neon"]["test"] + split()["neon"]["spent"] if "boxes" in e)
    patched = copy.deepcopy(split())
    patched["neon"]["test"] = [entry]
    monkeypatch.setattr(realdata, "split", lambda: patched)
    monkeypatch.setattr(bench, "split", lambda: patched)
    rng = np.random.default_rng(1)
    image = np.clip(rng.normal(175, 12, (160, 160, 3)), 0, 255).astype(np.uint8)
    rows = ["image_path,xmin,xmax,ymin,ymax,label"]
    for x, y in ((40, 40), (110, 60), (70, 120)):
        cv2.circle(image, (x, y), 18, (40, 70, 35), -1)
        rows.append(f"{entry['image']},{x - 18},{x + 18},{y - 18},{y + 18},Tree")
    cv2.imwrite(str(tmp_path / entry["image"]), image[..., ::-1])
    (tmp_path / entry["boxes"]).write_text("\n".join(rows) + "\n")
    monkeypatch.setenv("AGENTICSWARM_NEON_DATA_" + entry["wheel"].rsplit("-", 1)[-1].replace(".", "_"), str(tmp_path))
    assert main(["--part", "test", "--skip-altrender", "--skip-dubai"]) == 0
    out = capsys.readouterr().out
    assert "NEON test (2018_SJER_3_252000_4107000_image_477[0.0:1.0]; 3 crowns" in out
    assert "calibration of the photo model (test:" in out


def test_pale_crowns_recolour_the_crowns_only_and_leave_the_crops_as_they_were(monkeypatch):
    """``--pale-crowns`` makes half of the NEON crops' crowns grey and bright (texture kept), touches no ground
    pixel, and draws from its own generator: the crops, their labels and the ground pixels are those of a run
    without it."""
    import tools.perception.photo_training as pt

    rng = np.random.default_rng(3)
    image = np.clip(rng.normal(120, 15, (120, 160, 3)), 0, 255).astype(np.uint8)
    image[..., 1] += 20  # green ground
    labels = np.zeros((120, 160), np.int16)
    labels[30:70, 40:90] = PHOTO_CLASSES.index("tree")
    image[30:70, 40:90] = (30, 60, 30)  # a dark crown
    monkeypatch.setattr(pt, "real_examples", lambda part, rng, dubai=True: iter([(image, 0.1, labels)]))
    plain = list(pt.neon_crops("train", np.random.default_rng(0), n_crops=8))
    pale = list(pt.neon_crops("train", np.random.default_rng(0), n_crops=8, pale=np.random.default_rng(5)))
    changed = 0
    for (a, mpp_a, la), (b, mpp_b, lb) in zip(plain, pale):
        assert mpp_a == mpp_b and np.array_equal(la, lb) and a.shape == b.shape
        tree = la == PHOTO_CLASSES.index("tree")
        assert np.array_equal(a[~tree], b[~tree])
        if not np.array_equal(a[tree], b[tree]):
            changed += 1
            assert b[tree].mean() > a[tree].mean() + 60  # bright
            assert np.ptp(b[tree].reshape(-1, 3).mean(axis=0)) < 20  # grey: channels close
    assert 0 < changed < len(plain)
