"""Simulated physics: pigs die when hit, walls stop birds, levels settle, runs repeat exactly."""

from __future__ import annotations

from pathlib import Path

import pytest

from simulator.levels import Level, load_levels, parse_level
from simulator.world import PhysicsParams, World, WorldError

G_BIRD = 0.48 * 9.81   # the birds' launch gravity (science-birds.md §1.3), u/s²


def make_level(objects: str, birds: tuple[str, ...] = ("BirdRed",)) -> Level:
    """A width-2 AIBirds-style level (sling at (-8, -2.5)) with the given GameObjects."""
    bird_tags = "".join(f'<Bird type="{b}"/>' for b in birds)
    return parse_level(
        '<Level width="2"><Camera x="0" y="2" minWidth="20" maxWidth="30">'
        f'<Birds>{bird_tags}</Birds><Slingshot x="-8" y="-2.5"><GameObjects>{objects}'
        "</GameObjects></Level>"
    )


def aim(world: World, target: tuple[float, float], vx: float = 6.0) -> tuple[float, float]:
    """Launch velocity (vx, vy) whose parabola from the sling's rest point passes ``target``."""
    x0, y0 = world.bird_rest
    t = (target[0] - x0) / vx
    return (vx, (target[1] - y0 + 0.5 * G_BIRD * t * t) / t)


def settled(level: Level) -> World:
    world = World(level)
    world.run_until_stable(10.0)
    assert world.is_stable()
    return world


EXPOSED_PIG = '<Pig type="BasicSmall" material="" x="-3" y="-3.275" rotation="0" />'


def test_direct_hit_kills_an_exposed_pig_and_scores() -> None:
    world = settled(make_level(EXPOSED_PIG, ("BirdRed", "BirdRed")))
    assert world.birds_waiting == ("BirdRed", "BirdRed") and world.pigs_left == 1
    world.launch(aim(world, (-3.0, -3.275)), G_BIRD)
    assert world.birds_waiting == ("BirdRed",)
    world.run_until_stable()
    assert world.pigs_left == 0 and world.outcome == "won"
    killed = [e for e in world.last_events if e.what == "killed"]
    assert len(killed) == 1 and killed[0].points == 5000 and killed[0].type == "BasicSmall"
    assert world.score == 5000 + 10000          # plus the unused bird
    traj = world.trajectory
    assert traj[0] == world.bird_rest and len(traj) > 10
    assert min(abs(x + 3.0) + abs(y + 3.275) for x, y in traj) < 0.6     # it went there


def test_a_tall_wall_protects_the_pig_behind_it() -> None:
    # A stone wall of four SquareHoles (3.36 units high) at x = -4.5, the pig behind it.
    wall = "".join(
        f'<Block type="SquareHole" material="stone" x="-4.5" y="{-3.08 + 0.84 * i:.2f}" />'
        for i in range(4)
    )
    world = settled(make_level(wall + EXPOSED_PIG))
    world.launch(aim(world, (-3.0, -3.275)), G_BIRD)      # the flight the pig died to above
    world.run_until_stable()
    assert world.pigs_left == 1
    assert world.outcome == "lost"
    assert all(x < -4.0 for x, _ in world.trajectory)


def _play(level: Level, shots) -> tuple:
    world = settled(level)
    for velocity, tap in shots:
        world.launch(velocity, G_BIRD, tap)
        world.run_until_stable(15.0)
    return world.objects(), world.score, world.events, world.time


def test_same_level_and_shots_give_identical_results(shared_dir: Path) -> None:
    level = load_levels([shared_dir / "levels" / "sb038_given_level-04.xml"])[0]
    shots = [((9.0, 2.5), None), ((8.0, 4.0), 1.0)]
    first, second = _play(level, shots), _play(level, shots)
    assert first[0] == second[0]          # every vertex, angle and health bit for bit
    assert first[1:] == second[1:]
    assert first[1] > 0                    # the shots did hit something


def test_shared_levels_settle_without_casualties(shared_dir: Path) -> None:
    for level in load_levels(shared_dir / "levels"):
        world = World(level)
        seconds = world.run_until_stable(10.0)
        assert world.is_stable(), level.source
        assert seconds < 10.0, level.source
        assert world.pigs_left == len(level.pigs), level.source
        assert sum(o.kind == "block" for o in world.objects()) == len(level.blocks), level.source
        assert world.score == 0 and world.outcome == "playing"


