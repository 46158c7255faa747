"""The 2014 launch model against the official planner's numbers.

``OFFICIAL`` below was produced by ``_Official`` (run ``python tests/test_launch_aibirds2014.py``
to print it again): a line-by-line reading of the official ``TrajectoryPlanner.java``
(fantastdd/AngryBirdsSoftware, ``src/ab/planner``; ``estimateLaunchPoint``, ``getTapTime``,
``getTimeByDistance``, ``setTrajectory``, ``getVelocity``, ``actualToLaunch``,
``launchToActual``) in Java double arithmetic, written apart from the module under test and
sharing none of its code. The pairs: the worked example's sling with four targets, then 22
random targets (seed 11) over six sling boxes of the Chrome game's sizes (15–25 × 46–79 px),
at most 8 with a single (low) solution. Per pair: the low release point and its tap times at
50/60/65/90 %, then the high one (None where the official planner drops it: above 75° or equal).
The model must match to ±1 px and ±2 ms; it matches exactly.
"""

from __future__ import annotations

import math
import random

import pytest

from game.launch import get_model
from game.launch.aibirds2014 import (
    AIBirds2014,
    adjusted_scale_factor,
    launch_speed,
    launch_to_actual,
    official_launch_angles,
    official_release_points,
    official_tap_ms,
    official_trajectory,
    release_angle,
)

PERCENTS = (50, 60, 65, 90)

OFFICIAL = [  # (sling, target, low release, low taps, high release, high taps)
    ((179, 262, 18, 73), (560, 330), (-537, 356), (670, 787, 846, 1139), None, None),
    ((179, 262, 18, 73), (800, 200), (-337, 779), (1388, 1650, 1781, 2436), (-227, 873),
     (1747, 2083, 2251, 3090)),
    ((179, 262, 18, 73), (700, 300), (-491, 539), (932, 1102, 1187, 1612), (-82, 951),
     (2179, 2606, 2820, 3888)),
    ((179, 262, 18, 73), (400, 380), (-506, 48), (440, 512, 548, 727), None, None),
    ((60, 340, 25, 79), (603, 366), (-663, 643), (852, 1007, 1084, 1472), (-194, 1099),
     (2170, 2598, 2812, 3890)),
    ((200, 210, 16, 52), (756, 311), (-258, 450), (1342, 1592, 1719, 2351), (-78, 654),
     (2135, 2545, 2755, 3793)),
    ((179, 262, 18, 73), (779, 380), (-513, 474), (1035, 1226, 1321, 1797), (-113, 937),
     (2277, 2723, 2945, 4058)),
    ((90, 320, 15, 46), (364, 174), (-119, 735), (1381, 1643, 1779, 2440), (-110, 739),
     (1430, 1702, 1844, 2530)),
    ((120, 300, 14, 60), (296, 308), (-461, 424), (421, 485, 520, 688), None, None),
    ((250, 250, 20, 80), (485, 152), (-367, 759), (496, 581, 620, 830), None, None),
    ((60, 340, 25, 79), (232, 355), (-712, 452), (311, 357, 379, 495), None, None),
    ((200, 210, 16, 52), (322, 384), (-135, -170), (451, 528, 567, 759), None, None),
    ((179, 262, 18, 73), (664, 311), (-508, 491), (854, 1011, 1087, 1473), (-58, 960),
     (2228, 2671, 2889, 3984)),
    ((90, 320, 15, 46), (331, 399), (-362, 307), (631, 741, 796, 1072), None, None),
    ((120, 300, 14, 60), (215, 350), (-438, 107), (273, 314, 330, 427), None, None),
    ((250, 250, 20, 80), (362, 110), (-107, 973), (396, 463, 493, 662), None, None),
    ((60, 340, 25, 79), (176, 177), (-250, 1077), (420, 492, 532, 722), None, None),
    ((200, 210, 16, 52), (614, 305), (-301, 323), (939, 1109, 1196, 1625), (16, 703),
     (2308, 2760, 2991, 4124)),
    ((179, 262, 18, 73), (554, 95), (-298, 817), (937, 1112, 1195, 1629), (-48, 963),
     (1792, 2149, 2318, 3202)),
    ((90, 320, 15, 46), (446, 252), (-239, 642), (1178, 1396, 1508, 2061), (-118, 735),
     (1785, 2126, 2301, 3169)),
    ((120, 300, 14, 60), (658, 340), (-393, 606), (1245, 1473, 1590, 2172), (-177, 826),
     (2070, 2464, 2666, 3671)),
    ((250, 250, 20, 80), (723, 147), (-377, 746), (906, 1070, 1154, 1566), (-10, 1015),
     (1976, 2363, 2560, 3530)),
    ((60, 340, 25, 79), (569, 409), (-696, 538), (772, 911, 980, 1329), (-165, 1109),
     (2252, 2702, 2922, 4050)),
    ((200, 210, 16, 52), (684, 295), (-281, 396), (1121, 1328, 1432, 1953), (-28, 682),
     (2218, 2649, 2864, 3950)),
    ((179, 262, 18, 73), (570, 90), (-288, 825), (990, 1173, 1267, 1723), (-62, 958),
     (1773, 2120, 2298, 3161)),
    ((90, 320, 15, 46), (573, 388), (-308, 546), (1323, 1571, 1695, 2320), (-154, 714),
     (2080, 2482, 2684, 3698)),
]


