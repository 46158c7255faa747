"""Which shots to fly: the rebound planner's intervals first, then aimed and swept shots.

From a scene's settled world (:class:`Targets`, screen px, y down) and the launch model:

1. ``rebound`` — each interval of the rebound planner (launch degrees): its centre and points
   a sixth of its width in from each edge;
2. ``pig`` / ``tnt`` — the model's low and high arcs at every pig's centre and at the point a
   radius left of it, and at every TNT box;
3. ``support`` — the block under each pig (its centre and its left side), ``tower`` — each
   structure's base, middle and top on its near (left) side, ``round`` — round blocks that can
   roll (their left side);
4. ``naive`` — the official naive agent's shot at each pig (low arc, the bird's middle tap);
5. ``sweep`` — launch angles on a coarse lattice over the whole feasible range
   (:func:`sweep_angles`: every angle from −85° to 85° whose free flight does not meet the
   terrain within :data:`SWEEP_MIN_RUN_S` sling scales of the sling — so steep downward shots
   from a sling on a tower are in, shots into the ground at the sling's foot are out); for a
   bird with an ability, every other angle also with taps at shares of the way to the nearest
   pig (:data:`SWEEP_TAP_SHARES`).

For a bird with an ability each aimed shot also comes with taps chosen by **arrival** — the
moment the model's flight comes within a bird-specific distance of the target (yellow and blue
before it, black at it, white when above it) — and with no tap. Duplicates (same release and
tap) are dropped, the first kept; the order above is the priority when the budget is short.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from game.camera import Camera
from game.launch.base import LaunchError, LaunchModel
from simulator.world import World
from strategy.physics.rollout import Candidate

#: Tap distances per bird (in units of the scene scale s = w + h of the sling box): the tap
#: fires when the model's flight first comes this close to the target. White: above it.
TAP_DISTANCE_S: dict[str, tuple[float, ...]] = {
    "BirdYellow": (2.5, 1.5),
    "BirdBlue": (2.0, 1.0),
    "BirdBlack": (0.25,),
}
#: The white bird drops its egg when it is above the target, or this share of the time earlier.
WHITE_TAP_SHARES = (1.0, 0.92)
#: The tapped sweep (:func:`_tapped_sweep`): taps at these shares of the free flight's time to
#: the nearest pig's x — early for a bird whose tap bends its flight (yellow's boost, blue's
#: split), at arrival for black's blast and white's egg.
SWEEP_TAP_SHARES: dict[str, tuple[float, ...]] = {
    "BirdYellow": (0.15, 0.3, 0.45),
    "BirdBlue": (0.15, 0.3, 0.45),
    "BirdBlack": (0.9, 1.0),
    "BirdWhite": (0.92, 1.0),
}
#: The official naive agent's middle tap percentages (its ranges' centres).
NAIVE_TAP_PERCENT = {"BirdYellow": 77, "BirdBlue": 74, "BirdBlack": 79, "BirdWhite": 79}
#: The flight is sampled every this many ms when timing a tap by arrival, up to the limit.
TAP_SAMPLE_MS = 5.0
TAP_HORIZON_MS = 12_000.0
#: The sweep's lattice spans at most these launch angles (degrees) ...
SWEEP_LIMITS_DEG = (-85.0, 85.0)
#: ... keeping an angle when its free flight meets no terrain (platforms, the ground) before it
#: is this many sling scales (s = w + h px) to the right of the sling's reference point: every
#: steeper shot would hit the same ground at the sling's foot.
SWEEP_MIN_RUN_S = 1.0
#: The terrain test samples the free flight every this many ms, up to the horizon.
SWEEP_SAMPLE_MS = 10.0
SWEEP_HORIZON_MS = 8_000.0


@dataclass(frozen=True)
class Targets:
    """What to aim at, in screen px (y down): pigs (x, y, r), TNT (x, y), blocks (centre,
    outline, material, round) and the supports under pigs (block centres)."""

    pigs: tuple[tuple[float, float, float], ...]
    tnt: tuple[tuple[float, float], ...]
    supports: tuple[tuple[float, float, float], ...]   # (x, y, half width)
    towers: tuple[tuple[float, float, float, float], ...]  # (x0, y0, x1, y1)
    rounds: tuple[tuple[float, float, float], ...]     # (x, y, r)


def targets_of(world: World, camera: Camera) -> Targets:
    """The targets of a settled world seen through ``camera``."""
    pigs, tnt, boxes, rounds = [], [], [], []
    for o in world.objects():
        c = camera.to_screen([list(o.center)])[0]
        if o.kind == "pig":
            pigs.append((float(c[0]), float(c[1]), camera.length_to_screen(o.radius or 0.2)))
        elif o.kind == "tnt":
            tnt.append((float(c[0]), float(c[1])))
        elif o.kind == "block":
            v = camera.to_screen([list(p) for p in o.vertices])
            boxes.append((float(v[:, 0].min()), float(v[:, 1].min()), float(v[:, 0].max()),
                          float(v[:, 1].max())))
            if o.shape == "circle":
                rounds.append((float(c[0]), float(c[1]), camera.length_to_screen(o.radius)))
    supports = []
    for x, y, r in pigs:
        below = [b for b in boxes if b[0] - 1 <= x <= b[2] + 1 and y + r - 4 <= b[1] <= y + r + 6]
        for b in below[:1]:
            supports.append((0.5 * (b[0] + b[2]), 0.5 * (b[1] + b[3]), 0.5 * (b[2] - b[0])))
    return Targets(tuple(pigs), tuple(tnt), tuple(supports), tuple(_clusters(boxes)),
                   tuple(rounds))


def _inside(points: np.ndarray, poly: np.ndarray) -> np.ndarray:
    """(n,) bool: which of ``points`` (n, 2) lie inside the polygon ``poly`` (m, 2), even-odd."""
    x, y = points[:, 0][:, None], points[:, 1][:, None]
    x0, y0 = poly[:, 0][None, :], poly[:, 1][None, :]
    x1, y1 = np.roll(poly[:, 0], -1)[None, :], np.roll(poly[:, 1], -1)[None, :]
    spans = (y0 > y) != (y1 > y)
    with np.errstate(divide="ignore", invalid="ignore"):
        cross_x = x0 + (y - y0) * (x1 - x0) / (y1 - y0)
    return np.asarray((spans & (x < cross_x)).sum(axis=1) % 2 == 1)


def terrain_run_px(model: LaunchModel, sling: Sequence[int], release: tuple[int, int],
                   world: World, camera: Camera) -> float:
    """How far right of the sling's reference point (screen px) the free flight of ``release``
    first meets the terrain — the world's platforms or its ground (the bird's centre within its
    radius of the ground) — or inf when it does not within the screen and the horizon."""
    flight = model.fly(sling, release)
    t = np.arange(0.0, SWEEP_HORIZON_MS, SWEEP_SAMPLE_MS)
    x, y = flight.position(t)
    keep = (x <= camera.width + 50) & (y <= camera.height + 50)
    if not keep.all():
        stop = int(np.argmin(keep))
        x, y = x[:stop + 1], y[:stop + 1]
    pts = camera.to_world(np.stack([x, y], axis=1))
    waiting = world.birds_waiting
    radius = world.params.bird(waiting[0]).collides_radius if waiting else 0.0
    hit = pts[:, 1] <= world.ground_y + radius
    for o in world.objects():
        if o.kind == "platform":
            hit |= _inside(pts, np.asarray(o.vertices, dtype=np.float64))
    if not hit.any():
        return math.inf
    return float(x[int(np.argmax(hit))] - model.reference_point(sling)[0])


def sweep_angles(model: LaunchModel, sling: Sequence[int], world: World, camera: Camera,
                 step_deg: float) -> list[float]:
    """The sweep's launch angles (degrees, ascending): the ``step_deg`` lattice over
    :data:`SWEEP_LIMITS_DEG` without the angles whose flight meets the terrain within
    :data:`SWEEP_MIN_RUN_S` sling scales (:func:`terrain_run_px`)."""
    lo, hi = SWEEP_LIMITS_DEG
    min_run = SWEEP_MIN_RUN_S * float(sling[2] + sling[3])
    out = []
    for angle in np.arange(math.ceil(lo / step_deg) * step_deg, hi + 1e-9, step_deg):
        rel = model.release_point(sling, float(angle))
        try:
            run = terrain_run_px(model, sling, (int(rel[0]), int(rel[1])), world, camera)
        except LaunchError:
            continue
        if run >= min_run:
            out.append(round(float(angle), 6))
    return out


def _clusters(boxes: list[tuple[float, float, float, float]], gap: float = 3.0
              ) -> list[tuple[float, float, float, float]]:
    """Bounding boxes of groups of touching blocks (within ``gap`` px), leftmost first."""
    parent = list(range(len(boxes)))

    def root(i: int) -> int:
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    for i, a in enumerate(boxes):
        for j in range(i):
            b = boxes[j]
            if a[0] - gap <= b[2] and b[0] - gap <= a[2] and a[1] - gap <= b[3] and \
                    b[1] - gap <= a[3]:
                parent[root(i)] = root(j)
    groups: dict[int, list[int]] = {}
    for i in range(len(boxes)):
        groups.setdefault(root(i), []).append(i)
    out = [(min(boxes[i][0] for i in g), min(boxes[i][1] for i in g),
            max(boxes[i][2] for i in g), max(boxes[i][3] for i in g)) for g in groups.values()]
    return sorted(out)


def arrival_tap_ms(model: LaunchModel, sling: Sequence[int], release: tuple[int, int],
                   target: tuple[float, float], distance_px: float) -> int | None:
    """Ms after the release at which the model's flight first comes within ``distance_px`` of
    ``target`` (screen px), or None when it never does."""
    flight = model.fly(sling, release)
    t = np.arange(0.0, TAP_HORIZON_MS, TAP_SAMPLE_MS)
    x, y = flight.position(t)
    near = np.hypot(x - target[0], y - target[1]) <= distance_px
    if not near.any():
        return None
    return max(1, int(t[int(np.argmax(near))]))


def _taps(model: LaunchModel, sling: Sequence[int], bird: str, release: tuple[int, int],
          target: tuple[float, float]) -> list[int]:
    """Tap times (ms) by arrival for ``bird`` at ``target``; [] for a bird without one."""
    s = float(sling[2] + sling[3])
    if bird == "BirdWhite":
        try:
            above = model.fly(sling, release).time_at_x(target[0])
        except (LaunchError, ZeroDivisionError):
            return []
        return [int(above * f) for f in WHITE_TAP_SHARES if above * f > 1]
    taps = []
    for d in TAP_DISTANCE_S.get(bird, ()):
        tap = arrival_tap_ms(model, sling, release, target, d * s)
        if tap is not None:
            taps.append(tap)
    return taps


def first_tap(model: LaunchModel, sling: Sequence[int], bird: str | None,
              release: tuple[int, int], target: tuple[float, float]) -> int:
    """The bird's first tap by arrival at ``target`` (ms; 0: none or no ability), for a bird
    named as a scene names it ("yellow") or as a level does ("BirdYellow")."""
    if not bird:
        return 0
    name = bird if bird.startswith("Bird") else f"Bird{bird.capitalize()}"
    taps = _taps(model, sling, name, release, target)
    return taps[0] if taps else 0


class _Bag:
    """Candidates in order, without duplicates (same release and tap)."""

    def __init__(self) -> None:
        self.items: list[Candidate] = []
        self._seen: set[tuple[int, int, int]] = set()

    def add(self, cand: Candidate) -> None:
        if cand.key not in self._seen:
            self._seen.add(cand.key)
            self.items.append(cand)


def _aimed(bag: _Bag, model: LaunchModel, sling: Sequence[int], bird: str, kind: str,
           point: tuple[float, float], why: str) -> None:
    """The model's low and high arcs at ``point``, each with no tap and the bird's taps."""
    try:
        aims = model.aim(sling, point)
    except LaunchError:
        return
    for a in aims:
        rel = (int(a.release[0]), int(a.release[1]))
        note = f"{why}, {a.label} arc {a.launch_angle_deg:.2f}°"
        bag.add(Candidate(rel, 0, kind, point, note))
        for tap in _taps(model, sling, bird, rel, point):
            bag.add(Candidate(rel, tap, kind, point, f"{note}, tap {tap} ms by arrival"))


def candidates(model: LaunchModel, sling: Sequence[int], bird: str, targets: Targets, *,
               rebound: Sequence[tuple[float, float, tuple[float, float]]] = (),
               sweep: Sequence[float] = ()) -> list[Candidate]:
    """Every candidate for ``bird`` ("BirdRed", …) in priority order (module docstring).

    ``rebound``: the planner's intervals as (lo, hi) launch degrees and the target (px);
    ``sweep``: the sweep's launch angles (degrees; :func:`sweep_angles`)."""
    bag = _Bag()
    for lo, hi, target in rebound:
        w = hi - lo
        for a, where in ((0.5 * (lo + hi), "centre"), (lo + w / 6, "near its low edge"),
                         (hi - w / 6, "near its high edge")):
            rel = model.release_point(sling, a)
            bag.add(Candidate((int(rel[0]), int(rel[1])), 0, "rebound", target,
                              f"rebound interval [{lo:.2f}°, {hi:.2f}°] (launch), {where}",
                              (lo, hi)))
    for x, y, _r in targets.pigs:
        _aimed(bag, model, sling, bird, "pig", (x, y), f"pig at ({x:.0f}, {y:.0f})")
    for x, y in targets.tnt:
        _aimed(bag, model, sling, bird, "tnt", (x, y), f"TNT at ({x:.0f}, {y:.0f})")
    for x, y, r in targets.pigs:
        _aimed(bag, model, sling, bird, "pig", (x - r, y), f"left of the pig at ({x:.0f}, "
               f"{y:.0f})")
    for x, y, hw in targets.supports:
        _aimed(bag, model, sling, bird, "support", (x, y), f"support at ({x:.0f}, {y:.0f})")
        _aimed(bag, model, sling, bird, "support", (x - hw, y), f"left side of the support "
               f"at ({x:.0f}, {y:.0f})")
    for x0, y0, x1, y1 in targets.towers:
        for y, where in ((y1 - 4, "base"), (0.5 * (y0 + y1), "middle"), (y0 + 3, "top")):
            _aimed(bag, model, sling, bird, "tower", (x0 + 2, y),
                   f"{where} of the structure ({x0:.0f}, {y0:.0f})–({x1:.0f}, {y1:.0f})")
    for x, y, r in targets.rounds:
        _aimed(bag, model, sling, bird, "round", (x - r, y), f"round block at ({x:.0f}, "
               f"{y:.0f})")
    pct = NAIVE_TAP_PERCENT.get(bird, 0)
    for x, y, _r in targets.pigs:
        for low in model.aim(sling, (x, y))[:1]:
            rel = (int(low.release[0]), int(low.release[1]))
            tap = model.tap_ms(sling, rel, (x, y), pct) if pct else 0
            bag.add(Candidate(rel, tap, "naive", (x, y), f"the naive shot at the pig at "
                              f"({x:.0f}, {y:.0f})"))
    for angle in sweep:
        rel = model.release_point(sling, float(angle))
        bag.add(Candidate((int(rel[0]), int(rel[1])), 0, "sweep", None,
                          f"sweep at launch {float(angle):.1f}°"))
    for cand in _tapped_sweep(model, sling, bird, targets, sweep):
        bag.add(cand)
    return bag.items


