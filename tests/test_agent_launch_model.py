"""The agent plays with the launch model of the game (issue 11, items 2 and 5): picked from the
dialect and the screenshot size, checked against the first flight the server shows, calibrated
between shots, overridden by ``--launch-model``, said in the log and in ``summary.json``.

The games here are the simulator in process (:class:`protocol.local.LocalClient`), speaking
the Science Birds dialect (whose ground truth carries the flight) or the aibirds dialect (no
ground truth, as the 2014 server: the flight is the trail vision sees in the next screenshot)
while flying birds with one model or the other — the cases ``cornershot serve --dialect
sciencebirds|aibirds --launch-model …`` make.
"""

from __future__ import annotations

import json
import logging

import pytest
from test_agent_fakes import FakeClient

from agent.config import PlayConfig
from agent.launch_model import ModelKeeper, free_flight, trail_of
from agent.records import EventLog
from agent.session import bundled_levels, play_round
from game.launch import get_model
from protocol.local import LocalClient
from protocol.messages import Dialect
from simulator.backend import SimulatorBackend
from simulator.levels import load_levels

SLING = (179, 262, 18, 73)


@pytest.fixture(scope="module")
def btc_levels():
    return load_levels(bundled_levels("btc_0[12]*.xml"))  # naive loses them: several shots


def _play(levels, sim_model: str, tmp_path, dialect: str = "sciencebirds", **cfg):
    client = LocalClient(lambda: SimulatorBackend(levels, launch_model=sim_model),
                         dialect=dialect)
    config = PlayConfig(**{"max_attempts": 1, "strict": True, **cfg})
    result = play_round(client, strategy="naive", config=config, out=tmp_path,
                        save_images=False)
    summary = json.loads((tmp_path / "summary.json").read_text())
    return result, summary


def test_the_first_flight_picks_the_model_the_game_flies_with(btc_levels, tmp_path):
    """The dialect says Science Birds, the birds fly the 2014 model: the first flight the
    ground truth shows fits the 2014 model, and from then on the agent aims with it."""
    result, summary = _play(btc_levels, "aibirds2014", tmp_path)
    models = [r.launch_model for r in result.records]
    assert models[0] == "sciencebirds" and set(models[1:]) == {"aibirds2014"}
    assert summary["launch_model"]["name"] == "aibirds2014"
    assert summary["launch_model"]["why"].startswith("the first flight fits aibirds2014 best")
    flights = [r.flight for r in result.records if r.flight]
    assert flights[0]["error_px"] > 3 and all(f["calibrated_error_px"] < 1 for f in flights)
    events = [json.loads(x) for x in (tmp_path / "events.jsonl").read_text().splitlines()]
    said = [e["model"] for e in events if e["event"] == "launch_model"]
    assert said == ["sciencebirds", "aibirds2014"]


def test_the_science_birds_model_predicts_the_simulated_science_birds_flight(btc_levels,
                                                                             tmp_path):
    result, summary = _play(btc_levels, "sciencebirds", tmp_path)
    assert {r.launch_model for r in result.records} == {"sciencebirds"}
    flights = [r.flight for r in result.records if r.flight]
    assert len(flights) >= 2 and all(f["error_px"] < 1.5 for f in flights)
    assert summary["launch_model"]["flights"] == flights


def test_launch_model_option_overrides_the_choice(btc_levels, tmp_path):
    result, summary = _play(btc_levels, "aibirds2014", tmp_path, launch_model="sciencebirds")
    assert {r.launch_model for r in result.records} == {"sciencebirds"}
    assert summary["launch_model"]["why"] == "--launch-model"


def test_screenshot_size_and_dialect_pick_the_model():
    events = EventLog(None)
    keeper = ModelKeeper(None, "aibirds", events)
    assert keeper.model.name == "aibirds2014"
    assert keeper.on_screenshot(640, 480) and keeper.model.name == "sciencebirds"
    assert not keeper.on_screenshot(840, 480)  # the first screenshot decided
    fixed = ModelKeeper("aibirds2014", "sciencebirds", events)
    assert not fixed.on_screenshot(640, 480) and fixed.model.name == "aibirds2014"


def test_a_server_that_answers_ground_truth_is_science_birds_unless_told():
    """The 2014 Chrome game's server has no ground truth (MIDs 61–64): a server in the aibirds
    dialect that answers it (``cornershot serve``, which flies Science Birds by default) is
    taken for Science Birds before the first shot; a fixed model or a fitted flight stays."""
    events = EventLog(None)
    keeper = ModelKeeper(None, "aibirds", events)
    assert keeper.on_ground_truth() and keeper.model.name == "sciencebirds"
    assert "ground truth" in keeper.why
    assert not keeper.on_ground_truth()  # already Science Birds: nothing changes
    fixed = ModelKeeper("aibirds2014", "aibirds", events)
    assert not fixed.on_ground_truth() and fixed.model.name == "aibirds2014"


def test_the_full_policy_aims_its_first_shot_with_the_model_of_a_ground_truth_server(
        tmp_path):
    """``cornershot play`` against ``cornershot serve`` (aibirds dialect, Science Birds'
    launch, ground truth answered): the first shot is already aimed with Science Birds' model
    and wins a level that needs an exact shot (std_01's open pig, first shot)."""
    levels = load_levels(bundled_levels("std_01*.xml"))
    client = LocalClient(lambda: SimulatorBackend(levels, launch_model="sciencebirds"),
                         dialect="aibirds")
    config = PlayConfig(max_attempts=1, strict=True, think_seconds=1.0, think_workers=1)
    result = play_round(client, strategy="full", config=config, out=tmp_path,
                        save_images=False)
    assert result.records[0].launch_model == "sciencebirds"
    assert result.levels[0]["won"] and result.levels[0]["shots"] == 1


