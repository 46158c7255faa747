"""Zone reduction, the plan_rebounds contract, determinism, translation invariance, the CLI
and a regression on the authors' BTC scenes (skipped where ../shared is absent)."""

from __future__ import annotations

import dataclasses
import json
import math
import sys
import time
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))

from test_planner_rules import ORIGIN, SCENES, G, V, build_scene  # noqa: E402

from game.cells import Cell  # noqa: E402
from planner.rebound import PlanError, PlanResult, SearchParams, plan_rebounds  # noqa: E402
from planner.zones import (  # noqa: E402
    RepresentationError,
    ZoneGrid,
    check_representation,
    load_representation,
)

GROUND, HILL, PIG = Cell.GROUND, Cell.HILL, Cell.PIG


def overlap(a, b) -> float:
    return sum(max(0.0, min(y, d) - max(x, c)) for x, y in a for c, d in b)


def length(a) -> float:
    return sum(y - x for x, y in a)


# ------------------------------------------------------------------ zones
def test_zone_grid_types_solidity_and_normals():
    rep = np.zeros((8, 12, 3), np.uint8)
    rep[0:4, 0:4, 0] = HILL          # zone (0, 0) fully hill
    rep[4:8, 4:5, 0] = PIG           # zone (1, 1): 4 of 16 pixels pig -> solid at 0.25
    rep[0:1, 8:9, 0] = HILL          # zone (0, 2): 1 of 16 -> free
    rep[3, 0:4] = (HILL, 127, 0)     # the hill's bottom row faces down... stored as "up"
    rep[3, 0:2, 2] = 254             # two pixels (0, +127) image = down
    g = ZoneGrid(rep, 4, solid_fraction=0.25)
    assert g.shape == (3, 3)  # one extra row of ground below the image
    assert g.solid[0, 0] and g.types[0, 0] == HILL
    assert g.solid[1, 1] and g.types[1, 1] == PIG
    assert not g.solid[0, 2] and g.types[0, 2] == 0
    assert g.solid[2].all() and (g.types[2] == GROUND).all()
    # mean of 2 × down (0, −127 y-up) and 2 × up (0, +127) -> no net normal; ground faces up
    assert np.allclose(g.normal[0, 0], 0.0)
    assert np.allclose(g.normal[2, 1], (0.0, 1.0))
    assert g.contains_type(PIG)[1, 1] and not g.contains_type(PIG)[0, 0]


def test_zone_grid_anchor_is_a_zone_corner():
    rep = np.zeros((30, 40, 3), np.uint8)
    g = ZoneGrid(rep, 8, anchor=(13, 21))
    assert (g.x0, g.y0) == (-3, -3)
    assert g.corner(*g.zone_of(13, 21)) == (13.0, 21.0)


def test_bad_representations_raise_clear_errors(tmp_path):
    with pytest.raises(RepresentationError, match="expected an"):
        check_representation(np.zeros((4, 4), np.uint8))
    with pytest.raises(RepresentationError, match="uint8"):
        check_representation(np.zeros((4, 4, 3), np.float32))
    with pytest.raises(RepresentationError, match="no representation"):
        load_representation(tmp_path / "missing.png")


def test_plan_rejects_bad_input():
    rep, _ = build_scene(*SCENES["wall"])
    with pytest.raises(PlanError, match="origin"):
        plan_rebounds(rep, (-5, 10), (262, 224), V)
    with pytest.raises(PlanError, match="velocity"):
        plan_rebounds(rep, ORIGIN, (262, 224), 0.0)


# ------------------------------------------------------------------ contract, determinism
@pytest.fixture(scope="module")
def wall_plan():
    polys, pig = SCENES["wall"]
    rep, _ = build_scene(polys, pig)
    return rep, pig, plan_rebounds(rep, ORIGIN, pig, V, G, edge=8, max_expansions=8000)