class _Official:
    """The official planner read line by line (see the module docstring); scale factor 1.005."""

    L = [0.13, 0.215, 0.296, 0.381, 0.476, 0.567, 0.657, 0.741, 0.832, 0.924, 1.014, 1.106,
         1.197]
    C = [0.052, 0.057, 0.063, 0.066, 0.056, 0.054, 0.050, 0.053, 0.042, 0.038, 0.034, 0.029,
         0.025]
    V = [2.9, 2.88, 2.866, 2.838, 2.810, 2.800, 2.790, 2.773, 2.763, 2.745, 2.74, 2.735, 2.73]
    SF = 1.005

    def ref(self, sl):
        return (int(sl[0] + 0.5 * sl[2]), int(sl[1] + 0.65 * sl[2]))

    def vel(self, t):
        if t < self.L[0]:
            return self.SF * self.V[0]
        for i in range(1, len(self.L)):
            if t < self.L[i]:
                return self.SF * self.V[i - 1]
        return self.SF * self.V[-1]

    def shift(self, t, sign):
        for i in range(1, len(self.L)):
            if self.L[i - 1] < t < self.L[i]:
                return t + sign * self.C[i - 1]
        return t + sign * self.C[-1]

    def release(self, sl, th):
        r, mag = self.ref(sl), sl[3] * 10
        return (int(r[0] - mag * math.cos(th)), int(r[1] + mag * math.sin(th)))

    def estimate(self, sl, tp):
        scale, r = sl[2] + sl[3], self.ref(sl)
        x, y = (tp[0] - r[0]) / scale, -(tp[1] - r[1]) / scale
        v = self.SF * self.V[6]
        v2 = v * v
        root = math.sqrt(v2 * v2 - (x * x + 2 * y * v2))
        found = []
        for t0 in (self.shift(math.atan((v2 - root) / x), 1),
                   self.shift(math.atan((v2 + root) / x), 1)):
            best, best_err, th = 0.0, 1000.0, t0 - 0.1
            while th <= t0 + 0.1:
                vv = self.vel(th)
                ux, uy = vv * math.cos(th), vv * math.sin(th)
                err = abs(-0.5 / (ux * ux) * x * x + uy / ux * x - y)
                if err < best_err:
                    best, best_err = th, err
                th += 0.001
            found.append(self.shift(best, 1))
        pts = [self.release(sl, found[0])]
        if found[1] < math.radians(75) and found[1] != found[0]:
            pts.append(self.release(sl, found[1]))
        return pts

    def tap(self, sl, release, target, interval):
        tx = int((target[0] - sl[0]) * (interval / 100) + sl[0])
        scale, r = sl[3] + sl[2], self.ref(sl)
        th = self.shift(math.atan2(release[1] - r[1], r[0] - release[0]), -1)
        ux = self.vel(th) * math.cos(th)
        return int((tx - r[0] + scale * 0.4 * math.cos(th)) / scale / ux * 815)