def test_objects_describe_the_level() -> None:
    level = make_level(
        '<Block type="RectSmall" material="ice" x="0" y="-3.075" rotation="90" />'
        '<Block type="Circle" material="wood" x="2" y="-3.1" />'
        '<TNT type="" x="4" y="-3.17" />'
        '<Platform type="Platform" x="6" y="1" scaleX="2" />' + EXPOSED_PIG
    )
    world = World(level)
    objs = {o.type: o for o in world.objects()}
    rect = objs["RectSmall"]
    assert (rect.kind, rect.material, rect.shape) == ("block", "ice", "poly")
    xs = sorted(x for x, _ in rect.vertices)
    ys = sorted(y for _, y in rect.vertices)
    assert xs[-1] - xs[0] == pytest.approx(0.22) and ys[-1] - ys[0] == pytest.approx(0.85)
    assert rect.angle == pytest.approx(1.5707963, abs=1e-6) and rect.health == 1.0
    assert objs["Circle"].shape == "circle" and objs["Circle"].radius == pytest.approx(0.4)
    assert objs["BasicSmall"].kind == "pig" and objs["TNT"].kind == "tnt"
    plat = objs["Platform"]
    assert plat.kind == "platform" and plat.center == pytest.approx((6.0, 1.0))
    assert max(x for x, _ in plat.vertices) == pytest.approx(6.64)
    assert world.ground_y == -3.5 and world.sling_anchor == (-8.0, -2.5)
    assert world.bird_rest == pytest.approx((-8.15, -1.7))
    assert world.bird_on_sling.center == pytest.approx((-8.15, -1.7))
    assert all(o.kind != "bird" for o in world.objects())    # not simulated before launch


def test_launch_errors() -> None:
    world = World(make_level(EXPOSED_PIG))
    with pytest.raises(WorldError, match="not stable"):
        world.launch((5.0, 1.0), G_BIRD)
    world.run_until_stable()
    world.launch((-3.0, 1.0), G_BIRD)       # backwards: misses
    world.run_until_stable()
    assert world.outcome == "lost"
    with pytest.raises(WorldError):
        world.launch((5.0, 1.0), G_BIRD)


def test_tnt_explosion_kills_pigs_around_it() -> None:
    level = make_level(
        '<TNT type="" x="0" y="-3.17" />'
        '<Pig type="BasicSmall" x="1.0" y="-3.275" /><Pig type="BasicSmall" x="-1.0" y="-3.275" />'
    )
    world = settled(level)
    world.launch(aim(world, (0.0, -3.17)), G_BIRD)
    world.run_until_stable()
    whats = [e.what for e in world.last_events]
    assert "exploded" in whats and whats.count("killed") == 2
    assert world.outcome == "won" and world.score == 10000


def test_yellow_tap_speeds_up() -> None:
    world = settled(make_level(EXPOSED_PIG.replace('x="-3"', 'x="12"'), ("BirdYellow",)))
    world.launch((5.0, 3.0), G_BIRD, tap_time=0.5)
    world.step(20)
    (bird,) = [o for o in world._birds.values()]
    before = abs(bird.body.velocity)
    world.step(10)
    assert abs(bird.body.velocity) > before + 3.0
    assert [e.what for e in world.last_events] == ["launch", "tap"]


def test_blue_tap_splits_into_three() -> None:
    world = settled(make_level(EXPOSED_PIG.replace('x="-3"', 'x="12"'), ("BirdBlue",)))
    world.launch((5.0, 3.0), G_BIRD, tap_time=0.5)
    world.step(40)
    birds = [o for o in world.objects() if o.kind == "bird"]
    assert len(birds) == 3 and {b.type for b in birds} == {"BirdBlue"}
    ys = sorted(b.center[1] for b in birds)
    assert ys[2] - ys[0] > 0.1          # they fan out


def test_white_tap_drops_an_egg_that_breaks_the_block_below() -> None:
    level = make_level('<Block type="RectFat" material="wood" x="-4" y="-3.285" />'
                       + EXPOSED_PIG.replace('x="-3"', 'x="12"'), ("BirdWhite",))
    world = settled(level)
    tap = (-4.0 - world.bird_rest[0]) / 6.0            # right above the block
    world.launch(aim(world, (-4.0, 0.5)), G_BIRD, tap_time=tap)
    world.step(int(tap / world.params.dt) + 5)
    assert any(o.kind == "egg" for o in world.objects())
    world.run_until_stable()
    whats = [(e.what, e.type) for e in world.last_events]
    assert ("exploded", "Egg") in whats and ("destroyed", "RectFat") in whats


def test_black_bird_explodes_after_impact() -> None:
    level = make_level(
        '<Block type="RectFat" material="wood" x="-3" y="-3.285" />'
        '<Pig type="BasicSmall" x="-2" y="-3.275" /><Pig type="BasicSmall" x="12" y="-3.275" />',
        ("BirdBlack", "BirdRed"),
    )
    world = settled(level)
    world.launch(aim(world, (-3.0, -2.9)), G_BIRD)
    world.run_until_stable()
    whats = [(e.what, e.type) for e in world.last_events]
    assert ("exploded", "BirdBlack") in whats and ("killed", "BasicSmall") in whats