def test_plan_result_contract(wall_plan):
    rep, pig, res = wall_plan
    assert isinstance(res, PlanResult)
    assert res.intervals and all(lo < hi for lo, hi in res.intervals)
    assert list(res.intervals) == sorted(res.intervals)
    assert all(a[1] < b[0] for a, b in zip(res.intervals, res.intervals[1:]))  # merged
    assert res.solutions and res.expansions <= 8000 and res.seconds > 0
    s = res.solutions[0]
    assert s.expansions == res.first_solution_expansions
    assert s.turn_points and all(0 <= x < rep.shape[1] for x, _ in s.turn_points)
    js = res.to_json()
    assert set(js) == {"intervals", "solutions", "expansions", "stop", "refine_angles",
                       "deadline_hit", "seconds"}
    assert set(js["solutions"][0]) == {"interval", "turn_points", "motions", "expansions"}
    assert js["stop"] == res.stop == "max_expansions" and not js["deadline_hit"]
    assert 0 < res.refine_angles == js["refine_angles"] < SearchParams().max_refine_angles
    with pytest.raises(dataclasses.FrozenInstanceError):
        res.expansions = 3  # frozen


def test_deterministic(wall_plan):
    rep, pig, res = wall_plan
    again = plan_rebounds(rep.copy(), ORIGIN, pig, V, G, edge=8, max_expansions=8000)
    assert again.intervals == res.intervals
    assert again.qualitative_intervals == res.qualitative_intervals
    assert [(s.interval, s.turn_points, s.expansions) for s in again.solutions] == \
        [(s.interval, s.turn_points, s.expansions) for s in res.solutions]


def test_deadline_stops_the_search(wall_plan):
    rep, pig, _ = wall_plan
    res = plan_rebounds(rep, ORIGIN, pig, V, G, max_expansions=50000, deadline=0.0,
                        refine=False)
    assert res.expansions == 0 and res.intervals == ()
    assert res.stop == "deadline" and res.deadline_hit


def _key(res: PlanResult):
    return (res.intervals, res.qualitative_intervals, res.expansions, res.stop,
            res.refine_angles, res.first_solution_expansions,
            [(s.interval, s.turn_points, s.expansions, s.motions, s.refined)
             for s in res.solutions], res.visited.tolist())


def test_result_is_the_same_with_a_generous_deadline_and_none(wall_plan):
    """Work is bounded by counts: a deadline that is not reached changes nothing (issue 10:
    the result must not depend on the machine's load)."""
    rep, pig, res = wall_plan
    late = plan_rebounds(rep, ORIGIN, pig, V, G, edge=8, max_expansions=8000,
                         deadline=time.monotonic() + 3600.0)
    assert _key(late) == _key(res)
    assert not late.deadline_hit and not res.deadline_hit


def test_search_stops_by_patience_not_by_the_clock(wall_plan):
    """With room to spare the search ends by its counted patience; the same twice."""
    rep, pig, _ = wall_plan
    params = SearchParams(patience=1500)
    a = plan_rebounds(rep, ORIGIN, pig, V, G, max_expansions=50000, refine=False,
                      params=params)
    b = plan_rebounds(rep, ORIGIN, pig, V, G, max_expansions=50000, refine=False,
                      params=params, deadline=time.monotonic() + 3600.0)
    assert a.stop == "patience" and a.expansions < 50000
    assert _key(a) == _key(b)
    last_new = max(s.expansions for s in a.solutions)
    assert a.expansions - last_new <= 1500 + params.batch_quota + 1


@pytest.mark.parametrize("bound", [1, 97, 500, 2500])
def test_expansion_bound_is_respected(wall_plan, bound):
    """``max_expansions`` is a hard count, and a bounded search is the prefix of a longer one:
    everything found before its last batch is what the longer search found by then."""
    rep, pig, _ = wall_plan
    full = plan_rebounds(rep, ORIGIN, pig, V, G, max_expansions=4000, refine=False)
    cut = plan_rebounds(rep, ORIGIN, pig, V, G, max_expansions=bound, refine=False)
    assert cut.expansions == bound and cut.stop == "max_expansions"
    assert len(cut.visited) == bound
    n = max(bound - SearchParams().batch_quota, 0)  # the batches before the last one
    assert cut.visited.tolist()[:n] == full.visited.tolist()[:n]
    early = [(s.interval, s.turn_points, s.expansions) for s in cut.solutions
             if s.expansions < bound]
    assert early == [(s.interval, s.turn_points, s.expansions) for s in full.solutions
                     if s.expansions < bound]


