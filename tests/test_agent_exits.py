"""Honest exits and bounded reconnects (issue 14, items 8, 10, 12): a round that played
nothing says so, reconnecting cannot eat the round, a server that ignores loadLevel after a
reconnect is played where it stands, and the command line says one line for bad input."""

from __future__ import annotations

import signal

import pytest
from test_agent_fakes import REBOUND_DX, FakeClient, FakeClock, decide_full, fake_policy, fake_see

from agent.config import PlayConfig
from agent.connection import Backoff
from agent.loop import Agent, note_signal
from protocol.errors import ConnectionLost, RequestTimeout

FAST = Backoff(initial_s=0.01, factor=2.0, max_delay_s=0.05, max_tries=4)


def run(client, clock=None, **cfg):
    clock = clock or FakeClock()
    config = PlayConfig(**{"backoff": FAST, "settle_poll_s": 0.01, "strict": True, **cfg})
    agent = Agent(client, fake_policy(decide_full), see=fake_see, config=config,
                  draw=lambda image, scene, plan, label: image, clock=clock, sleep=clock.sleep)
    return agent, agent.play()


# --- honest exits -------------------------------------------------------------------------------
def test_a_broken_server_that_let_nothing_be_played_exits_non_zero_saying_why():
    """Every shot request dropped: each level abandoned after 3 drops. Before: "done", 0."""
    client = FakeClient([REBOUND_DX, REBOUND_DX], faults={"shoot": list(range(1, 50))})
    _, result = run(client)
    assert result.exit_code == 1
    assert result.stop_reason.startswith("nothing played: every level was abandoned")
    assert "level 1: the connection dropped 3 times" in result.stop_reason
    assert "level 2: the connection dropped 3 times" in result.stop_reason


def test_a_server_that_refuses_every_level_exits_non_zero():
    class Refusing(FakeClient):
        def load_level(self, level):
            self._call("load_level", level)
            return False

    _, result = run(Refusing([REBOUND_DX, REBOUND_DX]))
    assert result.exit_code == 1 and "the server would not load it" in result.stop_reason


def test_a_round_with_some_levels_played_is_done():
    client = FakeClient([REBOUND_DX, REBOUND_DX], faults={"shoot": [2, 3, 4]})
    _, result = run(client)
    assert result.exit_code == 0 and result.stop_reason == "done"
    assert [lv["won"] for lv in result.levels] == [True, False]


def test_nothing_left_to_play_on_resume_is_done(tmp_path):
    from agent.records import ShotLog

    first_clock = FakeClock()
    Agent(FakeClient([REBOUND_DX]), fake_policy(decide_full), see=fake_see,
          config=PlayConfig(backoff=FAST, strict=True), shot_log=ShotLog(tmp_path),
          draw=lambda *a: a[0], clock=first_clock, sleep=first_clock.sleep).play()
    clock = FakeClock()
    result = Agent(FakeClient([REBOUND_DX]), fake_policy(decide_full), see=fake_see,
                   config=PlayConfig(backoff=FAST, strict=True), shot_log=ShotLog(tmp_path),
                   draw=lambda *a: a[0], clock=clock, sleep=clock.sleep).play()
    assert result.exit_code == 0 and result.stop_reason == "done" and not result.records


# --- reconnecting is bounded ----------------------------------------------------------------
class Gone(FakeClient):
    """Plays one shot, then the server is gone: every later connect is refused."""

    def connect(self):
        if self.calls.get("shoot", 0) >= 1:
            self.calls["connect"] = self.calls.get("connect", 0) + 1
            raise ConnectionLost("connection refused (injected)")
        super().connect()


def test_reconnecting_stops_when_the_round_budget_is_spent():
    """Ten tries of 30 s backoff are 5 minutes; with a 60 s budget the agent gives up after
    the tries that fit (before: all ten, whatever the round had left)."""
    clock = FakeClock()
    slow = Backoff(initial_s=30.0, factor=1.0, max_delay_s=30.0, max_tries=10)
    client = Gone([None], faults={"shoot": [1]})
    agent, result = run(client, clock=clock, backoff=slow, reconnect_budget_s=60.0)
    assert result.exit_code == 1 and result.stop_reason == "connection lost"
    assert sum(clock.slept) <= 60.0 and clock.slept.count(30.0) == 2
    assert agent.connection.reconnect_s <= 60.0


