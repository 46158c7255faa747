"""The playing loop against an in-memory fake game: no sockets, no real time.

Every run is strict (a bug swallowed by a resilience boundary fails the test) except in the
tests of the fallbacks themselves, which say ``strict=False``."""

from __future__ import annotations

import json

import pytest
from test_agent_fakes import (
    DIRECT_DX,
    REBOUND_DX,
    FakeClient,
    FakeClock,
    decide_full,
    decide_naive,
    fake_policy,
    fake_see,
    make_plan,
)

from agent.config import PlayConfig
from agent.connection import Backoff
from agent.loop import Agent
from agent.records import ShotLog
from protocol.gamestate import GameState

FAST = Backoff(initial_s=0.01, factor=2.0, max_delay_s=0.05, max_tries=4)


def run(client, decide=decide_full, out=None, clock=None, draw=None, see=fake_see, **cfg):
    clock = clock or FakeClock()
    config = PlayConfig(**{"backoff": FAST, "settle_poll_s": 0.01, "strict": True, **cfg})
    agent = Agent(
        client,
        fake_policy(decide),
        see=see,
        config=config,
        shot_log=None if out is None else ShotLog(out),
        draw=draw or (lambda image, scene, plan, label: image),
        clock=clock,
        sleep=clock.sleep,
    )
    return agent, agent.play()


def _events(folder) -> list[dict]:
    """The event lines of a records folder, without the launch model's (said at every start)."""
    lines = [json.loads(x) for x in (folder / "events.jsonl").read_text().splitlines()]
    return [e for e in lines if e["event"] != "launch_model"]


def test_full_wins_rebound_levels_naive_does_not():
    levels = [REBOUND_DX, REBOUND_DX, DIRECT_DX]
    _, full = run(FakeClient(levels))
    _, naive = run(FakeClient(levels), decide=decide_naive)
    assert [lv["won"] for lv in full.levels] == [True, True, False]
    assert [lv["won"] for lv in naive.levels] == [False, False, True]
    assert full.levels[0] == {
        "level": 1, "won": True, "score": 30_000, "shots": 1, "methods": ["rebound"]
    }
    assert full.total_score == 60_000 and full.levels_won == 2
    assert full.exit_code == 0 and full.stop_reason == "done"


def test_lost_level_restarts_then_moves_on_after_max_attempts():
    client = FakeClient([None, REBOUND_DX], birds=2)
    _, result = run(client, max_attempts=2)
    # level 1: two attempts of two shots each, the second attempt by restartLevel
    assert result.levels[0] == {
        "level": 1, "won": False, "score": 0, "shots": 4, "methods": ["rebound"] * 4
    }
    assert result.levels[1]["won"]
    names = [c[0] for c in client.log if c[0] in ("load_level", "restart_level")]
    assert names == ["load_level", "restart_level", "load_level"]
    assert [c[1] for c in client.log if c[0] == "load_level"] == [1, 2]


def test_shots_use_the_plan_focus_release_and_tap():
    client = FakeClient([REBOUND_DX])
    _, result = run(client, decide=lambda s, b: make_plan("rebound", REBOUND_DX, tap_ms=787))
    assert client.shots == [(188, 273, REBOUND_DX, 40, 0, 787)]
    rec = result.records[0]
    assert (rec.focus, rec.release, rec.tap_ms, rec.interval_deg) == (
        (188, 273), (88, 313), 787, (10.0, 12.5)
    )