def _tapped_sweep(model: LaunchModel, sling: Sequence[int], bird: str, targets: Targets,
                  sweep: Sequence[float]) -> list[Candidate]:
    """For a bird with an ability, every other sweep angle with taps at
    :data:`SWEEP_TAP_SHARES` of the time its free flight takes to reach the nearest pig's x
    (screen px): a yellow or blue bird's early tap bends a flight no aimed arc can fly."""
    shares = SWEEP_TAP_SHARES.get(bird, ())
    if not shares or not targets.pigs:
        return []
    px = min(x for x, _y, _r in targets.pigs)
    out = []
    for angle in sweep[::2]:
        rel = model.release_point(sling, float(angle))
        release = (int(rel[0]), int(rel[1]))
        try:
            arrive = model.fly(sling, release).time_at_x(px)
        except (LaunchError, ZeroDivisionError, ValueError):
            continue
        if not (math.isfinite(arrive) and arrive > 0):
            continue
        for share in shares:
            tap = int(arrive * share)
            if tap > 1:
                out.append(Candidate(release, tap, "sweep", None,
                                     f"sweep at launch {float(angle):.1f}°, tap {tap} ms "
                                     f"({share:.0%} of the way to the nearest pig)"))
    return out


def nudged(model: LaunchModel, sling: Sequence[int], cand: Candidate,
           offsets_deg: Sequence[float]) -> list[Candidate]:
    """``cand`` turned by each of ``offsets_deg`` (launch degrees), same tap: the local
    refinement around a good shot."""
    base = model.release_angle(sling, cand.release)
    out = []
    for d in offsets_deg:
        rel = model.release_point(sling, base + d)
        out.append(Candidate((int(rel[0]), int(rel[1])), cand.tap_ms, "refine", cand.target,
                             f"{cand.why}; refined by {d:+.2f}°", cand.interval_deg))
    return out


def launch_angle(model: LaunchModel, sling: Sequence[int], cand: Candidate) -> float:
    """The launch angle (degrees) of a candidate's release point."""
    return float(model.release_angle(sling, cand.release))


