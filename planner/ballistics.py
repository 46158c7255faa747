"""The physics of *Behind The Corner* Section 3.4 as pure, vectorised numpy functions.

Frame: the physics frame, pixels with **y up**, coordinates **relative to the parabola's start**
(the launch point or the last turn point). Angles in **degrees, counter-clockwise from +x**
(0° right, 90° up, −40° down-right). Every function takes scalars or numpy arrays that
broadcast together and returns float64 arrays (NaN where there is no solution).

The parabola from the start with speed v and angle θ0 under gravity g:
``y(x) = x·tanθ0 − g·x²/(2·v²·cos²θ0)``, defined for the direction of flight x > 0 (rightward,
|θ0| < 90°). The planner flies leftward parabolas in a mirrored frame (x → −x), so every
function here only needs x > 0.

>>> round(float(angle_to_hit(100.0, 0.0, 75.0, 9.81)[0]), 3)      # low shot, flat ground
5.022
"""

from __future__ import annotations

import numpy as np

ArrayLike = float | np.ndarray


def _arr(x: ArrayLike) -> np.ndarray:
    return np.asarray(x, dtype=np.float64)


def parabola_y(x: ArrayLike, theta0_deg: ArrayLike, v0: ArrayLike, g: float) -> np.ndarray:
    """Height y (px, y up) of the parabola at horizontal distance x (px, > 0).

    >>> float(parabola_y(0.0, 45.0, 10.0, 9.81))
    0.0
    >>> round(float(parabola_y(10.0, 45.0, 10.0, 9.81)), 3)   # 10 − 9.81·100/(2·100·0.5)
    0.19
    """
    x, t, v = _arr(x), np.deg2rad(_arr(theta0_deg)), _arr(v0)
    c = np.cos(t)
    return x * np.tan(t) - g * x * x / (2.0 * v * v * c * c)


def angle_to_hit(
    x: ArrayLike, y: ArrayLike, v0: ArrayLike, g: float
) -> tuple[np.ndarray, np.ndarray]:
    """Equation (1): the (low, high) launch angles (deg) whose parabola passes through (x, y).

    tanθ0 = (v² ∓ √(v⁴ − g(g·x² + 2·y·v²))) / (g·x); NaN where the point is out of reach
    (v below :func:`minimum_velocity`). x > 0, y up.

    >>> lo, hi = angle_to_hit(500.0, 0.0, 70.0, 9.81)
    >>> round(float(lo), 3), round(float(hi), 3)     # sin 2θ = g·x/v² = 1.0010 → out of reach
    (nan, nan)
    >>> lo, hi = angle_to_hit(400.0, 0.0, 70.0, 9.81)
    >>> round(float(lo + hi), 6)                     # the two angles are symmetric about 45°
    90.0
    """
    x, y, v = _arr(x), _arr(y), _arr(v0)
    v2 = v * v
    disc = v2 * v2 - g * (g * x * x + 2.0 * y * v2)
    with np.errstate(invalid="ignore", divide="ignore"):
        root = np.sqrt(np.where(disc >= 0, disc, np.nan))
        lo = np.rad2deg(np.arctan((v2 - root) / (g * x)))
        hi = np.rad2deg(np.arctan((v2 + root) / (g * x)))
    return lo, hi


def angle_at_x(x: ArrayLike, theta0_deg: ArrayLike, v0: ArrayLike, g: float) -> np.ndarray:
    """Equation (3): direction of flight (deg) at horizontal distance x for launch angle θ0.

    θ(x) = atan(tanθ0 − g·x / (v²·cos²θ0)).

    >>> round(float(angle_at_x(0.0, 30.0, 50.0, 9.81)), 9)
    30.0
    >>> lo, hi = angle_to_hit(300.0, 0.0, 70.0, 9.81)
    >>> round(float(angle_at_x(300.0, lo, 70.0, 9.81) + lo), 6)   # lands at −θ0 on flat ground
    0.0
    """
    x, t, v = _arr(x), np.deg2rad(_arr(theta0_deg)), _arr(v0)
    c = np.cos(t)
    return np.rad2deg(np.arctan(np.tan(t) - g * x / (v * v * c * c)))