def test_records_log_every_shot_and_resume_skips_won_levels(tmp_path):
    levels = [REBOUND_DX, None]
    _, first = run(FakeClient(levels, birds=2), out=tmp_path, max_attempts=1)
    lines = [json.loads(x) for x in (tmp_path / "shots.jsonl").read_text().splitlines()]
    assert [(r["shot"], r["level"], r["state_after"]) for r in lines] == [
        (1, 1, "WON"), (2, 2, "PLAYING"), (3, 2, "LOST")
    ]
    rec = lines[0]
    for key in ("screenshot", "overlay", "scene", "target", "method", "interval_deg",
                "release", "tap_ms", "state_after", "score", "decision_s"):
        assert key in rec
    assert rec["scene"]["sling"] == [179, 262, 18, 73] and rec["score"] == 20_000
    assert (tmp_path / rec["screenshot"]).is_file() and (tmp_path / rec["overlay"]).is_file()
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["levels_won"] == 1 and summary["total_score"] == 20_000

    # the same --out again: level 1 is known won, shot numbers continue
    client = FakeClient(levels, birds=2)
    _, second = run(client, out=tmp_path, max_attempts=2)
    assert [c[1] for c in client.log if c[0] == "load_level"] == [2]
    lines = [json.loads(x) for x in (tmp_path / "shots.jsonl").read_text().splitlines()]
    assert [r["shot"] for r in lines] == [1, 2, 3, 4, 5]
    assert second.levels[0]["won"] and second.levels[0]["score"] == 20_000
    events = [json.loads(x)["event"] for x in (tmp_path / "events.jsonl").read_text().splitlines()]
    assert "resumed" in events


def test_torn_last_line_is_skipped_on_resume(tmp_path):
    run(FakeClient([REBOUND_DX]), out=tmp_path)
    with (tmp_path / "shots.jsonl").open("a") as fh:
        fh.write('{"shot": 2, "level": 1, "sta')
    slog = ShotLog(tmp_path)
    assert [r["shot"] for r in slog.records()] == [1]
    assert slog.next_shot_number() == 2


def test_no_sling_zooms_out_retries_then_skips_the_level():
    client = FakeClient([REBOUND_DX, REBOUND_DX], blank={1: 99})
    agent, result = run(client, out=None)
    assert not result.levels[0]["won"] and result.levels[0]["shots"] == 0
    assert result.levels[1]["won"]
    zooms = [c for c in client.log if c[0] == "fully_zoom_out"]
    assert len(zooms) == 2 + 2  # one per load, plus two retries on level 1
    assert agent.chooser.stats[1].attempts == 1


def test_no_sling_after_retries_reuses_the_last_sling(tmp_path):
    # level 2's screens stay blank: the sling seen in level 1 is reused
    client = FakeClient([REBOUND_DX, REBOUND_DX], blank={2: 99})
    _, result = run(client, out=tmp_path)
    assert [lv["won"] for lv in result.levels] == [True, True]
    rec = [json.loads(x) for x in (tmp_path / "shots.jsonl").read_text().splitlines()][1]
    assert rec["fallbacks"][-1] == "reused last sling"
    assert rec["scene"]["sling"] == [179, 262, 18, 73]


def test_one_blank_screenshot_is_survived_by_looking_again():
    client = FakeClient([REBOUND_DX], blank={1: 1})
    _, result = run(client)
    assert result.levels[0]["won"]
    assert result.records[0].fallbacks == ("no sling (blank screenshot): zoom out",)


def test_failing_decide_gives_the_naive_fallback_or_raises_when_strict(tmp_path):
    def broken_decide(scene, budget):
        raise RuntimeError("planner exploded")

    client = FakeClient([None], birds=1)
    _, result = run(client, decide=broken_decide, max_attempts=1, strict=False, out=tmp_path)
    rec = result.records[0]
    assert (rec.method, rec.choice, rec.fallbacks) == ("naive", "fallback", ("naive shot",))
    assert rec.reason.startswith("fallback: choosing failed: RuntimeError: planner exploded; "
                                 "official naive agent")
    events = [json.loads(x) for x in (tmp_path / "events.jsonl").read_text().splitlines()]
    assert [e["error"] for e in events if e["event"] == "decide_failed"] == ["RuntimeError"]
    with pytest.raises(RuntimeError, match="planner exploded"):
        run(FakeClient([None], birds=1), decide=broken_decide, max_attempts=1)


