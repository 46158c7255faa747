"""Equations (1)–(3), velocity, minimum velocity and the bounce of planner.ballistics, against
hand-computed values and a direct numerical integration of the parabola."""

from __future__ import annotations

import math

import numpy as np
import pytest

from planner import ballistics as b

G = 9.81


def fly_numeric(theta_deg: float, v: float, x_end: float, dt: float = 1e-4):
    """Integrate x'' = 0, y'' = −g (semi-implicit Euler, tiny step) until x reaches x_end;
    returns (y, direction in deg, speed) there."""
    t = math.radians(theta_deg)
    vx, vy = v * math.cos(t), v * math.sin(t)
    x = y = 0.0
    while x < x_end:
        step = min(dt, (x_end - x) / vx)
        y += vy * step - 0.5 * G * step * step
        vy -= G * step
        x += vx * step
    return y, math.degrees(math.atan2(vy, vx)), math.hypot(vx, vy)


def test_eq1_hand_values_flat_ground():
    # sin 2θ = g·x / v²: x = 300, v = 70 -> 2θ = asin(0.600612...)
    lo, hi = b.angle_to_hit(300.0, 0.0, 70.0, G)
    two_theta = math.degrees(math.asin(G * 300.0 / 70.0**2))
    assert float(lo) == pytest.approx(two_theta / 2, abs=1e-9)
    assert float(hi) == pytest.approx(90.0 - two_theta / 2, abs=1e-9)


def test_eq1_hand_value_point_above():
    # (100, 10), v = 75: v⁴ − g(g·x² + 2y·v²) = 29574639, √ = 5438.257; tan θ = (5625 ∓ √)/981
    lo, hi = b.angle_to_hit(100.0, 10.0, 75.0, G)
    assert float(lo) == pytest.approx(math.degrees(math.atan((5625 - 5438.2570) / 981)), abs=1e-3)
    assert float(hi) == pytest.approx(math.degrees(math.atan((5625 + 5438.2570) / 981)), abs=1e-3)


def test_eq1_out_of_reach_is_nan():
    lo, hi = b.angle_to_hit(np.array([600.0]), np.array([0.0]), 70.0, G)
    assert np.isnan(lo).all() and np.isnan(hi).all()


@pytest.mark.parametrize("theta,x", [(20.0, 150.0), (45.0, 300.0), (-30.0, 120.0), (70.0, 80.0)])
def test_parabola_and_eq3_match_numeric_flight(theta, x):
    v = 72.0
    y_num, dir_num, speed_num = fly_numeric(theta, v, x)
    assert float(b.parabola_y(x, theta, v, G)) == pytest.approx(y_num, abs=2e-3)
    assert float(b.angle_at_x(x, theta, v, G)) == pytest.approx(dir_num, abs=1e-4)
    speed, direction = b.velocity_at_x(x, theta, v, G)
    assert float(speed) == pytest.approx(speed_num, rel=1e-6)
    assert float(direction) == pytest.approx(dir_num, abs=1e-4)


@pytest.mark.parametrize("theta,x,y", [(20.0, 150.0, None), (60.0, 200.0, None)])
def test_eq1_hits_the_numeric_point(theta, x, y):
    v = 75.0
    y_num, _, _ = fly_numeric(theta, v, x)
    lo, hi = b.angle_to_hit(x, y_num, v, G)
    assert min(abs(float(lo) - theta), abs(float(hi) - theta)) < 1e-3


def test_eq2_inverts_eq3_on_both_branches():
    v, x = 70.0, 250.0
    for theta in (10.0, 30.0, 60.0, 80.0):
        phi = float(b.angle_at_x(x, theta, v, G))
        lo, hi = b.launch_angle_for_angle_at_x(x, phi, v, G)
        assert min(abs(float(lo) - theta), abs(float(hi) - theta)) < 1e-6


def test_minimum_velocity_and_apex():
    # flat ground: v_min = √(g·x); with v = v_min the two roots of eq. (1) meet at 45°
    vmin = float(b.minimum_velocity(400.0, 0.0, G))
    assert vmin == pytest.approx(math.sqrt(G * 400.0))
    lo, hi = b.angle_to_hit(400.0, 0.0, vmin * (1 + 1e-12), G)
    assert float(lo) == pytest.approx(45.0, abs=1e-3) and float(hi) == pytest.approx(45.0, abs=1e-3)
    assert float(b.apex_angle(400.0, vmin, G)) == pytest.approx(45.0)
    # v slightly below: out of reach; max_height_at is exactly 0 at v_min
    assert np.isnan(b.angle_to_hit(400.0, 0.0, vmin * 0.999, G)[0])
    assert float(b.max_height_at(400.0, vmin, G)) == pytest.approx(0.0, abs=1e-9)


def test_bounce_mirror_and_split():
    # restitution = friction = 0.4: mirror reflection at 0.4 speed, off a 45° slope
    n = (-math.sqrt(0.5), math.sqrt(0.5))  # slope facing up-left
    d, s = b.bounce(0.0, 10.0, n, 0.4, 0.4)  # flying right into it -> straight up
    assert float(d) == pytest.approx(90.0, abs=1e-9) and float(s) == pytest.approx(4.0)
    # different coefficients: normal part x restitution, tangential part x friction
    d, s = b.bounce(-45.0, math.sqrt(2.0), (0.0, 1.0), 0.5, 0.8)  # v = (1, −1) onto ground
    assert float(s) == pytest.approx(math.hypot(0.8, 0.5))
    assert float(d) == pytest.approx(math.degrees(math.atan2(0.5, 0.8)))
    # moving away from the surface: unchanged
    d, s = b.bounce(30.0, 5.0, (0.0, 1.0), 0.4, 0.4)
    assert float(d) == pytest.approx(30.0) and float(s) == pytest.approx(5.0)


def test_vectorised_shapes():
    x = np.linspace(50, 300, 7)
    lo, hi = b.angle_to_hit(x, np.zeros_like(x), 75.0, G)
    assert lo.shape == (7,) and np.all(lo < hi)
    assert b.angle_at_x(x, 30.0, 75.0, G).shape == (7,)