def test_a_bounce_is_not_part_of_the_flight_and_odd_ground_truth_has_no_trail():
    model = get_model("aibirds2014")
    release = (-491, 539)
    flight = model.fly(SLING, release)
    xs = range(int(flight.origin[0]) + 20, 700, 15)
    trail = [(x, float(flight.y_at(x))) for x in xs]
    bounce = [(715.0, trail[-1][1] - 30.0), (730.0, trail[-1][1] - 50.0)]
    assert free_flight(trail + bounce) == trail
    assert trail_of({"features": "nonsense"}) == [] and trail_of(None) == []
    assert trail_of([{"features": [{"properties": {"label": "Trajectory"},
                                    "geometry": {"coordinates": [[1, 2], [3, "x"]]}}]}]) == []


def test_a_client_without_ground_truth_is_never_asked_for_it(caplog):
    """The 2014 server has no ground truth: in the aibirds dialect the agent never asks."""
    from test_agent_fakes import REBOUND_DX, FakeClock, decide_full, fake_policy, fake_see

    from agent.loop import Agent

    client = FakeClient([None, REBOUND_DX], birds=2, trail=[(200.0, 250.0)] * 9)
    clock = FakeClock()
    caplog.set_level(logging.INFO)
    Agent(client, fake_policy(decide_full), see=fake_see,
          config=PlayConfig(strict=True, settle_poll_s=0.01), draw=lambda *a: a[0],
          clock=clock, sleep=clock.sleep).play()
    assert "get_ground_truth_without_screenshot" not in client.calls
    client = FakeClient([None], birds=2, trail=[(200.0, 250.0)] * 9,
                        dialect=Dialect.SCIENCEBIRDS)
    Agent(client, fake_policy(decide_full), see=fake_see,
          config=PlayConfig(strict=True, settle_poll_s=0.01), draw=lambda *a: a[0],
          clock=clock, sleep=clock.sleep).play()
    assert client.calls["get_ground_truth_without_screenshot"] >= 1


@pytest.mark.parametrize("sim_model", ["sciencebirds", "aibirds2014"])
def test_without_ground_truth_the_trail_picks_and_calibrates_the_model(btc_levels, tmp_path,
                                                                       sim_model):
    """The aibirds dialect (the 2014 server: no ground truth) starts with the 2014 model; the
    trail vision traces in the screenshot after the first shot picks the model the birds fly
    with, and every flight calibrates it within 1 px RMS; the next flights are predicted
    within 1 px."""
    result, summary = _play(btc_levels, sim_model, tmp_path, dialect="aibirds",
                            ground_truth="off")  # as the 2014 server: none to probe
    models = [r.launch_model for r in result.records]
    assert models[0] == "aibirds2014" and set(models[1:]) == {sim_model}
    assert summary["launch_model"]["name"] == sim_model
    flights = summary["launch_model"]["flights"]
    assert len(flights) >= 2 and {f["source"] for f in flights} == {"screenshot"}
    assert all(f["calibrated_error_px"] <= 1.0 for f in flights)
    assert all(f["error_px"] <= 1.0 for f in flights[1:])
    if sim_model == "sciencebirds":
        assert flights[0]["error_px"] > 3
        assert summary["launch_model"]["why"].startswith("the first flight fits sciencebirds")
    events = [json.loads(x) for x in (tmp_path / "events.jsonl").read_text().splitlines()]
    said = [e["model"] for e in events if e["event"] == "launch_model"]
    assert said == (["aibirds2014", "sciencebirds"] if sim_model == "sciencebirds"
                    else ["aibirds2014"])


def test_a_trail_counts_only_for_the_shot_expected():
    """Only the first scene after a shot made without ground truth is that shot's flight."""
    keeper = ModelKeeper(None, "aibirds", EventLog(None))
    model = get_model("sciencebirds")
    release = (-200, 700)
    flight = model.fly(SLING, release)
    trail = [(x, float(flight.y_at(x))) for x in range(int(flight.origin[0]) + 30, 600, 10)]
    assert keeper.on_trail(trail) == (False, None)          # no shot expected
    keeper.expect_trail(SLING, release)
    assert keeper.on_trail(()) == (False, None)              # that scene showed none
    assert keeper.on_trail(trail) == (False, None)           # the expectation is used up
    keeper.expect_trail(SLING, release)
    changed, check = keeper.on_trail(trail)
    assert changed and keeper.model.name == "sciencebirds" and check is not None
    assert check.source == "screenshot" and check.calibrated_error_px < 0.5
    fixed = ModelKeeper("aibirds2014", "aibirds", EventLog(None))
    fixed.expect_trail(SLING, release)
    fixed.on_trail(trail)
    assert fixed.model.name == "aibirds2014"                 # --launch-model: only calibrated


def test_a_slide_along_a_roof_is_not_part_of_the_free_flight():
    """A bird that lands on a roof and slides leaves the parabola without turning sharply:
    only the parabola's part is the free flight."""
    model = get_model("aibirds2014")
    release = (-491, 539)
    flight = model.fly(SLING, release)
    xs = range(int(flight.origin[0]) + 20, 560, 10)
    arc = [(x, float(flight.y_at(x))) for x in xs]
    slide = [(arc[-1][0] + 10 * k, arc[-1][1] + 0.5 * k) for k in range(1, 15)]
    assert len(arc) <= len(free_flight(arc + slide)) <= len(arc) + 2