def test_failing_vision_is_a_scene_without_a_sling_or_raises_when_strict():
    def broken_see(image):
        raise ValueError("bad pixels")

    _, result = run(FakeClient([REBOUND_DX]), see=broken_see, strict=False)
    assert not result.levels[0]["won"] and result.levels[0]["shots"] == 0
    # nothing could be played: not a "done" with exit 0
    assert result.exit_code == 1 and result.stop_reason.startswith("nothing played")
    with pytest.raises(ValueError, match="bad pixels"):
        run(FakeClient([REBOUND_DX]), see=broken_see)


def test_failing_overlay_costs_the_overlay_only_or_raises_when_strict(tmp_path):
    def broken_draw(image, scene, plan, label):
        raise IndexError("a bug in the drawing")

    _, result = run(FakeClient([REBOUND_DX]), out=tmp_path, draw=broken_draw, strict=False)
    assert result.levels[0]["won"]
    rec = json.loads((tmp_path / "shots.jsonl").read_text().splitlines()[0])
    assert rec["overlay"] is None and (tmp_path / rec["screenshot"]).is_file()
    with pytest.raises(IndexError):
        run(FakeClient([REBOUND_DX]), out=tmp_path / "strict", draw=broken_draw)


def test_connection_lost_mid_level_reconnects_and_resumes(tmp_path):
    # the second shot's reply never comes: the connection is reset
    client = FakeClient([None, REBOUND_DX], birds=3, faults={"shoot": [2]})
    _, result = run(client, out=tmp_path, max_attempts=1)
    assert result.exit_code == 0
    assert [lv["won"] for lv in result.levels] == [False, True]
    assert client.calls["configure"] == 2 and client.calls["connect"] == 2
    # after the reconnect level 1 is replayed from the start
    assert [c[1] for c in client.log if c[0] == "load_level"] == [1, 1, 2]
    events = _events(tmp_path)
    assert [e["event"] for e in events][:2] == ["connection_lost", "reconnected"]
    shots = [json.loads(x) for x in (tmp_path / "shots.jsonl").read_text().splitlines()]
    # every shot is logged: 1 before the drop, the cut one (marked), 3 after, then level 2
    assert len(shots) == 1 + 1 + 3 + 1 == len(client.shots) + 1
    assert [s["state_after"] for s in shots][:3] == ["PLAYING", "CONNECTION_LOST", "PLAYING"]
    assert shots[1]["accepted"] is False


def test_connect_retries_with_backoff_and_gives_up_cleanly():
    clock = FakeClock()
    client = FakeClient([REBOUND_DX], connect_failures=2)
    _, result = run(client, clock=clock)
    assert result.levels[0]["won"]
    assert clock.slept[:2] == [0.01, 0.02]

    clock = FakeClock()
    _, result = run(FakeClient([REBOUND_DX], connect_failures=99), clock=clock)
    assert result.exit_code == 1 and result.stop_reason == "connection lost"
    assert clock.slept == [0.01, 0.02, 0.04, 0.05]


def test_a_level_that_always_drops_is_abandoned():
    client = FakeClient([REBOUND_DX, REBOUND_DX], faults={"shoot": [1, 2, 3]})
    _, result = run(client)
    assert [lv["won"] for lv in result.levels] == [False, True]


def test_termination_byte_saves_and_exits_zero(tmp_path):
    client = FakeClient([None, REBOUND_DX], birds=3, terminate=("shoot", 3))
    _, result = run(client, out=tmp_path)
    assert result.exit_code == 0 and result.stop_reason == "terminated"
    shots = [json.loads(x) for x in (tmp_path / "shots.jsonl").read_text().splitlines()]
    # the two shots made, then the one whose request met the termination byte
    assert len(shots) == 3 == len(client.shots) + 1
    assert [s["state_after"] for s in shots] == ["PLAYING", "PLAYING", "TERMINATED"]
    events = [json.loads(x)["event"] for x in (tmp_path / "events.jsonl").read_text().splitlines()]
    assert events[-1] == "terminated"
    assert json.loads((tmp_path / "summary.json").read_text())["levels_won"] == 0


