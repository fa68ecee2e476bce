"""tools/devrender (issue 13): development scenes that load, whose truth is sound, and that repeat byte for byte."""

from __future__ import annotations

import json

import numpy as np
import pytest

from app.domain.ontology import CLASS_PLANNING
from app.domain.scenario import Scenario
from tools.devrender.__main__ import main
from tools.devrender.canvas import clip_polygon, mask_polygons
from tools.devrender.check import agreement, check_scene, digest
from tools.devrender.render import cast_shadows
from tools.devrender.scene import generate


@pytest.mark.parametrize(("scene", "seed", "mpp"), [("disaster", 3, 0.1), ("suburb", 5, 0.5)])
def test_scene_loads_truth_is_sound_and_pads_are_clear(tmp_path, scene, seed, mpp):
    assert main(["--out", str(tmp_path), "--scene", scene, "--seed", str(seed), "--mpp", str(mpp),
                 "--size", "160"]) == 0
    d = tmp_path / f"{scene}_{seed}"
    assert check_scene(d) == []
    spec = Scenario.model_validate(json.loads((d / "scenario.json").read_text()))
    assert spec.meters_per_pixel == mpp and 2 <= len(spec.fleet.uavs) <= 5
    truth = json.loads((d / "truth.json").read_text())["objects"]
    labels = {o["label"] for o in truth}
    assert "landing_pad" in labels and labels <= set(CLASS_PLANNING)
    assert all(o["planning"] == CLASS_PLANNING[o["label"]].value for o in truth)
    drawn: list = []
    generate(scene, seed, mpp, 160, keep=drawn)
    recall, precision = agreement(drawn[0], truth={"objects": truth})
    assert recall >= 0.9 and precision >= 0.9  # what stands in the drawing is an obstacle in the truth, and back
    first = digest(d)
    main(["--out", str(tmp_path / "again"), "--scene", scene, "--seed", str(seed), "--mpp", str(mpp), "--size", "160"])
    assert digest(tmp_path / "again" / f"{scene}_{seed}") == first
    main(["--out", str(tmp_path / "other"), "--scene", scene, "--seed", str(seed + 1), "--mpp", str(mpp),
          "--size", "160"])
    assert digest(tmp_path / "other" / f"{scene}_{seed + 1}") != first


def test_shadow_length_follows_height_and_sun():
    h = np.zeros((80, 80), np.float32)
    h[38:42, 38:42] = 10.0  # a 10 m pillar at 0.5 m/px, sun due south at 45 degrees: shadow ~20 px to the north
    s = cast_shadows(h, 0.5, np.pi, np.pi / 4)
    north = s[:38, 39:41].max(axis=1) > 0.5
    assert 17 <= int(north.sum()) <= 21 and s[43:, :].max() == 0.0
    low = cast_shadows(h, 0.5, np.pi, np.radians(20))
    assert int((low[:38, 39:41].max(axis=1) > 0.5).sum()) > int(north.sum())


def test_polygons_clip_to_the_image_and_holes_are_cut_out():
    clipped = clip_polygon(np.array([[-5.0, -5.0], [20.0, -5.0], [20.0, 5.0], [-5.0, 5.0]]), 10, 10)
    assert clipped[:, 0].min() == 0 and clipped[:, 0].max() == 10 and clipped[:, 1].min() == 0
    ring = np.zeros((60, 60), bool)
    ring[5:55, 5:55] = True
    ring[20:40, 20:40] = False
    (poly,) = mask_polygons(ring, 1.0)
    from tools.devrender.check import _fill
    filled = _fill(ring.shape, poly)
    assert not filled[25:35, 25:35].any() and filled[8:18, 8:52].all()


def test_bad_arguments_are_refused(capsys):
    with pytest.raises(SystemExit):
        main(["--out", "/tmp/x", "--scene", "moon"])
    assert "--scene must be one of" in capsys.readouterr().err