def test_refinement_angle_bound_is_respected(wall_plan):
    """The refinement flies at most ``max_refine_angles`` launch angles, the same ones every
    time (nearest to the candidates first); the default bound is not reached here."""
    rep, pig, res = wall_plan
    params = SearchParams(max_refine_angles=300)
    a = plan_rebounds(rep, ORIGIN, pig, V, G, edge=8, max_expansions=8000, params=params)
    b = plan_rebounds(rep, ORIGIN, pig, V, G, edge=8, max_expansions=8000, params=params)
    assert a.refine_angles == 300 < res.refine_angles
    assert _key(a) == _key(b)
    assert a.intervals and length(a.intervals) < length(res.intervals)
    # what the capped refinement keeps was confirmed by the full one
    for lo, hi in a.intervals:
        assert any(x - 1e-6 <= lo and hi <= y + 1e-6 for x, y in res.intervals)


def shift(rep: np.ndarray, dx: int, dy: int) -> np.ndarray:
    """Translate the scene content by (dx, dy) px; uncovered rows/columns repeat the border
    (the ground row at the bottom, background elsewhere)."""
    out = np.roll(rep, (dy, dx), axis=(0, 1))
    if dx > 0:
        out[:, :dx] = out[:, dx:dx + 1]
    elif dx < 0:
        out[:, dx:] = out[:, dx - 1:dx]
    if dy > 0:
        out[:dy] = 0
    elif dy < 0:
        out[dy:] = out[dy - 1:dy]
    return out


@pytest.mark.parametrize("dx,dy", [(3, 0), (5, -2)])
def test_translation_invariance_synthetic(wall_plan, dx, dy):
    rep, pig, res = wall_plan
    moved = plan_rebounds(shift(rep, dx, dy), (ORIGIN[0] + dx, ORIGIN[1] + dy),
                          (pig[0] + dx, pig[1] + dy), V, G, edge=8, max_expansions=8000)
    union = length(res.intervals) + length(moved.intervals) - overlap(res.intervals,
                                                                      moved.intervals)
    assert overlap(res.intervals, moved.intervals) / union >= 0.9


def test_qualitative_intervals_are_translation_invariant(wall_plan):
    """The zone grid is anchored at the launch point, so the qualitative search sees the same
    zones after a shift: its intervals agree (up to pixel rounding of the scene)."""
    rep, pig, _ = wall_plan
    a = plan_rebounds(rep, ORIGIN, pig, V, G, edge=8, max_expansions=6000, refine=False)
    b = plan_rebounds(shift(rep, 5, -2), (ORIGIN[0] + 5, ORIGIN[1] - 2), (pig[0] + 5, pig[1] - 2),
                      V, G, edge=8, max_expansions=6000, refine=False)
    assert a.solutions
    assert a.expansions == b.expansions
    flat_a = [v for s in a.solutions for v in s.interval]
    flat_b = [v for s in b.solutions for v in s.interval]
    assert flat_a == pytest.approx(flat_b, abs=1e-6)


def test_backpropagation_narrows_the_authors_interval(wall_plan):
    """Without propagation the launch interval is everything that reaches the first bounce
    (the authors' extraction); with it, the constraints after the bounce narrow it."""
    rep, pig, _ = wall_plan
    kw = dict(edge=8, max_expansions=6000, refine=False)
    narrow = plan_rebounds(rep, ORIGIN, pig, V, G, **kw)
    wide = plan_rebounds(rep, ORIGIN, pig, V, G, params=SearchParams(backpropagate=False), **kw)
    assert wide.solutions and narrow.solutions
    for lo, hi in narrow.intervals:
        assert any(a - 1e-6 <= lo and hi <= b + 1e-6 for a, b in wide.intervals)


# ------------------------------------------------------------------ CLI
def test_cli_plan_json_and_overlay(tmp_path, capsys):
    from PIL import Image

    from cornershot.cli import main

    polys, pig = SCENES["wall"]
    rep, _ = build_scene(polys, pig)
    path = tmp_path / "wall.png"
    Image.fromarray(rep).save(path)
    out = tmp_path / "overlay.png"
    rc = main(["plan", str(path), "--origin", f"{ORIGIN[0]},{ORIGIN[1]}", "--target",
               f"{pig[0]},{pig[1]}", "--velocity", str(V), "--max-expansions", "6000",
               "--json", "--overlay", str(out)])
    assert rc == 0
    js = json.loads(capsys.readouterr().out)
    assert js["intervals"] and js["expansions"] <= 6000
    assert all(lo < hi for lo, hi in js["intervals"])
    img = np.array(Image.open(out))
    assert img.shape == rep.shape and img.std() > 0
    rc = main(["plan", str(tmp_path / "nope.png"), "--origin", "1,1", "--target", "2,2",
               "--velocity", "70"])
    assert rc == 2 and "nope.png does not exist" in capsys.readouterr().err