def _rows_from_reference() -> list[tuple]:
    ref = _Official()
    rng = random.Random(11)
    slings = [(179, 262, 18, 73), (90, 320, 15, 46), (120, 300, 14, 60), (250, 250, 20, 80),
              (60, 340, 25, 79), (200, 210, 16, 52)]
    pairs = [((179, 262, 18, 73), t) for t in ((560, 330), (800, 200), (700, 300), (400, 380))]
    singles = 0
    while len(pairs) < 26:
        sl = slings[len(pairs) % len(slings)]
        tgt = (rng.randint(sl[0] + 80, 830), rng.randint(80, 460))
        try:
            pts = ref.estimate(sl, tgt)
        except (ValueError, ZeroDivisionError):
            continue
        if len(pts) == 1 and singles >= 8:
            continue
        singles += len(pts) == 1
        pairs.append((sl, tgt))
    rows = []
    for sl, tgt in pairs:
        pts = ref.estimate(sl, tgt)
        taps = [tuple(ref.tap(sl, p, tgt, i) for i in PERCENTS) for p in pts]
        rows.append((sl, tgt, pts[0], taps[0], *(
            (pts[1], taps[1]) if len(pts) > 1 else (None, None))))
    return rows


def test_the_fixture_table_is_what_the_reference_reading_gives() -> None:
    assert _rows_from_reference() == OFFICIAL
    assert len(OFFICIAL) >= 20 and sum(r[4] is not None for r in OFFICIAL) >= 12


@pytest.mark.parametrize("row", OFFICIAL, ids=lambda r: f"{r[0]}->{r[1]}")
def test_the_model_reproduces_the_official_planner(row) -> None:
    sling, target, low, low_taps, high, high_taps = row
    model = AIBirds2014()
    aims = model.aim(sling, target)
    expected = [("low", low, low_taps)] + ([("high", high, high_taps)] if high else [])
    assert [a.label for a in aims] == [e[0] for e in expected]
    for aim, (_, release, taps) in zip(aims, expected):
        assert abs(aim.release[0] - release[0]) <= 1 and abs(aim.release[1] - release[1]) <= 1
        got = [model.tap_ms(sling, aim.release, target, p) for p in PERCENTS]
        assert all(abs(g - t) <= 2 for g, t in zip(got, taps)), (got, taps)
        assert aim.release == release and tuple(got) == taps  # in fact exactly
        assert aim.launch_angle_deg == pytest.approx(release_angle(sling, release), abs=1e-12)


def test_the_issue_example_sling_179_262_target_800_200() -> None:
    # issue 11: Cornershot's old model gave (−323, 793); the official planner (−337, 779)
    assert AIBirds2014().aim((179, 262, 18, 73), (800, 200))[0].release == (-337, 779)


def test_worked_example_of_trajectory_md_stays_exact() -> None:
    sling, model = (179, 262, 18, 73), AIBirds2014()
    (aim,) = model.aim(sling, (560, 330))
    assert (aim.release[0] - 188, aim.release[1] - 273) == (-725, 83)
    assert round(aim.launch_angle_deg, 2) == 6.53
    assert model.tap_ms(sling, aim.release, (560, 330), 60) == 787
    assert [model.release_point(sling, a) for a in (10, 30, 45, 60)] == [
        (-530, 399), (-444, 638), (-328, 789), (-177, 905)]


def test_forward_looks_the_speed_up_at_the_actual_angle() -> None:
    # 55° launch = 0.960 rad (V[9] interval) flies actual 0.922 rad (V[8] interval): V[8]
    sling = (179, 262, 18, 73)
    flight = AIBirds2014(1.0).flight(sling, 55.0)
    assert math.radians(flight.actual_angle_deg) == pytest.approx(math.radians(55.0) - 0.038)
    assert flight.speed_px == pytest.approx(2.763 * 91)
    # the official predicted trajectory is that parabola, truncated to whole pixels
    release = AIBirds2014().release_point(sling, 40.0)
    points = official_trajectory(sling, release)
    fly = AIBirds2014().fly(sling, release)
    for x, y in points[::37]:
        assert abs(fly.y_at(float(x)) - y) <= 1.0


def test_the_inverse_quirk_misses_some_targets_by_many_pixels() -> None:
    """The search flies candidate θ as actual angles with V(θ) and converts the best with
    actualToLaunch at θ itself; the forward flight of that launch angle can then be in another
    interval: the official planner's own flight misses some of its targets by 10–22 px."""
    model, sling = AIBirds2014(), (179, 262, 18, 73)
    misses = []
    for tx in range(300, 830, 10):
        for ty in range(80, 460, 40):
            for aim in model.aim(sling, (tx, ty)):
                misses.append(abs(model.fly(sling, aim.release).y_at(tx) - ty))
    assert max(misses) > 10 and sum(m <= 3 for m in misses) > 0.7 * len(misses)
    (aim,) = model.aim(sling, (560, 330))
    assert abs(model.fly(sling, aim.release).y_at(560) - 330) < 2


