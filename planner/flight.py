"""Numeric flight of a fan of launch angles over a per-pixel scene (the refinement stage's physics).

The qualitative search (:mod:`planner.rebound`) tells *where* to look; this module tells
*exactly which* launch angles of a neighbourhood reach the target under the same physical
model: parabolic flight under gravity, a bounce that splits the velocity into its normal and
tangential parts (restitution on the normal, friction on the tangential part, paper Section 3.4),
and a SLIDE contact when the bounce would be too weak to leave the surface. The bird is a disc
of :data:`BIRD_RADIUS_PX` (obstacles dilated by it, the ground line being the plane its centre
bounces on; see :meth:`PixelScene.from_representation`), chosen with the robust core of
:mod:`planner.refine` by leave-one-scene-out cross-validation on the BTC scenes.

Frames and units
----------------
* Positions are **image pixels** (x right, **y down**), floats; the physics runs in the same
  pixels with **y up** (velocities ``vx, vy_up``), so a launch angle is in **degrees
  counter-clockwise from +x, y up** (0° right, 90° up, −40° down-right).
* Time is whatever unit makes ``velocity`` and ``gravity`` consistent (only v²/g matters for the
  path). Each step advances every ray by at most ``step_px`` pixels of arc length.

All rays of a fan are stepped together (numpy over angles, no per-ray Python loop).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import cv2
import numpy as np

from game.cells import FLIGHT_FREE, Cell
from planner.defaults import BIRD_RADIUS_PX

#: rows of ground appended below the image: "everything below the image is ground"
GROUND_PAD = 24

#: contact model: "scale" (paper: v' = friction·w − restitution·u) or "disc" (Coulomb, spin)
CONTACT_MODEL = "scale"

#: dilation (px) of the ground for the bird's centre (see PixelScene.from_representation)
GROUND_RADIUS_PX = 0.0

#: a ray reaching the target slower than this fraction of the launch speed does not count
MIN_HIT_SPEED_FRAC = 0.0

#: rebounds allowed before the target is reached
MAX_BOUNCES = 8


def dilate_disc(mask: np.ndarray, radius: float) -> np.ndarray:
    """(H, W) bool ``mask`` grown by a disc of ``radius`` px (pixel centres within radius).

    >>> m = np.zeros((7, 7), bool); m[3, 3] = True
    >>> int(dilate_disc(m, 2.0).sum())
    13
    """
    k = int(math.floor(radius))
    if k <= 0:
        return mask.copy()
    yy, xx = np.mgrid[-k:k + 1, -k:k + 1]
    ker = ((xx * xx + yy * yy) <= radius * radius + 1e-9).astype(np.uint8)
    return cv2.dilate(mask.astype(np.uint8), ker, borderType=cv2.BORDER_CONSTANT,
                      borderValue=0) > 0


@dataclass(frozen=True, eq=False)
class PixelScene:
    """A per-pixel obstacle field for numeric flight, built once per representation.

    ``solid`` (H+pad, W) bool: True where the bird's centre collides — the obstacles (any
    type but background, sling and birds; the rows below the image are ground) dilated by
    ``bird_radius`` (the ground by ``ground_radius``). ``normal`` (H+pad, W, 2) float32: the
    outward unit normal in the **y-up** frame (n_x, n_y_up), from the smoothed ``solid`` field
    (so a disc meeting a corner is pushed away from the corner), defined near every boundary.
    ``types`` (H+pad, W) uint8 type ids (not dilated).
    """

    solid: np.ndarray
    normal: np.ndarray
    types: np.ndarray
    height: int = field(default=0)
    width: int = field(default=0)
    bird_radius: float = field(default=0.0)

    def __post_init__(self) -> None:
        if self.solid.ndim != 2 or self.normal.shape != (*self.solid.shape, 2):
            raise ValueError(
                f"expected solid (H,W) and normal (H,W,2), got {self.solid.shape} and "
                f"{self.normal.shape}"
            )

    @classmethod
    def from_representation(cls, representation: np.ndarray, *,
                            bird_radius: float | None = None,
                            ground_radius: float | None = None) -> PixelScene:
        """Build from an (H, W, 3) uint8 representation (channel 0 type id).

        ``bird_radius`` (px, default :data:`BIRD_RADIUS_PX`): the bird is a disc of that radius,
        so every obstacle but the ground is dilated by it (the configuration space of the
        disc's centre): a ray — the centre — collides where the disc would touch the obstacle,
        and cannot pass a gap narrower than the disc's diameter. ``ground_radius`` (px, default
        :data:`GROUND_RADIUS_PX`) does the same for the ground (type 1 and the rows below the
        image); 0 = the ground line is where the centre bounces. 0 and 0 = the point bird.
        """
        r = BIRD_RADIUS_PX if bird_radius is None else float(bird_radius)
        rg = GROUND_RADIUS_PX if ground_radius is None else float(ground_radius)
        if not (r >= 0 and rg >= 0):
            raise ValueError(f"expected bird_radius, ground_radius >= 0 px, got {bird_radius}, "
                             f"{ground_radius}")
        if representation.ndim != 3 or representation.shape[2] < 1:
            raise ValueError(f"expected an (H, W, 3) representation, got {representation.shape}")
        types = representation[..., 0].astype(np.uint8)
        h, w = types.shape
        pad = np.full((GROUND_PAD, w), Cell.GROUND, np.uint8)
        types = np.vstack([types, pad])
        solid = ~np.isin(types, FLIGHT_FREE)
        ground = types == Cell.GROUND
        solid = dilate_disc(solid & ~ground, r) | dilate_disc(ground, rg)
        # Outward normal = minus the gradient of a smoothed solid field; y-up flips the row axis.
        field_ = cv2.GaussianBlur(solid.astype(np.float32), (0, 0), 1.5,
                                  borderType=cv2.BORDER_REPLICATE)
        gy, gx = np.gradient(field_)
        nx, ny_up = -gx, gy
        norm = np.hypot(nx, ny_up)
        ok = norm > 1e-6
        normal = np.zeros((*types.shape, 2), np.float32)
        normal[..., 0] = np.where(ok, nx / np.where(ok, norm, 1), 0.0)
        normal[..., 1] = np.where(ok, ny_up / np.where(ok, norm, 1), 1.0)
        return cls(solid=solid, normal=normal, types=types, height=h, width=w,
                   bird_radius=r)


@dataclass(frozen=True)
class FanResult:
    """Outcome of :func:`fly_fan` for ``n`` launch angles.

    ``hit`` (n,) bool: the ray touched the target. ``bounces`` (n,) int: rebounds before that.
    ``hit_speed`` (n,) float: speed when it touched the target (0 if it did not).
    ``slides`` (n,) int: sliding contacts (steps in contact without a rebound) on the way.
    ``turn_points`` list of n lists of (x, y) image px where the ray bounced (or started sliding).
    """

    angles_deg: np.ndarray
    hit: np.ndarray
    bounces: np.ndarray
    turn_points: list[list[tuple[float, float]]]
    path: np.ndarray | None = None
    hit_speed: np.ndarray | None = None
    slides: np.ndarray | None = None


@dataclass(frozen=True)
class _FanModel:
    """The constants of one :func:`fly_fan` call (speeds in the velocity's units, px)."""

    gravity: float
    restitution: float
    friction: float
    step_px: float
    slide_speed: float  # a rebound slower than this (along the normal) slides
    min_speed: float  # a ray slower than this is spent
    min_hit_speed: float  # a ray touching the target slower than this does not count
    max_bounces: int
    max_contacts: int
    contact: str
    record_turns: bool


@dataclass(eq=False)
class _Rays:
    """The state of every ray of a fan (arrays over rays; ``idx`` the rays still flying).
    Positions image px (y down), velocities y up; ``spin`` ω·r of the disc (CCW +)."""

    x: np.ndarray
    y: np.ndarray
    vx: np.ndarray
    vy: np.ndarray
    idx: np.ndarray
    hit: np.ndarray
    hit_speed: np.ndarray
    contacts: np.ndarray
    slides: np.ndarray
    bounces: np.ndarray
    spin: np.ndarray
    turns: list[list[tuple[float, float]]]

    @classmethod
    def launch(cls, origin: tuple[float, float], angles_deg: np.ndarray,
               velocity: float) -> _Rays:
        n = angles_deg.size
        rad = np.deg2rad(angles_deg)
        return cls(x=np.full(n, float(origin[0])), y=np.full(n, float(origin[1])),
                   vx=velocity * np.cos(rad), vy=velocity * np.sin(rad), idx=np.arange(n),
                   hit=np.zeros(n, bool), hit_speed=np.zeros(n),
                   contacts=np.zeros(n, np.int32), slides=np.zeros(n, np.int32),
                   bounces=np.zeros(n, np.int32), spin=np.zeros(n),
                   turns=[[] for _ in range(n)])


def fly_fan(
    scene: PixelScene,
    origin: tuple[float, float],
    angles_deg: np.ndarray,
    velocity: float,
    gravity: float,
    restitution: float,
    friction: float,
    target_mask: np.ndarray,
    *,
    step_px: float = 2.0,
    max_bounces: int = MAX_BOUNCES,
    slide_hop_px: float = 1.5,
    min_speed_frac: float = 0.02,
    record_turns: bool = False,
    record_path: bool = False,
    max_path_px: float = 5000.0,
    max_contacts: int = 600,
    contact: str = CONTACT_MODEL,
    min_hit_speed_frac: float = MIN_HIT_SPEED_FRAC,
) -> FanResult:
    """Fly every launch angle of ``angles_deg`` (degrees CCW from +x, y up) from ``origin``.

    ``origin`` is in image px (y down). ``target_mask`` (H+pad, W) bool marks the target's
    pixels: a ray that enters one has hit. A ray dies when it leaves the image left or right,
    after ``max_bounces`` rebounds, or when its speed drops below ``min_speed_frac·velocity``;
    a ray entering the target slower than ``min_hit_speed_frac·velocity`` stops without a hit.
    ``contact``: "scale" (below) or "disc" (a rigid disc with Coulomb friction and spin).
    Above the image is free air (the game lets birds leave the top of the screen). Work is
    bounded by counts: at most ``max_path_px / step_px`` steps and ``max_contacts`` contacts
    per ray.

    The contact model (y-up, n the outward unit normal at the contact pixel, v = u + w with
    u = (v·n)n the normal and w the tangential part): BOUNCE v' = friction·w − restitution·u
    when the rebound would lift the bird more than ``slide_hop_px``; otherwise SLIDE: the normal
    part is removed and Coulomb friction takes friction·|u| off the tangential speed, so a bird
    glides down a slope steeper than atan(friction) and comes to rest on a flatter one.
    """
    angles = np.asarray(angles_deg, dtype=np.float64).ravel()
    rays = _Rays.launch(origin, angles, velocity)
    model = _FanModel(gravity=gravity, restitution=restitution, friction=friction,
                      step_px=step_px, slide_speed=float(np.sqrt(2.0 * gravity * slide_hop_px)),
                      min_speed=min_speed_frac * velocity,
                      min_hit_speed=min_hit_speed_frac * velocity, max_bounces=max_bounces,
                      max_contacts=max_contacts, contact=contact, record_turns=record_turns)
    path: list[tuple[float, float]] = []
    for _ in range(int(max_path_px / step_px)):  # worst case arc length: a few screen widths
        if rays.idx.size == 0:
            break
        if record_path and rays.idx[0] == 0:
            path.append((float(rays.x[0]), float(rays.y[0])))
        _step(rays, scene, target_mask, model)
    return FanResult(angles_deg=angles, hit=rays.hit, bounces=rays.bounces,
                     turn_points=rays.turns,
                     path=np.array(path, np.float64).reshape(-1, 2) if record_path else None,
                     hit_speed=rays.hit_speed, slides=rays.slides)


def _step(rays: _Rays, scene: PixelScene, target_mask: np.ndarray, m: _FanModel) -> None:
    """Advance every flying ray by ``step_px`` of arc: free rays move on, rays entering the
    target stop (a hit if fast enough), rays entering an obstacle bounce or slide."""
    idx = rays.idx
    xi, yi, vxi, vyi = rays.x[idx], rays.y[idx], rays.vx[idx], rays.vy[idx]
    speed = np.hypot(vxi, vyi)
    dt = m.step_px / np.maximum(speed, 1e-9)
    nx_ = xi + vxi * dt
    ny_ = yi - (vyi * dt - 0.5 * m.gravity * dt * dt)
    nvy = vyi - m.gravity * dt
    px = np.rint(nx_).astype(np.int64)
    py = np.rint(ny_).astype(np.int64)
    hgt, wid = scene.solid.shape
    out = (px < 0) | (px >= wid)
    pyc = np.clip(py, 0, hgt - 1)
    pxc = np.clip(px, 0, wid - 1)
    inside = ~out & ~(py < 0)
    is_target = inside & target_mask[pyc, pxc]
    is_solid = inside & scene.solid[pyc, pxc] & ~is_target
    free = ~out & ~is_target & ~is_solid
    rays.x[idx[free]] = nx_[free]
    rays.y[idx[free]] = ny_[free]
    rays.vx[idx[free]] = vxi[free]
    rays.vy[idx[free]] = nvy[free]
    # too slow a touch does not kill the pig (and the bird stops there)
    rays.hit[idx[is_target]] = speed[is_target] >= m.min_hit_speed
    rays.hit_speed[idx[is_target]] = speed[is_target]
    dead = out | is_target
    if np.any(is_solid):
        k = np.nonzero(is_solid)[0]
        # y up: the ray's offset from the pixel it entered (the corner normal)
        _collide(rays, scene, k, xi[k] - pxc[k], -(yi[k] - pyc[k]),
                 scene.normal[pyc[k], pxc[k]], dead, m)
    dead |= np.hypot(rays.vx[idx], rays.vy[idx]) < m.min_speed
    rays.idx = idx[~dead]


def _collide(rays: _Rays, scene: PixelScene, k: np.ndarray, cx: np.ndarray, cy: np.ndarray,
             nrm: np.ndarray, dead: np.ndarray, m: _FanModel) -> None:
    """Rays ``k`` (positions in ``rays.idx``) entered an obstacle whose smoothed normal is
    ``nrm`` (y up): bounce or slide them, lift them off the surface, count the contact and
    mark in ``dead`` those that are spent."""
    g = rays.idx[k]
    ux, uy = rays.vx[g], rays.vy[g]
    nxk, nyk = nrm[:, 0].astype(np.float64), nrm[:, 1].astype(np.float64)
    vn = ux * nxk + uy * nyk
    # A ray entering a solid pixel while the smoothed normal says it moves away hit a
    # corner: use the direction from that pixel back to the ray as the normal.
    away = vn >= 0
    if away.any():
        cl = np.hypot(cx, cy)
        cl = np.where(cl > 1e-9, cl, 1.0)
        nxk = np.where(away, cx / cl, nxk)
        nyk = np.where(away, cy / cl, nyk)
        vn = ux * nxk + uy * nyk
    into = vn < 0
    bounce = into & (-m.restitution * vn > m.slide_speed)
    slide = into & ~bounce
    if m.contact == "disc":
        nvx, nvy = _disc_response(rays, g, ux, uy, nxk, nyk, vn, into, bounce, m)
    else:
        nvx, nvy = _scale_response(ux, uy, nxk, nyk, vn, bounce, slide, m)
    dead[k[~into]] = True  # still not moving into it: a degenerate contact
    rays.vx[g] = nvx
    rays.vy[g] = nvy
    _lift(rays, scene, g, nxk, nyk)
    rays.contacts[g] += 1
    dead[k[rays.contacts[g] > m.max_contacts]] = True
    rays.bounces[g[bounce]] += 1
    rays.slides[g[slide]] += 1
    if m.record_turns:
        for j in g[bounce]:
            rays.turns[j].append((float(rays.x[j]), float(rays.y[j])))
    dead[k[rays.bounces[g] > m.max_bounces]] = True


def _scale_response(ux: np.ndarray, uy: np.ndarray, nxk: np.ndarray, nyk: np.ndarray,
                    vn: np.ndarray, bounce: np.ndarray, slide: np.ndarray, m: _FanModel
                    ) -> tuple[np.ndarray, np.ndarray]:
    """The paper's contact: v' = friction·w − restitution·u (bounce), or the tangential part
    less friction·|u| (slide); the new velocity (y up)."""
    tx, ty = ux - vn * nxk, uy - vn * nyk
    rebound = -m.restitution * vn
    nvx = np.where(bounce, m.friction * tx + rebound * nxk, 0.0)
    nvy = np.where(bounce, m.friction * ty + rebound * nyk, 0.0)
    tspeed = np.hypot(tx, ty)
    keep = np.clip(1.0 - m.friction * np.abs(vn) / np.maximum(tspeed, 1e-9), 0.0, 1.0)
    return np.where(slide, tx * keep, nvx), np.where(slide, ty * keep, nvy)


def _disc_response(rays: _Rays, g: np.ndarray, ux: np.ndarray, uy: np.ndarray,
                   nxk: np.ndarray, nyk: np.ndarray, vn: np.ndarray, into: np.ndarray,
                   bounce: np.ndarray, m: _FanModel) -> tuple[np.ndarray, np.ndarray]:
    """Rigid disc with Coulomb friction (Box2D-like): the normal part is reversed at
    ``restitution`` (removed when sliding); a tangential impulse opposes the slip of the
    contact point (v·t − ω·r) and is bounded by friction × normal impulse; for a uniform disc
    it changes the slip three times as fast as v_t (I = m r²/2), so at most a third of the
    slip is removed: the disc rolls. Updates ``rays.spin``; returns the new velocity (y up)."""
    tux, tuy = -nyk, nxk  # tangent: the normal turned 90° CCW
    vt = ux * tux + uy * tuy
    slip = vt - rays.spin[g]
    e_n = np.where(bounce, m.restitution, 0.0)
    jmax = m.friction * (1.0 + e_n) * np.abs(vn)
    j = np.sign(slip) * np.minimum(jmax, np.abs(slip) / 3.0)
    vt2 = vt - j
    vn2 = -e_n * vn
    rays.spin[g[into]] += 2.0 * j[into]
    return (np.where(into, vt2 * tux + vn2 * nxk, 0.0),
            np.where(into, vt2 * tuy + vn2 * nyk, 0.0))


def _lift(rays: _Rays, scene: PixelScene, g: np.ndarray, nxk: np.ndarray,
          nyk: np.ndarray) -> None:
    """Lift rays ``g`` half a pixel off the surface (along the normal, where that pixel is
    free) so that a slide makes progress."""
    hgt, wid = scene.solid.shape
    lx, ly = rays.x[g] + 0.5 * nxk, rays.y[g] - 0.5 * nyk
    lpx = np.clip(np.rint(lx).astype(np.int64), 0, wid - 1)
    lpy = np.clip(np.rint(ly).astype(np.int64), 0, hgt - 1)
    free_lift = ~scene.solid[lpy, lpx] | (ly < 0)
    rays.x[g] = np.where(free_lift, lx, rays.x[g])
    rays.y[g] = np.where(free_lift, ly, rays.y[g])


def step_path(scene: PixelScene, origin: tuple[float, float], angle_deg: float, velocity: float,
              gravity: float, restitution: float, friction: float, target_mask: np.ndarray,
              max_points: int = 4000) -> np.ndarray:
    """(N, 2) int32 image px (y down) of the numeric flight of one launch angle."""
    res = fly_fan(scene, origin, np.array([angle_deg]), velocity, gravity, restitution,
                  friction, target_mask, record_path=True)
    path = res.path if res.path is not None else np.zeros((0, 2))
    return np.rint(path[:max_points]).astype(np.int32)
