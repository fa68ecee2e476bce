"""The fusion's extra cues in one ordered list (app.perception.cues): order, stages, and the hooks."""

import numpy as np
import pytest

from app.domain.semantic import SemanticMap
from app.perception import cues
from app.perception.cues import CUES, MAP, OBJECTS, PROBABILITY, STAGES, Cue, Fusion, run_cues


def test_the_list_runs_in_pipeline_order():
    assert [c.name for c in CUES] == ["shadows", "pixel_objects", "roads"]
    ranks = [STAGES.index(c.stage) for c in CUES]
    assert ranks == sorted(ranks)  # listed as they run: a new cue goes where its stage is
    assert len({c.name for c in CUES}) == len(CUES)


def test_run_cues_applies_only_its_stage_in_list_order(monkeypatch):
    seen = []

    def mark(name):
        def apply(f):
            seen.append(name)
            f.marks[name] = len(seen)
        return apply

    monkeypatch.setattr(cues, "CUES", (Cue("a", OBJECTS, mark("a")), Cue("b", MAP, mark("b")),
                                       Cue("c", OBJECTS, mark("c"))))
    smap = SemanticMap(image_size=(8, 8), meters_per_pixel=1.0, objects=[])
    out = run_cues(OBJECTS, Fusion(smap, None, 1.0))
    assert seen == ["a", "c"] and out.marks == {"a": 1, "c": 2}
    assert run_cues(PROBABILITY, Fusion(smap, None, 1.0)).marks == {}
    with pytest.raises(ValueError, match="unknown cue stage"):
        run_cues("later", Fusion(smap, None, 1.0))


def test_each_hook_goes_through_the_list(monkeypatch):
    """perceive_scene (MAP), add_group_objects (OBJECTS) and fuse_route (PROBABILITY) call run_cues."""
    from app.perception import cue_objects, pretrained, scene

    calls = []

    def spy(stage, fusion):
        calls.append(stage)
        return fusion

    for module in (scene, cue_objects, pretrained):
        monkeypatch.setattr(module, "run_cues", spy)

    class Backend:
        def perceive(self, image, *, meters_per_pixel, classes):
            return SemanticMap(image_size=(image.shape[1], image.shape[0]), meters_per_pixel=meters_per_pixel,
                               objects=[])

    image = np.zeros((16, 16, 3), np.uint8)
    scene.perceive_scene(Backend(), image, meters_per_pixel=0.5, targeted_grounding=False)
    assert calls == [MAP]
    smap = SemanticMap(image_size=(16, 16), meters_per_pixel=0.5, objects=[])
    probs = np.zeros((4, 4, 2), np.float32)
    key = next(iter(cue_objects.OBJECT_KEYS))
    cue_objects.add_group_objects(smap, probs, ["a", "b"], 2.0, meters_per_pixel=0.5, key=key, image_rgb=image)
    assert calls == [MAP, OBJECTS]
    if not pretrained.HEAD_WEIGHTS.is_file():
        return
    head = pretrained.PretrainedHead()
    head.fuse_route(smap, np.full((64, 64, 3), 120, np.uint8), 0.5, "synthetic")
    assert calls == [MAP, OBJECTS, PROBABILITY]