def launch_angle_for_angle_at_x(
    x: ArrayLike, theta_x_deg: ArrayLike, v0: ArrayLike, g: float
) -> tuple[np.ndarray, np.ndarray]:
    """Equation (2): the (low, high) launch angles (deg) whose direction at distance x is θx.

    tanθ0 = (v² ∓ √(v⁴ − 4·g·x·(g·x + v²·tanθx))) / (2·g·x). The low root is the branch on
    which θx grows with θ0 (tanθ0 < v²/(2gx)). NaN where no launch angle gives θx at x.

    >>> lo, _ = launch_angle_for_angle_at_x(200.0, float(angle_at_x(200.0, 20.0, 70.0, 9.81)),
    ...                                     70.0, 9.81)
    >>> round(float(lo), 6)
    20.0
    """
    x, tx, v = _arr(x), np.tan(np.deg2rad(_arr(theta_x_deg))), _arr(v0)
    v2 = v * v
    disc = v2 * v2 - 4.0 * g * x * (g * x + v2 * tx)
    with np.errstate(invalid="ignore", divide="ignore"):
        root = np.sqrt(np.where(disc >= 0, disc, np.nan))
        lo = np.rad2deg(np.arctan((v2 - root) / (2.0 * g * x)))
        hi = np.rad2deg(np.arctan((v2 + root) / (2.0 * g * x)))
    return lo, hi


def apex_angle(x: ArrayLike, v0: ArrayLike, g: float) -> np.ndarray:
    """The launch angle (deg) where the low and high branches of eq. (1) meet at distance x:
    tanθ0 = v²/(g·x) (the ridge of the reachable heights at x).

    >>> round(float(apex_angle(500.0, 70.0, 9.81)), 3)
    44.971
    """
    x, v = _arr(x), _arr(v0)
    return np.rad2deg(np.arctan(v * v / (g * x)))


def max_height_at(x: ArrayLike, v0: ArrayLike, g: float) -> np.ndarray:
    """Highest y reachable at distance x with speed v0: v²/(2g) − g·x²/(2v²) (the safety parabola).

    >>> round(float(max_height_at(0.0, 70.0, 9.81)), 3)
    249.745
    """
    x, v = _arr(x), _arr(v0)
    return v * v / (2.0 * g) - g * x * x / (2.0 * v * v)


def minimum_velocity(x: ArrayLike, y: ArrayLike, g: float) -> np.ndarray:
    """The least launch speed that reaches (x, y): v_min² = g·(y + √(x² + y²)).

    >>> round(float(minimum_velocity(400.0, 0.0, 9.81)), 4)   # √(g·x) on flat ground
    62.6418
    """
    x, y = _arr(x), _arr(y)
    return np.sqrt(g * (y + np.hypot(x, y)))


def velocity_at_x(
    x: ArrayLike, theta0_deg: ArrayLike, v0: ArrayLike, g: float
) -> tuple[np.ndarray, np.ndarray]:
    """(speed, direction in deg) of the bird at horizontal distance x: v_x = v0·cosθ0 is
    constant, v_y = v0·sinθ0 − g·t with t = x / v_x.

    >>> s, a = velocity_at_x(0.0, 30.0, 50.0, 9.81)
    >>> round(float(s), 6), round(float(a), 6)
    (50.0, 30.0)
    """
    x, t, v = _arr(x), np.deg2rad(_arr(theta0_deg)), _arr(v0)
    vx = v * np.cos(t)
    vy = v * np.sin(t) - g * x / vx
    return np.hypot(vx, vy), np.rad2deg(np.arctan2(vy, vx))


def bounce(
    direction_deg: ArrayLike,
    speed: ArrayLike,
    normal: tuple[float, float] | np.ndarray,
    restitution: float,
    friction: float,
) -> tuple[np.ndarray, np.ndarray]:
    """Velocity after hitting an immovable surface with outward normal ``normal`` (y up).

    The incoming velocity is split into u (along the normal) and w (along the surface);
    the outgoing velocity is friction·w − restitution·u (paper: the COR flips u). With
    restitution = friction = c this is a mirror reflection at c times the speed. Returns
    (direction in deg (−180, 180], speed). A velocity that does not point into the surface
    (v·n ≥ 0) is returned unchanged.

    >>> d, s = bounce(-45.0, 10.0, (0.0, 1.0), 0.4, 0.4)    # onto flat ground
    >>> round(float(d), 6), round(float(s), 6)
    (45.0, 4.0)
    >>> d, s = bounce(0.0, 10.0, (-1.0, 0.0), 0.5, 1.0)     # head-on into a wall facing left
    >>> round(float(d), 6), round(float(s), 6)
    (180.0, 5.0)
    """
    a = np.deg2rad(_arr(direction_deg))
    sp = _arr(speed)
    n = np.asarray(normal, dtype=np.float64)
    nx, ny = n[..., 0], n[..., 1]
    nl = np.hypot(nx, ny)
    nx, ny = nx / nl, ny / nl
    vx, vy = sp * np.cos(a), sp * np.sin(a)
    un = vx * nx + vy * ny
    into = un < 0
    wx, wy = vx - un * nx, vy - un * ny
    ox = np.where(into, friction * wx - restitution * un * nx, vx)
    oy = np.where(into, friction * wy - restitution * un * ny, vy)
    return np.rad2deg(np.arctan2(oy, ox)), np.hypot(ox, oy)
