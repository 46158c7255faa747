"""FLY/BOUNCE/SLIDE transitions on tiny synthetic scenes (a wall, a ceiling, a slope, a
tunnel) whose hitting launch intervals are computed exactly, independently of the planner:
an analytic tracer intersects each parabola with the polygon edges in closed form (a quadratic
in t per edge), reflects at the exact edge normal and checks the distance to the pig along the
exact parabola.

Frames: scenes are drawn in image px (y down); the tracer works in y-up px; angles deg CCW
from +x, y up.
"""

from __future__ import annotations

import math

import cv2
import numpy as np
import pytest

from game.cells import Cell
from planner.intervals import merge_intervals
from planner.rebound import SearchParams, plan_rebounds

GROUND, HILL, PIG = Cell.GROUND, Cell.HILL, Cell.PIG

W, H = 420, 240
GROUND_Y = 232  # first ground row (image px)
V, G, REST, FRIC = 60.0, 9.81, 0.4, 0.4
PIG_R = 6
SLIDE_HOP = 1.5  # px: a rebound lifting the bird less than this slides (planner.flight)
HIT_PX = 2.0  # the planner counts a bird within 2 px of the pig as a hit (planner.refine)


def build_scene(polygons: list[list[tuple[int, int]]], pig: tuple[int, int]):
    """Representation (H, W, 3) uint8 and the edge list [(p0, p1, normal)] (y-up px)."""
    rep = np.zeros((H, W, 3), np.uint8)
    rep[GROUND_Y:, :, 0] = GROUND
    rep[GROUND_Y, :, 1], rep[GROUND_Y, :, 2] = 127, 0  # ground faces up: (0, −127) + 127
    edges = [((-1000.0, -GROUND_Y + 0.5), (2000.0, -GROUND_Y + 0.5), (0.0, 1.0))]
    for poly in polygons:
        pts = np.array(poly, np.int32)
        cv2.fillPoly(rep, [pts.reshape(-1, 1, 2)], (HILL, 0, 0))
        cx, cy = pts.mean(axis=0)
        for (x0, y0), (x1, y1) in zip(poly, poly[1:] + poly[:1]):
            nx, ny = (y1 - y0), -(x1 - x0)  # a perpendicular in image coords
            mx, my = (x0 + x1) / 2, (y0 + y1) / 2
            if nx * (mx - cx) + ny * (my - cy) < 0:
                nx, ny = -nx, -ny
            ln = math.hypot(nx, ny)
            nx, ny = nx / ln, ny / ln
            layer = np.zeros((H, W), np.uint8)
            cv2.line(layer, (x0, y0), (x1, y1), 1, 3)
            sel = (layer > 0) & (rep[..., 0] == HILL) & (rep[..., 1] == 0) & (rep[..., 2] == 0)
            rep[sel, 1] = int(round(nx * 100 + 127))
            rep[sel, 2] = int(round(ny * 100 + 127))
            # edge in y-up px, pixel-boundary aligned (fillPoly covers the vertex pixels)
            edges.append(((x0, -y0), (x1, -y1), (nx, -ny)))
    cv2.circle(rep, pig, PIG_R, (PIG, 0, 0), -1)
    return rep, edges


def exact_hits(edges, origin, pig, angles, max_bounces=4) -> np.ndarray:
    """For each launch angle: does the exact piecewise parabola reach the pig (distance ≤
    PIG_R + HIT_PX) before leaving the scene or bouncing more than ``max_bounces`` times?"""
    px, py = pig[0], -pig[1]
    out = np.zeros(len(angles), bool)
    for i, a in enumerate(angles):
        x, y = origin[0], -origin[1]
        vx, vy = V * math.cos(math.radians(a)), V * math.sin(math.radians(a))
        for _ in range(max_bounces + 1):
            # earliest edge crossing: n·p(t) = n·p0 with p(t) = (x + vx t, y + vy t − g t²/2)
            best_t, best_n, best_edge = math.inf, None, None
            for (ax, ay), (bx, by), (nx, ny) in edges:
                c = nx * ax + ny * ay
                qa = -0.5 * G * ny
                qb = nx * vx + ny * vy
                qc = nx * x + ny * y - c
                roots = []
                if abs(qa) < 1e-12:
                    if abs(qb) > 1e-12:
                        roots = [-qc / qb]
                else:
                    d = qb * qb - 4 * qa * qc
                    if d >= 0:
                        s = math.sqrt(d)
                        roots = [(-qb - s) / (2 * qa), (-qb + s) / (2 * qa)]
                for t in roots:
                    if not 1e-7 < t < best_t:
                        continue
                    hx, hy = x + vx * t, y + vy * t - 0.5 * G * t * t
                    ex, ey = bx - ax, by - ay
                    u = ((hx - ax) * ex + (hy - ay) * ey) / (ex * ex + ey * ey)
                    moving_in = nx * vx + ny * (vy - G * t) < 0
                    if -1e-9 <= u <= 1 + 1e-9 and moving_in:
                        best_t, best_n = t, (nx, ny)
                        best_edge = ((ax, ay), (bx, by), (nx, ny))
            t_end = best_t if best_n is not None else 4 * V / G
            ts = np.linspace(0.0, t_end, 4000)
            dx = x + vx * ts - px
            dy = y + vy * ts - 0.5 * G * ts * ts - py
            if np.min(dx * dx + dy * dy) <= (PIG_R + HIT_PX) ** 2:
                out[i] = True
                break
            if best_n is None:
                break
            x, y = x + vx * t_end, y + vy * t_end - 0.5 * G * t_end * t_end
            vy = vy - G * t_end
            (ax, ay), (bx, by), (nx, ny) = best_edge
            un = vx * nx + vy * ny
            wx, wy = vx - un * nx, vy - un * ny
            if ny > 0.3 and (REST * un) ** 2 < 2 * G * SLIDE_HOP:
                # SLIDE (the planner's model): the normal part is absorbed, Coulomb friction
                # takes FRIC·|u| off the tangential speed, then the slope accelerates the bird
                # along the edge up to its end, where it flies off along the edge.
                w = math.hypot(wx, wy)
                if w < 1e-9:
                    break
                tx, ty = wx / w, wy / w
                w0 = w * max(0.0, 1.0 - FRIC * abs(un) / w)
                ex, ey = (bx, by) if (bx - x) * tx + (by - y) * ty > 0 else (ax, ay)
                dist = math.hypot(ex - x, ey - y)
                acc = -G * ty - FRIC * G * ny
                ss = np.linspace(0.0, dist, 400)
                reach = w0 * w0 + 2 * acc * ss > 0
                sx, sy = x + tx * ss[reach], y + ty * ss[reach]
                if np.min((sx - px) ** 2 + (sy - py) ** 2, initial=np.inf) <= (PIG_R + HIT_PX) ** 2:
                    out[i] = True
                    break
                v_end2 = w0 * w0 + 2 * acc * dist
                if v_end2 <= 4.0:
                    break
                ve = math.sqrt(v_end2)
                x, y = ex + tx * 1e-6, ey + ty * 1e-6
                vx, vy = ve * tx, ve * ty
                continue
            vx, vy = FRIC * wx - REST * un * nx, FRIC * wy - REST * un * ny
            if math.hypot(vx, vy) < 2.0:
                break
    return out


