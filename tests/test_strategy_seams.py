"""The simulator's sky gradient is sky to vision, so the rebound planner sees open air.

Vision once classed two rows of the simulator's sky blend (rows 217–218 of an 840×480
screenshot) as a full-width strip of ice; the rebound planner bounced every high shot off it
and btc_08_chute was never planned. The fix is in vision (``vision.colours`` knows the
blend); these tests pin the behaviour end to end."""

from __future__ import annotations

import numpy as np


def _screenshot(name: str) -> np.ndarray:
    from simulator.backend import SimulatorBackend
    from simulator.levels import bundled_level_paths, load_level

    path = next(p for p in bundled_level_paths() if p.name == name)
    return SimulatorBackend([load_level(path)]).screenshot()


def test_no_block_strip_across_the_simulator_sky() -> None:
    from vision.pipeline import analyse

    rep = analyse(_screenshot("btc_08_chute.xml")).representation
    blocks = np.isin(rep[..., 0], (10, 11, 12))
    widest_row = int(blocks.sum(axis=1).max())
    assert widest_row < 0.5 * rep.shape[1], widest_row


def test_btc_08_is_planned_through_vision() -> None:
    """btc_08_chute's screenshot through vision: the rebound shot lands in the launch range the
    simulator's 0.1° sweep found winning."""
    from strategy.ladder import choose_shot
    from vision.pipeline import analyse

    plan = choose_shot(analyse(_screenshot("btc_08_chute.xml")), budget_s=3.0)
    assert plan.method == "rebound", plan.reason
    # the level's comment: launch 44.4 to 46.2, 61.3 to 65.3 deg win
    assert 44.4 <= plan.launch_angle_deg <= 46.2 or 61.3 <= plan.launch_angle_deg <= 65.3
