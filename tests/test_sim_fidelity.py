"""Simulator fidelity where real levels need it: every shared level, mirrors, holes, no
tunnelling, the release delay, and Phy-Q's damage rules."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from protocol.backend import Shot
from simulator.backend import SimulatorBackend, settle
from simulator.levels import load_levels, parse_level
from simulator.params import PhysicsParams
from simulator.render import render
from simulator.world import World

HEAD = """<Level width="2"><Camera x="0" y="2" minWidth="20" maxWidth="30">
<Birds><Bird type="BirdRed"/></Birds><Slingshot x="-8" y="-2.5"><GameObjects>
<Pig type="BasicSmall" x="14" y="-3.265" />"""
TAIL = "</GameObjects></Level>"


def _level(objects: str) -> object:
    return parse_level(HEAD + objects + TAIL)


def test_every_shared_level_loads_renders_and_settles(shared_dir: Path) -> None:
    files = sorted((shared_dir / "levels").glob("*.xml")) + sorted(
        (shared_dir / "levels" / "phyq").glob("*.xml"))
    assert len(files) == 56
    for level in load_levels(files):
        world = World(level)
        settle(world)
        assert world.is_stable(), level.name
        for size in ((840, 480), (640, 480)):
            image = render(world, *size)
            assert image.shape == (size[1], size[0], 3) and image.std() > 5, level.name
    mirrored = next(lv for lv in load_levels(files) if lv.name == "3_8_1_1")
    assert any(p.scale_y < 0 for p in mirrored.platforms)


def test_a_mirrored_block_renders_mirrored() -> None:
    plain = World(_level('<Block type="Triangle" material="stone" x="2" y="-3.09" />'))
    mirror = World(_level('<Block type="Triangle" material="stone" x="2" y="-3.09" '
                          'scaleX="-1" />'))
    a, b = (render(w, style="flat", trajectory=False) for w in (plain, mirror))
    cx = int(round(840 / 2 + 28 * 2))            # the block's centre column, px
    grey = np.array(a[240 + 28 * 5 + 5, cx])     # a stone pixel inside the triangle
    ma = np.all(a == grey, axis=2)[:, cx - 14:cx + 14]
    mb = np.all(b == grey, axis=2)[:, cx - 14:cx + 14]
    assert ma.sum() > 100
    assert not np.array_equal(ma, mb)                        # the right angle moved …
    assert (ma != mb[:, ::-1]).sum() <= 0.05 * ma.sum()      # … to the mirror side
    # in the world too: the outline is the mirror image about the block's x
    va = next(o for o in plain.objects() if o.kind == "block").vertices
    vb = next(o for o in mirror.objects() if o.kind == "block").vertices
    assert sorted((round(4 - x, 9), round(y, 9)) for x, y in va) == sorted(
        (round(x, 9), round(y, 9)) for x, y in vb)


def test_square_hole_holds_a_pig_in_its_hole_and_triangle_hole_has_its_hole() -> None:
    """The hollow blocks are frames around their holes (NOV's second collider path): a small
    pig (collider 0.42) placed in a SquareHole's 0.46-unit hole stays inside it, where a solid
    square pushes it out."""
    objects = '<Block type="{t}" material="stone" x="2" y="-3.08" />' \
              '<Pig type="BasicSmall" x="2" y="-3.08" />'
    for kind, holds in (("SquareHole", True), ("SquareSmall", False)):
        world = World(_level(objects.format(t=kind)))
        world.step(50)
        block = next(o for o in world.objects() if o.kind == "block")
        pig = next(o for o in world.objects() if o.kind == "pig" and o.center[0] < 10)
        inside = math.hypot(pig.center[0] - block.center[0], pig.center[1] - block.center[1])
        assert (inside < 0.1) == holds, (kind, inside)
    world = World(_level('<Block type="TriangleHole" material="stone" x="2" y="-3.08" />'))
    tri = next(o for o in world._objs.values() if o.type == "TriangleHole")
    x, y = tri.body.position
    inside_d = [s.point_query((x + 0.01, y - 0.08)).distance for s in tri.shapes]
    frame = [s.point_query((x, y - 0.35)).distance for s in tri.shapes]
    assert min(inside_d) > 0 and min(frame) < 0        # the hole is empty, the frame solid
    from simulator.geometry import TRIANGLE_HOLE, local_outline
    from simulator.world import _area

    solid = _area(local_outline("TriangleHole"))
    assert tri.mass == pytest.approx(4.0 * 0.78 * (solid - _area(TRIANGLE_HOLE)))


def test_a_fast_bird_does_not_tunnel_through_a_thin_block() -> None:
    wall = '<Platform type="Platform" x="2" y="-2.5" scaleX="0.2" scaleY="3" />'  # 0.13 thin
    results = {}
    for name, params in (("adaptive", PhysicsParams()),
                         ("fixed", PhysicsParams(max_substeps=2))):
        world = World(_level(wall), params)
        settle(world)
        world.launch((100.0, 0.0), gravity=0.0, origin=(-1.3, -3.0))
        world.step(20)
        results[name] = max(p[0] for p in world.trajectory)
    assert results["adaptive"] < 2.0 < results["fixed"]     # fixed 2 substeps: it passes
    assert results["fixed"] > 10


def test_the_release_delay_t1_passes_simulated_time_first() -> None:
    backend = SimulatorBackend([_level("")], launch_model="sciencebirds")
    world = backend.world
    t0 = world.time
    release = backend.launch_model.release_point(backend.sling_box(), 30.0)
    backend.shoot(Shot(None, None, release[0], release[1], 500, 0), fast=True)
    launch = next(e for e in backend._world.events if e.what == "launch")
    assert launch.time - t0 == pytest.approx(0.5, abs=0.021)


def test_damage_follows_phyq_rules() -> None:
    p = PhysicsParams()
    assert p.block_life("RectSmall", "wood") == 50 and p.block_life("Circle", "stone") == 600
    assert p.pig("BasicMedium").life == 15 and p.tnt_life == 3
    world = World(_level('<Block type="RectFat" material="wood" x="2" y="-3.285" />'))
    settle(world)
    block = next(o for o in world._objs.values() if o.kind == "block")
    world.launch((8.0, 0.0), gravity=0.0, origin=(0.5, -3.285))
    world.step(25)
    lost = block.max_life - block.life
    # |v_rel| · m_bird · factor(wood 1) · 11.22 − defense(wood 2.5), once
    assert lost == pytest.approx(8.0 * 0.55 * 1.0 * 11.22 - 2.5, rel=0.05)
    assert block.alive


def test_one_red_bird_does_not_flatten_a_structure(shared_dir: Path) -> None:
    """Issue 11: one red bird destroyed 24 of 26 blocks of a template. Through every shared
    Phy-Q structure template (≥ 10 blocks), the worst of 12 launch angles destroys at most a
    third of the blocks."""
    worst = 0.0
    for path in sorted((shared_dir / "levels" / "phyq").glob("3_6_*.xml")):
        level = load_levels([path])[0]
        if len(level.blocks) < 10:
            continue
        for angle in range(0, 60, 5):
            backend = SimulatorBackend([level], launch_model="sciencebirds")
            backend.play_angle(float(angle))
            gone = sum(1 for e in backend.world.events if e.what == "destroyed")
            worst = max(worst, gone / len(level.blocks))
    assert 0 < worst <= 1 / 3 + 1e-9, worst


def test_camera_absurd_but_finite_values_are_refused_at_load(tmp_path: Path) -> None:
    from simulator.levels import LevelError, load_level

    path = tmp_path / "tiny.xml"
    path.write_text(HEAD.replace('maxWidth="30"', 'maxWidth="1e-300"').replace(
        'minWidth="20"', 'minWidth="1e-300"') + TAIL)
    with pytest.raises(LevelError, match=r"tiny.xml:1: <Camera> camera widths must satisfy"):
        load_level(path)
    path.write_text(HEAD.replace('x="14"', 'x="1e200"') + TAIL)
    with pytest.raises(LevelError, match=r"tiny.xml:3: <Pig> x must be within"):
        load_level(path)
    path.write_text(HEAD.replace('<Pig type', '<Block type="RectFat" material="wood" x="0" '
                                 'y="0" scaleX="0" /><Pig type') + TAIL)
    with pytest.raises(LevelError, match="scaleX must be"):
        load_level(path)


def test_the_loader_is_linear_on_hostile_input_and_refuses_huge_files(tmp_path: Path) -> None:
    """A never-closed tag with trailing spaces took 25 s at 50 KB (quadratic): now the work is
    linear. Timed with a generous bound and as a ratio (10× the input, ≤ 30× the time)."""
    import time

    from simulator.levels import MAX_LEVEL_BYTES, LevelError, load_level, parse_level

    def cost(n: int) -> float:
        hostile = "<Level " + " " * n + "\n" + "a" * n + "=\"" + "<!--" * 8 + "b" * n
        t0 = time.perf_counter()
        with pytest.raises(LevelError):
            parse_level(hostile)
        return time.perf_counter() - t0

    small, big = cost(100_000), cost(1_000_000)
    assert big < 5.0 and big < 30 * max(small, 1e-3)
    path = tmp_path / "huge.xml"
    path.write_bytes(b" " * (MAX_LEVEL_BYTES + 1))
    with pytest.raises(LevelError, match="more than a level may hold"):
        load_level(path)
    assert math.isfinite(big)


def test_zoom_in_narrows_the_view_and_shots_follow_the_pixels() -> None:
    from game.launch.sciencebirds import ScienceBirds

    near = parse_level(HEAD.replace('x="14"', 'x="1"') + TAIL)
    backend = SimulatorBackend([near], launch_model="sciencebirds")
    out_box = backend.sling_box()
    assert backend.zoom_in()
    cam = backend.camera()
    assert cam.ppu == pytest.approx(840 / 20) and cam.to_screen([[-15.0, 2.0]])[0][0] == 0.0
    box = backend.sling_box()
    assert box[3] > out_box[3]                        # the sling is drawn bigger
    assert backend.screenshot().shape == (480, 840, 3)
    pig = next(s for s in backend.view().sprites if s.kind == "pig")
    target = cam.to_screen([pig.circle[:2]])[0]
    assert 0 < target[0] < 840
    aim = ScienceBirds(px_per_unit=cam.ppu).aim(box, target)[0]
    backend.shoot(Shot(None, None, *aim.release))
    assert backend.world.pigs_left == 0
    assert backend.zoom_out() and backend.sling_box() == out_box


def test_render_and_sim_take_size_and_launch_model(tmp_path: Path) -> None:
    import json

    from PIL import Image

    from cornershot.cli import main
    from simulator.levels import bundled_level_paths

    level = next(p for p in bundled_level_paths() if p.stem.startswith("std_01"))
    png = tmp_path / "small.png"
    assert main(["render", str(level), "-o", str(png), "--size", "640x480",
                 "--launch-model", "sciencebirds"]) == 0
    assert Image.open(png).size == (640, 480)
    out = tmp_path / "run"
    assert main(["sim", str(level), "--shot", "6.1", "--out", str(out), "--every", "0",
                 "--launch-model", "sciencebirds"]) == 0
    assert json.loads((out / "outcome.json").read_text())["launch_model"] == "sciencebirds"
    assert main(["render", str(level), "-o", str(png), "--size", "640by480"]) == 2