def test_termination_during_configure_is_clean():
    _, result = run(FakeClient([REBOUND_DX], terminate=("configure", 1)))
    assert result.exit_code == 0 and result.stop_reason == "terminated" and result.levels == []


def test_time_left_is_spent_revisiting_the_level_with_most_to_gain():
    # each clock reading costs 0.5 s; the server gives 1 minute
    clock = FakeClock(tick=0.5)
    client = FakeClient([REBOUND_DX, REBOUND_DX], time_limit_min=1, best=[90_000, 0])
    agent, result = run(client, clock=clock, max_attempts=1)
    # level 1 has 60000 to gain, level 2 nothing: one revisit of level 1, then done
    assert [c[1] for c in client.log if c[0] == "load_level"] == [1, 2, 1]
    assert agent.chooser.stats[1].revisits == 1 and result.stop_reason == "done"


def test_time_limit_stops_the_round():
    clock = FakeClock(tick=2.0)  # every clock reading costs 2 s of a 1-minute cap
    client = FakeClient([None] * 6)
    _, result = run(client, clock=clock, max_attempts=3, time_limit_min=1)
    assert result.stop_reason == "time limit" and result.exit_code == 0
    loads = [c[1] for c in client.log if c[0] in ("load_level", "restart_level")]
    assert len(loads) < 6 * 3
    # the per-level budget moved the agent on before the first level's 3 attempts were used
    assert [c[1] for c in client.log if c[0] == "load_level"][:2] == [1, 2]


def test_the_server_not_the_agent_clock_ends_the_round():
    """The server's 1-minute limit shapes budgets, but only its termination byte ends the
    round: the agent plays on past its own estimate of the end (here 80+ s) until the server
    says so (before: it stopped 5 s before its own estimate)."""
    clock = FakeClock(tick=2.0)
    client = FakeClient([None] * 6, time_limit_min=1, terminate=("shoot", 40))
    _, result = run(client, clock=clock, max_attempts=3)
    assert result.stop_reason == "terminated" and result.exit_code == 0
    assert len(client.shots) == 39 and result.seconds > 80


def test_no_time_limit_means_no_revisits():
    client = FakeClient([REBOUND_DX, REBOUND_DX], best=[90_000, 0])
    _, result = run(client)
    assert [c[1] for c in client.log if c[0] == "load_level"] == [1, 2]


def test_settle_waits_for_two_identical_screenshots():
    class Wobbly(FakeClient):
        """The scene moves for three screenshots after each shot."""

        def shoot(self, *a, **k):
            self.moving = 3
            return super().shoot(*a, **k)

        def do_screenshot(self):
            img = super().do_screenshot()
            if getattr(self, "moving", 0) > 0:
                self.moving -= 1
                img[5, 5] = 50 * self.moving + 40
                img[10:40, 10:80] = 50 * self.moving
            return img

    client = Wobbly([None], birds=2)
    _, result = run(client, max_attempts=1)
    # after shot 1: screenshots until two agree (moving 2,1,0 then 0), reused for shot 2
    after_first = client.log.index(("shoot", 188, 273, REBOUND_DX, 40, 0, 0))
    later = [c[0] for c in client.log[after_first + 1:]]
    assert later[: later.index("shoot")].count("do_screenshot") == 4
    assert result.records[0].state_after == "PLAYING"


def test_levels_option_restricts_play():
    client = FakeClient([REBOUND_DX] * 5)
    _, result = run(client, levels=(2, 4, 9))
    assert [lv["level"] for lv in result.levels] == [2, 4]
    assert [c[1] for c in client.log if c[0] == "load_level"] == [2, 4]


@pytest.mark.parametrize("state", [GameState.MAIN_MENU, GameState.LEVEL_SELECTION])
def test_menu_during_level_reloads_it(state):
    class Menu(FakeClient):
        def shoot(self, *a, **k):
            ok = super().shoot(*a, **k)
            if self.state == GameState.PLAYING and not getattr(self, "done", False):
                self.done = True
                self.state = state  # a pop-up menu appears
            return ok

    client = Menu([None, REBOUND_DX], birds=2)
    _, result = run(client, max_attempts=1)
    assert [c[1] for c in client.log if c[0] == "load_level"] == [1, 1, 2]
    assert result.levels[1]["won"]


