"""The agent's world source: the server's ground truth rebuilt where it answers, vision's scene
rebuilt where it does not, and a shot simulated there wins in the game."""

from __future__ import annotations

from typing import Any

import pytest

from agent.observe import SeenWorld, trail_of
from game.launch import get_model
from protocol.errors import ProtocolError
from protocol.local import LocalClient
from simulator.backend import SimulatorBackend
from simulator.levels import bundled_level_paths, load_level
from strategy.physics.think import PhysicsChooser, ThinkConfig
from vision.pipeline import analyse


def _client(name: str, model: str = "sciencebirds") -> tuple[SimulatorBackend, LocalClient]:
    """The level served in-process, birds flying with ``model`` (the simulator's default)."""
    path = next(p for p in bundled_level_paths() if str(p).endswith(name))
    backend = SimulatorBackend([load_level(path)], launch_model=model)
    client = LocalClient(backend)
    client.connect()
    client.configure(1)
    client.load_level(1)
    return backend, client


class _NoTruth:
    """A client whose server does not answer ground-truth requests."""

    def __init__(self) -> None:
        self.asked = 0

    def get_ground_truth_without_screenshot(self) -> Any:
        self.asked += 1
        raise ProtocolError("ground-truth reply: expected JSON, got empty text")


@pytest.mark.parametrize("model", ["aibirds2014", "sciencebirds"])
def test_the_ground_truth_is_rebuilt_and_a_shot_simulated_there_wins(model: str):
    backend, client = _client("btc_04_ceiling_pit.xml", model)
    scene = analyse(client.do_screenshot())
    sight = SeenWorld(client)(scene)
    assert sight is not None and sight.source == "truth"
    assert len(sight.level.pigs) == 1 and sight.sling == backend.sling_box()
    # 3 s: the demo's budget (at 2 s, 78 rollouts, btc_04's 0.3–1° windows under the 2014
    # model leave only shots that win in half the worlds)
    plan = PhysicsChooser(get_model(model), ThinkConfig(think_seconds=3.0, lookahead=False,
                                                        safety_factor=100.0)  # counted work
                          ).choose(scene, sight)
    assert backend.play_release(plan.release, plan.tap_ms)["state"] == "WON"
    after = SeenWorld(client)(analyse(client.do_screenshot()))
    assert after is None or after.trail_px   # the flight's trail comes with the truth


def test_without_ground_truth_vision_is_rebuilt_and_truth_no_longer_asked():
    _backend, client = _client("std_02_wood_hut.xml")
    scene = analyse(client.do_screenshot())
    lines: list[str] = []
    fake = _NoTruth()
    seen = SeenWorld(fake, events=lambda event, message, *a, **k: lines.append(event))  # type: ignore[arg-type]
    for _ in range(3):
        sight = seen(scene)
        assert sight is not None and sight.source == "vision" and sight.level.pigs
    assert fake.asked == 2 and seen.truth is False and lines == ["no_truth", "no_truth"]
    assert SeenWorld(fake, truth=False, vision=False)(scene) is None


def test_the_trail_is_read_from_the_ground_truth():
    gt = [{"type": "FeatureCollection", "features": [
        {"properties": {"label": "Ground", "yindex": 394}},
        {"properties": {"label": "Trajectory"},
         "geometry": {"type": "MultiPoint", "coordinates": [[200, 300], [210, 295]]}}]}]
    assert trail_of(gt) == ((200.0, 300.0), (210.0, 295.0)) and trail_of([{}]) == ()
