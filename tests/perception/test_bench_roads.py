"""bench_perception_real's road figure: open road (free in the reference) against every road pixel."""

from __future__ import annotations

import pytest

from app.perception.evaluation import truth_map
from benchmarks.bench_perception_real import road_and_pads


def rect(oid: str, label: str, x0: int, y0: int, x1: int, y1: int) -> dict:
    return {"id": oid, "label": label, "bbox": [x0, y0, x1, y1],
            "polygon": [[x0, y0], [x1, y0], [x1, y1], [x0, y1]]}


def test_the_road_under_a_car_is_not_open_road():
    """A 100x20 px road with a 20x20 px car on it: a prediction that marks exactly the car leaves all open road
    flyable, while the older figure counts the car's pixels as road lost."""
    truth = {"objects": [rect("road", "road", 0, 40, 99, 59), rect("car", "vehicle", 40, 40, 59, 59)]}
    shape, mpp = (100, 100), 0.1
    pred = truth_map({"objects": [rect("car", "vehicle", 40, 40, 59, 59)]}, image_size=(100, 100), meters_per_pixel=mpp)
    out = road_and_pads(pred, truth, shape, mpp, meta={})
    assert out["road_flyable"] == pytest.approx(1.0)
    assert out["road_flyable_all"] == pytest.approx(0.8, abs=0.02)
    # a prediction that marks the whole road loses all of it, either way
    whole = truth_map({"objects": [rect("wall", "wall", 0, 40, 99, 59)]}, image_size=(100, 100), meters_per_pixel=mpp)
    both = road_and_pads(whole, truth, shape, mpp, meta={})
    assert both["road_flyable"] == 0.0 and both["road_flyable_all"] == 0.0
