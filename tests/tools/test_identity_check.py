"""The identity check's comparison: a changed map or grid is reported, with the cells that lost an obstacle."""

from __future__ import annotations

import numpy as np

from tools.perception.identity_check import compare, flips


def _entry(map_sha: str, grid_sha: str) -> dict:
    return {"route": "render", "map_sha256": map_sha, "grid_sha256": grid_sha, "objects": 3, "occupied_share": 0.1,
            "cpu_s": 1.0}


def test_compare_reports_every_difference_and_nothing_else(tmp_path):
    before = {"a": _entry("m1", "g1"), "b": _entry("m2", "g2"), "gone": _entry("m3", "g3")}
    after = {"a": _entry("m1", "g1"), "b": _entry("m2x", "g2x"), "new": _entry("m4", "g4")}
    problems = compare(before, after)
    assert any(p.startswith("b: map_sha256") for p in problems) and any(p.startswith("b: grid_sha256") for p in problems)
    assert "gone: only in before" in problems and "new: only in after" in problems
    assert not any(p.startswith("a:") for p in problems)
    assert compare(before, before) == []
    grid_a, grid_b = np.zeros((4, 5), np.uint8), np.zeros((4, 5), np.uint8)
    grid_a[0, :3] = 2  # three occupied cells: two become free, one uncertain; one free cell becomes no-fly
    grid_b[0, 2] = 1
    grid_b[3, 4] = 3
    for folder, grid in (("before", grid_a), ("after", grid_b)):
        (tmp_path / folder).mkdir()
        np.savez_compressed(tmp_path / folder / "b.npz", cells=grid)
    assert flips(tmp_path / "before" / "b.npz", tmp_path / "after" / "b.npz") == \
        "3 cells obstacle -> passable, 1 passable -> obstacle, 4 changed of 20"
    problems = compare(before, after, (tmp_path / "before", tmp_path / "after"))
    assert "b: 3 cells obstacle -> passable, 1 passable -> obstacle, 4 changed of 20" in problems


def test_fingerprint_forces_the_route_through_the_segmenter():
    """A forced route replaces the gate's choice for the perception and is restored after (the segmenter calls
    ``route(image, meters_per_pixel)``: the tool raised TypeError when it replaced it by a one-argument lambda)."""
    from app.config import Settings
    from app.perception.factory import build_perception
    from tools.perception.identity_check import fingerprint

    backend = build_perception(Settings())
    gate_route = backend.route
    rng = np.random.default_rng(3)
    image = rng.integers(0, 255, (96, 128, 3), dtype=np.uint8)
    entry = fingerprint(backend, image, 0.25, "render")
    assert entry["route"] == "render" and len(entry["map_sha256"]) == 64
    assert backend.route == gate_route


def test_only_adds_passes_a_change_that_adds_obstacles_and_fails_one_that_frees_a_cell(tmp_path, capsys):
    """``compare --only-adds``: exit 0 when every changed grid only gained obstacles, 1 when a cell went from
    obstacle to passable or from uncertain to free; the totals line sums the images."""
    import json

    from tools.perception.identity_check import main

    base = np.zeros((4, 5), np.uint8)
    base[0, :2] = 2
    base[1, 0] = 1
    grids = {"added": base.copy(), "lost": base.copy(), "freed": base.copy()}
    grids["added"][2, :3] = 2  # three cells gain an obstacle, nothing is lost
    grids["lost"][0, 0] = 0
    grids["freed"][1, 0] = 0
    for case, after in grids.items():
        for folder, grid, sha in (("before", base, "g0"), ("after", after, "g1")):
            (tmp_path / case / folder).mkdir(parents=True)
            np.savez_compressed(tmp_path / case / folder / "x.npz", cells=grid)
            (tmp_path / case / f"{folder}.json").write_text(json.dumps({"x": _entry("m" + sha, sha)}))
    codes = {}
    for case in grids:
        d = tmp_path / case
        codes[case] = main(["compare", str(d / "before.json"), str(d / "after.json"), "--grids", str(d / "before"),
                            str(d / "after"), "--only-adds"])
        out = capsys.readouterr().out
        if case == "added":
            assert "in all (1 images with a changed grid of 1): 0 cells obstacle -> passable, 3 passable -> obstacle" in out
    assert codes == {"added": 0, "lost": 1, "freed": 1}