def test_an_unexpected_error_costs_one_level_not_the_round(tmp_path):
    class Buggy(FakeClient):
        def get_my_score(self):
            raise KeyError("a bug in the client")  # a won level is still won

        def do_screenshot(self):
            if self.level == 1 and self.calls.get("do_screenshot", 0) == 0:
                self.calls["do_screenshot"] = 1
                raise IndexError("a bug in the screenshot")
            return super().do_screenshot()

    client = Buggy([REBOUND_DX, REBOUND_DX])
    _, result = run(client, out=tmp_path, max_attempts=1, strict=False)
    assert result.exit_code == 0
    assert [lv["won"] for lv in result.levels] == [False, True]
    events = [json.loads(x) for x in (tmp_path / "events.jsonl").read_text().splitlines()]
    assert [e["error"] for e in events if e["event"] == "error"] == ["IndexError"]
    assert [e["event"] for e in events].count("score_failed") == 1
    shots = [json.loads(x) for x in (tmp_path / "shots.jsonl").read_text().splitlines()]
    assert [(s["level"], s["state_after"]) for s in shots] == [(2, "WON")]


def test_too_many_unexpected_errors_stop_the_round():
    class Broken(FakeClient):
        def load_level(self, level):
            raise RuntimeError("always")

    _, result = run(Broken([REBOUND_DX] * 9), max_attempts=1, strict=False)
    assert result.exit_code == 1 and result.stop_reason == "errors"
    with pytest.raises(RuntimeError, match="always"):
        run(Broken([REBOUND_DX] * 9), max_attempts=1)


def test_rejected_team_stops_with_exit_code_1():
    class Rejecting(FakeClient):
        def configure(self, team_id):
            super().configure(team_id)
            return (0, 0, 3)

    _, result = run(Rejecting([REBOUND_DX]))
    assert (result.exit_code, result.stop_reason, result.levels) == (1, "rejected", [])


# --- memory: think harder, never repeat a miss, replay what worked --------------------------
class TwoPigs(FakeClient):
    """Pig 1 dies to dx −100, then pig 2 to dx −50; the screenshot carries the pig count."""

    def _start(self, level):
        super()._start(level)
        self.pigs = 2

    def do_screenshot(self):
        img = super().do_screenshot()
        img[0, 0, 2] = self.pigs
        return img

    def shoot(self, fx, fy, dx, dy, t1=0, t2=0, fast=False, polar=False):
        self._call("shoot", fx, fy, dx, dy, t1, t2)
        self.shots.append((fx, fy, dx, dy, t1, t2))
        self.birds_left -= 1
        if (self.pigs, dx) in ((2, REBOUND_DX), (1, DIRECT_DX)):
            self.pigs -= 1
        if self.pigs == 0:
            self.state = GameState.WON
            self.scores[self.level - 1] = 10_000 * (1 + self.birds_left)
        elif self.birds_left == 0:
            self.state = GameState.LOST
        return True


def see_pigs(image):
    from game.scene import Pig, Scene

    n = int(image[0, 0, 2])
    pigs = tuple(Pig(400.0 + 100 * k, 300.0, 8.0) for k in range(n))
    return Scene(image.shape[1], image.shape[0], fake_see(image).sling, "", pigs=pigs)