def test_without_a_budget_every_try_is_made():
    clock = FakeClock()
    slow = Backoff(initial_s=30.0, factor=1.0, max_delay_s=30.0, max_tries=10)
    _, result = run(Gone([None], faults={"shoot": [1]}), clock=clock, backoff=slow,
                    reconnect_budget_s=None)
    assert result.stop_reason == "connection lost" and clock.slept.count(30.0) == 10


class IgnoresLoadAfterReconnect(FakeClient):
    """The 2014 server after a drop: reconnect and configure work, loadLevel never answers —
    and the game still shows the level it was on (a reconnect does not reset the browser)."""

    def connect(self):
        self.calls["connect"] = self.calls.get("connect", 0) + 1
        self.log.append(("connect",))
        self.connected = True

    def load_level(self, level):
        if self.calls.get("connect", 0) > 1:
            self._call("load_level", level)
            self.connected = False
            raise RequestTimeout("no complete reply to loadLevel (21) within 15 s")
        return super().load_level(level)


def test_an_unanswered_load_falls_back_to_the_level_the_server_shows():
    """Before: loadLevel timed out after every reconnect until the level was abandoned."""
    client = IgnoresLoadAfterReconnect([REBOUND_DX], birds=3, faults={"shoot": [1]})
    agent, result = run(client)
    assert result.levels[0]["won"] and result.exit_code == 0
    names = [c[0] for c in client.log]
    timeout_at = names.index("load_level", names.index("load_level") + 1)
    assert names[timeout_at + 1:timeout_at + 5] == ["connect", "configure", "get_current_level",
                                                    "get_game_state"]
    assert client.calls["load_level"] == 2  # the first load, then the unanswered one


# --- the command line ------------------------------------------------------------------------
@pytest.mark.parametrize("argv, says", [
    (["play", "--timeout", "0"], "timeout"),
    (["play", "--levels", "3-1"], "runs backwards"),
    (["play", "--reconnect-budget", "-1"], "--reconnect-budget"),  # the flag, not a parameter
])
def test_bad_play_options_are_one_line_and_exit_2(argv, says, capsys):
    from cornershot.cli import main

    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and says in err[0] and err[0].startswith("cornershot")



def test_a_server_that_accepts_reconnects_but_never_answers_spends_the_budget():
    """The 2014 server after a drop, on another level than the one wanted: every reconnect
    works, every loadLevel waits 15 s in vain. Before: 3 drops per level, level after level
    (10 levels: over 7 minutes of nothing); now the outage counts against the budget."""
    clock = FakeClock()

    class Hangs(IgnoresLoadAfterReconnect):
        def load_level(self, level):
            if self.calls.get("connect", 0) > 1:
                clock.now += 15.0  # the reply never comes: the client's timeout
            return super().load_level(level)

        def get_current_level(self):
            self._call("get_current_level")
            return 99  # not a level the agent wants

    client = Hangs([None] * 10, birds=3, faults={"shoot": [1]})
    agent, result = run(client, clock=clock, reconnect_budget_s=100.0)
    assert result.stop_reason == "connection lost" and result.exit_code == 1
    assert result.seconds <= 100.0 + 15.0 + 1.0
    assert client.calls["load_level"] <= 1 + 100 // 15 + 1


def test_a_stop_signal_a_c_callback_dropped_still_ends_the_round_before_the_next_shot():
    """A SIGTERM taken while pymunk ran a collision callback (an in-process rollout) raises
    inside cffi, which drops the exception: the handler also notes it, and the loop raises it
    before its next shot, so the round still ends as after Ctrl-C (exit 143, nothing shot)."""
    client = FakeClient([REBOUND_DX, REBOUND_DX])
    note_signal(signal.SIGTERM)  # what the handler leaves behind when its raise is dropped
    _, result = run(client)
    assert result.stop_reason == "interrupted" and result.exit_code == 128 + signal.SIGTERM
    assert client.shots == []
    _, again = run(FakeClient([REBOUND_DX]))  # consumed: the next round plays
    assert again.exit_code == 0 and again.levels[0]["won"]