def truth_intervals(edges, origin, pig, step=0.1):
    ang = np.arange(-89.0, 89.0 + 1e-9, step)
    hit = exact_hits(edges, origin, pig, ang)
    ivs = [(a - step / 2, a + step / 2) for a, h in zip(ang, hit) if h]
    return merge_intervals(ivs, gap=0.25)


def overlap(a, b) -> float:
    return sum(max(0.0, min(y, d) - max(x, c)) for x, y in a for c, d in b)


def length(a) -> float:
    return sum(y - x for x, y in a)


ORIGIN = (40, 210)

_HUT = [(200, 150), (282, 150), (282, 158), (208, 158), (208, 231), (200, 231)]

SCENES = {
    # the pig in a hut open to the right; a tall wall beyond the opening reflects the bird back
    "wall": ([_HUT, [(318, 40), (336, 40), (336, 231), (318, 231)]], (262, 224)),
    # a pillar hides the pig; the ceiling above sends high shots down behind it
    "ceiling": ([[(60, 100), (380, 100), (380, 110), (60, 110)],
                 [(150, 140), (164, 140), (164, 231), (150, 231)]], (220, 224)),
    # the same hut, but the wall beyond it leans back (a 63° slope facing up-left)
    "slope": ([_HUT, [(300, 231), (380, 40), (415, 40), (415, 231)]], (262, 224)),
    # the pig inside a low tunnel closed at the far end
    "tunnel": ([[(150, 170), (400, 170), (400, 180), (150, 180)],
                [(400, 170), (410, 170), (410, 231), (400, 231)]], (300, 224)),
}


@pytest.fixture(scope="module", params=sorted(SCENES))
def scene(request):
    polys, pig = SCENES[request.param]
    rep, edges = build_scene(polys, pig)
    return request.param, rep, pig, truth_intervals(edges, ORIGIN, pig)


def test_exact_truth_is_a_rebound_problem(scene):
    name, rep, pig, truth = scene
    assert truth, f"{name}: the synthetic scene must be solvable"
    assert length(truth) < 40.0, f"{name}: most launch angles must miss"


def test_refined_plan_matches_the_exact_intervals(scene):
    name, rep, pig, truth = scene
    # the exact tracer flies a point bird at one speed, so refine with the paper's model (no
    # disc, no core, constant speed)
    point = SearchParams(bird_radius=0.0, core_deg=0.0, speed_ref=None)
    res = plan_rebounds(rep, ORIGIN, pig, V, G, REST, FRIC, edge=8, max_expansions=15000,
                        params=point)
    ov = overlap(res.intervals, truth)
    assert ov > 0, f"{name}: {res.intervals} misses {truth}"
    assert ov / length(truth) >= 0.6, f"{name}: recall {ov / length(truth):.2f}"
    assert ov / length(res.intervals) >= 0.6, f"{name}: precision {ov / length(res.intervals):.2f}"


def test_qualitative_search_finds_the_truth(scene):
    name, rep, pig, truth = scene
    res = plan_rebounds(rep, ORIGIN, pig, V, G, REST, FRIC, edge=8, max_expansions=15000,
                        refine=False)
    near = [(lo - 1.0, hi + 1.0) for lo, hi in res.intervals]
    assert overlap(near, truth) > 0, f"{name}: qualitative {res.intervals} vs {truth}"
    assert all(s.expansions <= res.expansions for s in res.solutions)