def test_out_of_reach_behind_and_the_official_nan_path() -> None:
    model, sling = AIBirds2014(), (179, 262, 18, 73)
    assert model.aim(sling, (5000, 300)) == [] and model.solve(sling, (5000, 300)) == []
    assert model.aim(sling, (100, 300)) == []
    # the official planner still answers: its NaN arithmetic leaves θ = 0 → 0.025 rad
    assert official_launch_angles(sling, (5000, 300)) == (0.025, 0.025)
    assert official_release_points(sling, (5000, 300)) == [
        model.release_point(sling, math.degrees(0.025))]


def test_tap_at_zero_is_no_tap_but_the_official_time_is_kept() -> None:
    sling, model = (179, 262, 18, 73), AIBirds2014()
    release = model.aim(sling, (560, 330))[0].release
    assert model.tap_ms(sling, release, (560, 330), 0) == 0
    assert official_tap_ms(sling, release, (560, 330), 0) > 0   # the bird passing sling.x
    with pytest.raises(ValueError, match="0-100"):
        model.tap_ms(sling, release, (560, 330), 101)


def test_calibration_is_the_official_adjust_trajectory() -> None:
    sling = (179, 262, 18, 73)
    for launch_deg, blend in ((58.0, False), (37.0, True), (15.0, None)):
        true = AIBirds2014(1.03)
        release = true.release_point(sling, launch_deg)
        flight = true.fly(sling, release)
        trail = [(x, flight.y_at(x)) for x in range(230, 600, 5)]
        got = AIBirds2014().calibrate(trail, sling, release).scale_factor
        # a speed fitted from the trail, over the table speed at the LAUNCH angle
        launch = math.radians(release_angle(sling, release))
        fitted_ratio = 1.03 * launch_speed(launch_to_actual(launch), 1.0) / launch_speed(
            launch, 1.0)
        if blend is None:
            assert got == 1.005
        elif blend:
            assert got == pytest.approx(0.6 * fitted_ratio + 0.4 * 1.005, abs=1e-9)
        else:
            assert got == pytest.approx(fitted_ratio, abs=1e-9)
    # from the official whole-pixel trajectory points the fit is within 0.5 %
    release = AIBirds2014(1.03).release_point(sling, 58.0)
    trail = official_trajectory(sling, release, 1.03)[40:400:5]
    assert AIBirds2014().calibrate(trail, sling, release).scale_factor == pytest.approx(
        1.03, abs=5e-3)
    assert adjusted_scale_factor(3.5, 1.0, 1.005) == 1.005      # 25 % off: ignored
    assert adjusted_scale_factor(math.nan, 1.0, 1.005) == 1.005


def test_calibration_from_a_simulated_flight_recovers_the_true_factor() -> None:
    """A flight recorded in the simulator under the 2014 model with factor 1.02 (where launch
    and actual angle share a speed band) calibrates the default model to 1.02."""
    from simulator.backend import SimulatorBackend
    from simulator.levels import parse_level

    level = parse_level(_OPEN_LEVEL)
    backend = SimulatorBackend([level], launch_model=AIBirds2014(1.02))
    sling = backend.sling_box()
    model = AIBirds2014()
    release = model.release_point(sling, 58.0)
    backend.play_release(release)
    ground = backend.camera().ground_row
    trail = []
    for x, y in backend.trail_px():   # the free flight: before the pig (812 px) or the ground
        if y > ground - 10 or x > 780:
            break
        trail.append((x, y))
    assert len(trail) > 20
    got = model.calibrate(trail, sling, release).scale_factor
    assert got == pytest.approx(1.02, abs=0.004)


_OPEN_LEVEL = """<Level width="2"><Camera x="0" y="2" minWidth="20" maxWidth="30">
<Birds><Bird type="BirdRed"/></Birds><Slingshot x="-8" y="-2.5"><GameObjects>
<Pig type="BasicSmall" x="14" y="-3.265" /></GameObjects></Level>"""


def test_registry_builds_the_model() -> None:
    assert get_model("aibirds2014") == AIBirds2014()
    with pytest.raises(ValueError, match="aibirds2014, sciencebirds"):
        get_model("chrome")


if __name__ == "__main__":   # print the fixture table again
    for r in _rows_from_reference():
        print(f"    {r},")