def test_cli_plan_defaults_are_the_api_defaults(tmp_path, capsys):
    """One default (issue 16): ``cornershot plan`` gives plan_rebounds' own intervals."""
    from PIL import Image

    from cornershot.cli import main

    polys, pig = SCENES["wall"]
    rep, _ = build_scene(polys, pig)
    path = tmp_path / "wall.png"
    Image.fromarray(rep).save(path)
    rc = main(["plan", str(path), "--origin", f"{ORIGIN[0]},{ORIGIN[1]}", "--target",
               f"{pig[0]},{pig[1]}", "--velocity", str(V), "--gravity", str(G), "--json"])
    assert rc == 0
    js = json.loads(capsys.readouterr().out)
    api = plan_rebounds(load_representation(path), ORIGIN, pig, V, G)
    assert js["intervals"] == [[round(lo, 3), round(hi, 3)] for lo, hi in api.intervals]
    assert js["expansions"] == api.expansions and js["refine_angles"] == api.refine_angles
    # the constant-speed model of the paper is one flag away, and gives other intervals
    rc = main(["plan", str(path), "--origin", f"{ORIGIN[0]},{ORIGIN[1]}", "--target",
               f"{pig[0]},{pig[1]}", "--velocity", str(V), "--gravity", str(G), "--json",
               "--speed-ref", "0"])
    const = plan_rebounds(load_representation(path), ORIGIN, pig, V, G,
                          params=SearchParams(speed_ref=None))
    assert json.loads(capsys.readouterr().out)["intervals"] == \
        [[round(lo, 3), round(hi, 3)] for lo, hi in const.intervals]


@pytest.mark.parametrize("extra,needle", [
    (["--core", "-1"], "--core"),
    (["--speed-ref", "-2"], "--speed-ref"),
    (["--edge", "0"], "--edge"),
    (["-o", "/proc/nonexistent-dir/x.png"], "-o: cannot write"),
])
def test_cli_plan_bad_flags_give_one_line(tmp_path, capsys, extra, needle):
    from PIL import Image

    from cornershot.cli import main

    polys, pig = SCENES["wall"]
    rep, _ = build_scene(polys, pig)
    path = tmp_path / "wall.png"
    Image.fromarray(rep).save(path)
    rc = main(["plan", str(path), "--origin", f"{ORIGIN[0]},{ORIGIN[1]}", "--target",
               f"{pig[0]},{pig[1]}", "--velocity", str(V), "--max-expansions", "500", *extra])
    err = capsys.readouterr().err
    assert rc == 2
    assert err.startswith("cornershot plan: ") and needle in err and err.count("\n") == 1
    assert "Traceback" not in err


def test_cli_plan_garbage_png_gives_one_line(tmp_path, capsys):
    from cornershot.cli import main

    path = tmp_path / "broken.png"
    path.write_bytes(b"\x89PNG\r\n\x1a\n" + b"garbage" * 10)
    rc = main(["plan", str(path), "--origin", "1,1", "--target", "2,2", "--velocity", "70"])
    err = capsys.readouterr().err
    assert rc == 2 and err.startswith("cornershot plan: cannot read") and err.count("\n") == 1


# ------------------------------------------------------------------ BTC regression
def btc_scene(shared_dir: Path, name: str):
    btc = shared_dir / "btc"
    if not (btc / "scenes.json").is_file():
        pytest.skip(f"no BTC scenes in {btc}")
    cfg = json.loads((btc / "scenes.json").read_text())
    s = next(s for s in cfg["scenes"] if s["name"] == name)
    return load_representation(btc / s["image"]), s