def test_objects_leaving_the_world_are_removed() -> None:
    world = settled(make_level(EXPOSED_PIG.replace('x="-3"', 'x="17"')))
    pig = next(o for o in world._objs.values() if o.kind == "pig")
    pig.body.velocity = (5.0, 0.0)
    world.step(20)
    assert world.pigs_left == 0
    assert [e.what for e in world.events][-1] == "killed"


def test_params_are_validated_and_configurable() -> None:
    with pytest.raises(ValueError):
        PhysicsParams(dt=0.0)
    world = World(make_level(EXPOSED_PIG), PhysicsParams(invulnerable_seconds=0.5))
    world.run_until_stable()
    assert world.is_stable() and world.time < 2.0


def test_flight_is_the_exact_parabola_of_the_launch() -> None:
    # The backend derives (velocity, gravity) from the AIBirds screen model: the free flight
    # must be that parabola, sampled once per 0.02 s step.
    world = settled(make_level(EXPOSED_PIG.replace('x="-3"', 'x="16"')))
    world.launch((7.0, 6.0), 4.0)
    world.step(100)
    x0, y0 = world.bird_rest
    for i, (x, y) in enumerate(world.trajectory):
        t = i * world.params.dt
        assert x == pytest.approx(x0 + 7.0 * t, abs=1e-9)
        assert y == pytest.approx(y0 + 6.0 * t - 2.0 * t * t, abs=1e-9)


def test_launch_from_a_given_origin_without_waiting() -> None:
    world = World(make_level(EXPOSED_PIG))
    world.step(int(2.0 / world.params.dt))      # past the 2 s of invulnerability after load
    world.launch((0.0, 0.0), G_BIRD, origin=(-3.0, -2.0), require_stable=False)
    world.run_until_stable()
    assert world.trajectory[0] == (-3.0, -2.0)
    assert world.pigs_left == 0                   # dropped straight onto the pig


def _rebound_ratio(objects: str, bird: str) -> float:
    """A bird dropped 1.5 units onto ``objects`` (or the ground): rebound / impact speed."""
    world = World(make_level(objects + '<Pig type="BasicSmall" x="16" y="-3.275" />', (bird,)))
    world.run_until_stable(10.0)
    top = -3.5 + (0.6 if objects else 0.0)  # the ground, or a RectBig lying on it
    world.launch((0.0, 0.0), G_BIRD, origin=(2.0, top + 1.5), require_stable=False)
    body = next(s.body for s, o in world._by_shape.items() if o.kind == "bird")
    down = up = 0.0
    for _ in range(80):  # the fall, the bounce and its apex
        world.step()
        down, up = min(down, body.velocity.y), max(up, body.velocity.y)
    return up / -down


def test_bounciness_mixes_as_unity_the_larger_of_the_two() -> None:
    # Unity: restitution max(e1, e2). The ground has 0: a bird keeps its own bounciness.
    assert _rebound_ratio("", "BirdRed") == pytest.approx(0.43, abs=0.03)
    assert _rebound_ratio("", "BirdYellow") == pytest.approx(0.16, abs=0.02)
    # Wood has 0, so wood under a yellow bird (0.16) still gives 0.16 (a mean would give 0.08,
    # a product or min 0); ice (0.2) gives more than the bird's own.
    block = '<Block type="RectBig" material="{}" x="2" y="-3.3" rotation="0" />'
    on_wood = _rebound_ratio(block.format("wood"), "BirdYellow")
    on_ice = _rebound_ratio(block.format("ice"), "BirdYellow")
    assert on_wood == pytest.approx(0.16, abs=0.02)
    assert on_ice > on_wood + 0.02


def test_friction_mixes_as_unity_the_geometric_mean() -> None:
    # Unity: friction sqrt(f1 * f2). Read the friction the solver uses in the contact between
    # a resting block and the ground (pymunk's arbiter), for two materials.
    params = PhysicsParams()
    for material in ("ice", "wood"):
        world = World(make_level(
            f'<Block type="RectBig" material="{material}" x="2" y="-3.39" rotation="0" />'
            '<Pig type="BasicSmall" x="16" y="-3.275" />'))
        world.run_until_stable(10.0)
        body = next(s.body for s, o in world._by_shape.items() if o.kind == "block")
        mixed: list[float] = []
        body.each_arbiter(lambda arb, out=mixed: out.append(arb.friction))
        assert mixed, f"the {material} block should rest on the ground"
        expected = (params.material(material).friction * params.ground_friction) ** 0.5
        assert mixed[0] == pytest.approx(expected, rel=1e-6), material