def test_memory_replays_hits_thinks_deeper_after_a_miss_and_explores():
    def decide(scene, budget):
        # the quick plan always shoots −100; only a deep think (budget >= 4 s) finds −50
        if budget >= 4.0 and len(scene.pigs) == 1:
            return make_plan("rebound", DIRECT_DX)
        return make_plan("rebound", REBOUND_DX)

    client = TwoPigs([None], birds=2)
    clock = FakeClock()
    agent = Agent(client, fake_policy(decide, memory=True, deep_budget_s=4.0), see=see_pigs,
                  config=PlayConfig(backoff=FAST, max_attempts=2, plan_budget_s=1.0,
                                    deep_budget_s=4.0, strict=True),
                  clock=clock, sleep=clock.sleep)
    result = agent.play()
    assert result.levels[0]["won"]
    # attempt 1: hit pig 1, miss pig 2 (LOST); attempt 2: replay the hit, then think deeper
    assert [r.choice for r in result.records] == ["quick", "quick", "remembered", "deep"]
    assert [s[2] for s in client.shots] == [REBOUND_DX, REBOUND_DX, REBOUND_DX, DIRECT_DX]


def test_memory_explores_when_every_plan_missed(tmp_path):
    client = FakeClient([DIRECT_DX], birds=3)
    clock = FakeClock()
    policy = fake_policy(decide_full, memory=True, deep_budget_s=4.0,
                         explore=lambda s, b: make_plan("naive", DIRECT_DX),
                         ideas={"fan": lambda s, b: [make_plan("fan", -77)]})
    agent = Agent(client, policy, see=fake_see, shot_log=ShotLog(tmp_path, save_images=False),
                  config=PlayConfig(backoff=FAST, plan_budget_s=1.0, deep_budget_s=4.0,
                                    strict=True),
                  clock=clock, sleep=clock.sleep)
    result = agent.play()
    assert result.levels[0]["won"]
    # the rebound plan missed; deep gave the same plan; the fan's run missed; explore hit
    assert [r.choice for r in result.records] == ["quick", "fan", "explore"]
    assert [s[2] for s in client.shots] == [REBOUND_DX, -77, DIRECT_DX]
    # the policy thought deep once, worked each idea out once, and said so in the event log
    assert policy.thinker.calls == [("quick", 1.0), ("quick", 4.0), ("arc", 4.0), ("fan", 4.0),
                                    ("sweep", 4.0), ("explore", 1.0)]
    events = [e["event"] for e in _events(tmp_path)]
    assert events == ["deep_think", "arc_ideas", "fan_ideas", "sweep_ideas", "explore"]


def test_an_idea_that_fails_is_worked_out_once_and_the_shot_falls_back():
    def broken_fan(scene, budget):
        raise ZeroDivisionError("fan bug")

    client = FakeClient([DIRECT_DX], birds=3)
    clock = FakeClock()
    policy = fake_policy(decide_full, memory=True, ideas={"fan": broken_fan},
                         explore=lambda s, b: make_plan("naive", DIRECT_DX))
    agent = Agent(client, policy, see=fake_see, config=PlayConfig(backoff=FAST, strict=False),
                  clock=clock, sleep=clock.sleep)
    result = agent.play()
    # quick missed; the fan raised: that shot is the naive fallback; then the sweep (none)
    # and explore — the broken fan is not asked again
    assert [r.choice for r in result.records][:2] == ["quick", "fallback"]
    assert [c for c, _ in policy.thinker.calls].count("fan") == 1


def test_an_end_screen_before_the_first_shot_is_not_a_result():
    class Stale(FakeClient):
        """After loading level 1 it keeps showing the previous WON screen once, then twice."""

        def load_level(self, level):
            ok = super().load_level(level)
            self.stale = getattr(self, "stale", 0) + 1
            if level == 1 and self.stale == 1:
                self.state = GameState.WON  # shown once: a reload fixes it
            if level == 2:
                self.state = GameState.LOST  # for ever: the level is given up, not lost
            return ok

    client = Stale([REBOUND_DX, REBOUND_DX])
    agent, result = run(client, max_attempts=1)
    assert result.levels[0] == {"level": 1, "won": True, "score": 30_000, "shots": 1,
                                "methods": ["rebound"]}
    assert result.levels[1]["won"] is False and result.levels[1]["shots"] == 0
    assert agent.chooser.stats[2].losses == 1  # abandoned for this pass
    assert [c[1] for c in client.log if c[0] == "load_level"] == [1, 1, 2, 2]