# thresholds a little below what the default (disc bird, robust core) model measures:
# BTC-2 0.77 / 0.56, BTC-5 0.99 / 0.37, BTC-8 0.94 / 0.92 (benchmarks/RESULTS.md)
@pytest.mark.parametrize("name,min_p,min_r", [("BTC-2", 0.7, 0.5), ("BTC-5", 0.9, 0.3),
                                              ("BTC-8", 0.85, 0.85)])
def test_btc_regression_refined(shared_dir, name, min_p, min_r):
    rep, s = btc_scene(shared_dir, name)
    res = plan_rebounds(rep, s["origin"], s["target"], s["velocity"], s["gravity"],
                        s["restitution"], s["friction"], edge=8, max_expansions=20000)
    truth = s["possible_intervals_deg"]
    ov = overlap(res.intervals, truth)
    assert ov / length(res.intervals) >= min_p
    assert ov / length(truth) >= min_r


def test_btc4_qualitative_alone_hits_the_truth(shared_dir):
    rep, s = btc_scene(shared_dir, "BTC-4")
    res = plan_rebounds(rep, s["origin"], s["target"], s["velocity"], edge=8,
                        max_expansions=6000, refine=False)
    truth = s["possible_intervals_deg"]
    assert overlap(res.intervals, truth) > 0
    assert overlap(res.intervals, truth) / length(res.intervals) >= 0.9  # precise
    # the path bounces once, off the ground in front of the cup
    assert res.solutions[0].motions == ("BOUNCE",)
    x, y = res.solutions[0].turn_points[0]
    assert 131 < x < 238 and y > 370


def test_btc_translation_invariance(shared_dir):
    rep, s = btc_scene(shared_dir, "BTC-4")
    (ox, oy), (tx, ty) = s["origin"], s["target"]
    a = plan_rebounds(rep, (ox, oy), (tx, ty), s["velocity"], edge=8, max_expansions=6000)
    b = plan_rebounds(shift(rep, 4, -3), (ox + 4, oy - 3), (tx + 4, ty - 3), s["velocity"],
                      edge=8, max_expansions=6000)
    union = length(a.intervals) + length(b.intervals) - overlap(a.intervals, b.intervals)
    assert overlap(a.intervals, b.intervals) / union >= 0.9
    assert math.isclose(a.expansions, b.expansions, rel_tol=0.1)


def test_btc6_needs_and_finds_a_slide(shared_dir):
    """BTC-6 (the paper's sliding level): the upper truth interval is reached by sliding down
    the slab's slope onto the pig; the qualitative search finds such SLIDE paths."""
    rep, s = btc_scene(shared_dir, "BTC-6")
    res = plan_rebounds(rep, s["origin"], s["target"], s["velocity"], edge=8,
                        max_expansions=12000, refine=False)
    slides = [so for so in res.solutions if "SLIDE" in so.motions]
    assert slides
    assert overlap([so.interval for so in slides], [(56.5, 60.5)]) > 0
    # the slide starts on the slab's right face (x 590..690, descending to the right)
    x, y = slides[0].turn_points[0]
    assert 590 < x < 690 and 290 < y < 385


def test_bench_btc_defaults_are_the_planner_defaults():
    """One default (issue 16): ``bench btc`` measures what ``plan_rebounds`` does by default."""
    import argparse

    from benchmarks import btc
    from planner.defaults import MAX_EXPANSIONS

    parser = argparse.ArgumentParser()
    btc.add_arguments(parser)
    args = parser.parse_args([])
    p = SearchParams()
    assert (args.speed_ref, args.core, args.max_expansions) == \
        (p.speed_ref, p.core_deg, MAX_EXPANSIONS)


def test_btc4_command_line_equals_the_api(shared_dir, capsys):
    """The README's ``cornershot plan`` example on BTC-4 returns the bench's refined interval."""
    from cornershot.cli import main

    rep, s = btc_scene(shared_dir, "BTC-4")
    rc = main(["plan", str(shared_dir / "btc" / s["image"]), "--origin", "131,336",
               "--target", "238,352", "--velocity", "70", "--json"])
    assert rc == 0
    js = json.loads(capsys.readouterr().out)
    api = plan_rebounds(rep, s["origin"], s["target"], s["velocity"], s["gravity"],
                        s["restitution"], s["friction"])
    assert js["intervals"] == [[round(lo, 3), round(hi, 3)] for lo, hi in api.intervals]
    assert js["stop"] == "patience" and not js["deadline_hit"]
