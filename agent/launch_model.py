"""The launch model of the game being played: picked, checked against the first flight, and
calibrated between shots.

Two games speak the same protocol with different launch physics (:mod:`game.launch`). The
agent's :class:`ModelKeeper` holds the model the policy aims with:

1. ``--launch-model NAME`` fixes it (never changed, only calibrated);
2. otherwise the first screenshot picks it (:func:`game.launch.pick_model`: a 640×480
   screenshot, the ``sciencebirds`` dialect or a server that answers ground truth is Science
   Birds, else the 2014 Chrome game);
3. the first observed flight then decides between the models (:func:`game.launch.best_fit`
   on the free flight), unless the model was fixed;
4. every observed flight calibrates the model (``LaunchModel.calibrate``; a calibration that
   fits that very flight worse than the model it came from is not kept), and the predicted
   and observed flights are compared: RMS vertical error in px before and after.

Flights are seen where the server tells: the ground truth's ``Trajectory`` points (Science
Birds, MIDs 61–64). The 2014 server has no ground truth: there the flight is the trail of dots
vision traces in the first screenshot after the shot (``Scene.trail``, :mod:`vision.trail`) —
the agent says which shot to expect (:meth:`ModelKeeper.expect_trail`) and hands the next
scene's trail over (:meth:`ModelKeeper.on_trail`); the pick and the calibration are the same.

Only the free flight is fitted (:func:`free_flight`): the trail up to its first impact, tap or
slide along a block, i.e. the longest start of it that one parabola explains.

Screen pixels, y down; a trail is a sequence of (x, y) points in flight order.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Sequence
from dataclasses import dataclass, fields, is_dataclass
from typing import Any

import numpy as np

from agent.records import EventLog
from game.launch import LaunchError, LaunchModel, best_fit, get_model, pick_model

#: A free flight ends where its heading turns by more than this between two trail segments
#: (an impact or a bounce; gravity turns a dotted parabola by a few degrees per dot).
MAX_TURN_DEG = 15.0
#: Fewest free-flight points worth fitting a model to.
MIN_TRAIL_POINTS = 5
#: A free flight is a parabola on the screen: no point of it lies farther than this (px) from
#: the parabola fitted to it (vision's dots are within 0.5 px, the ground truth's exact; a
#: bird sliding along a block or sped up by a tap leaves it by more within a few dots).
MAX_FIT_PX = 2.0


def free_flight(trail: Sequence[Sequence[float]]) -> list[tuple[float, float]]:
    """The trail up to its first impact (screen px, y down): points in order until the
    heading of the path turns by more than :data:`MAX_TURN_DEG` or x runs backwards, then
    the longest start of those that one parabola y(x) fits within :data:`MAX_FIT_PX`.

    >>> arc = [(x, 300 - 0.8 * x + 0.002 * x * x) for x in range(0, 400, 20)]
    >>> bounce = [(400.0, 270.0), (410.0, 250.0)]   # up again: it hit something
    >>> len(free_flight(arc + bounce)) == len(arc)
    True
    >>> slide = [(400.0 + 20 * k, arc[-1][1] - 1.0 * k) for k in range(1, 8)]  # along a roof
    >>> len(free_flight(arc + slide)) - len(arc) <= 1
    True
    """
    return _parabola_start(_unturned(trail))


def _unturned(trail: Sequence[Sequence[float]]) -> list[tuple[float, float]]:
    """The trail's points until its heading turns by more than :data:`MAX_TURN_DEG` or x
    runs backwards."""
    pts = [(float(p[0]), float(p[1])) for p in trail]
    if len(pts) < 3:
        return pts
    out = pts[:2]
    heading = _heading(pts[0], pts[1])
    for p in pts[2:]:
        if p[0] <= out[-1][0]:
            break
        h = _heading(out[-1], p)
        if abs(h - heading) > MAX_TURN_DEG:
            break
        out.append(p)
        heading = h
    return out


def _heading(a: tuple[float, float], b: tuple[float, float]) -> float:
    return math.degrees(math.atan2(a[1] - b[1], b[0] - a[0]))  # y up


def _fits(pts: list[tuple[float, float]], n: int) -> bool:
    """Whether one parabola y(x) fits the first ``n`` points within :data:`MAX_FIT_PX`."""
    xy = np.asarray(pts[:n])
    x = xy[:, 0] - xy[0, 0]
    try:
        coef = np.polyfit(x, xy[:, 1], 2)
    except (np.linalg.LinAlgError, ValueError):
        return False
    return bool(np.abs(np.polyval(coef, x) - xy[:, 1]).max() <= MAX_FIT_PX)


def _parabola_start(pts: list[tuple[float, float]]) -> list[tuple[float, float]]:
    """The longest start of ``pts`` (in flight order, x increasing) that one parabola fits
    (binary search over its length: a longer start never fits better); [] when not even
    the first :data:`MIN_TRAIL_POINTS` do."""
    if len(pts) < MIN_TRAIL_POINTS or _fits(pts, len(pts)):
        return pts
    lo, hi = MIN_TRAIL_POINTS, len(pts)   # lo fits, hi does not
    if not _fits(pts, lo):
        return []
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if _fits(pts, mid):
            lo = mid
        else:
            hi = mid
    return pts[:lo]


def trail_of(ground_truth: Any) -> list[tuple[float, float]]:
    """The ``Trajectory`` points of a ground-truth reply (Science Birds GeoJSON: a list of
    FeatureCollections, or one), screen px; [] when it has none."""
    collections = ground_truth if isinstance(ground_truth, list) else [ground_truth]
    for fc in collections:
        features = fc.get("features", []) if isinstance(fc, dict) else []
        for feature in features:
            props = feature.get("properties", {}) if isinstance(feature, dict) else {}
            if props.get("label") != "Trajectory":
                continue
            coords = feature.get("geometry", {}).get("coordinates", [])
            try:
                return [(float(c[0]), float(c[1])) for c in coords]
            except (TypeError, ValueError, IndexError):
                return []
    return []


@dataclass(frozen=True)
class FlightCheck:
    """One observed flight against the model: its free-flight points, the RMS vertical error
    (px) of the model's prediction before and after calibrating on it, the model then, and
    where the flight was seen ("ground truth" or "screenshot": vision's trail)."""

    points: int
    error_px: float
    calibrated_error_px: float
    model: str
    source: str = "ground truth"

    def to_json(self) -> dict[str, Any]:
        return {"points": self.points, "error_px": round(self.error_px, 2),
                "calibrated_error_px": round(self.calibrated_error_px, 2), "model": self.model,
                "source": self.source}


class ModelKeeper:
    """The agent's launch model (see the module docstring). ``forced`` a model name or None
    (choose); ``dialect`` the protocol dialect; ``events`` gets one line per choice and per
    calibration."""

    def __init__(self, forced: str | None, dialect: str, events: EventLog) -> None:
        self.forced = forced
        self.dialect = dialect
        self.events = events
        self.model: LaunchModel = get_model(forced) if forced else pick_model(dialect)[0]
        self.why = ("--launch-model" if forced
                    else pick_model(dialect)[1] + " (until a screenshot or a flight says more)")
        self._sized = forced is not None
        self._fitted = forced is not None
        self._truth = False  # the server answers ground truth (on_ground_truth)
        self.checks: list[FlightCheck] = []
        self._expected: tuple[tuple[float, ...], tuple[float, ...]] | None = None

    def _say(self, why: str) -> None:
        self.why = why
        self.events("launch_model", f"launch model {self.model.name}: {why}", logging.INFO,
                    model=self.model.name, why=why)

    def start(self) -> None:
        """Say which model the round starts with."""
        self._say(self.why)

    def on_screenshot(self, width: int, height: int) -> bool:
        """The first screenshot's size may pick the model; True when the model changed."""
        if self._sized or width <= 0 or height <= 0:
            return False
        self._sized = True
        model, why = pick_model(self.dialect, screenshot_size=(width, height),
                                ground_truth=self._truth)
        if model.name == self.model.name:
            self.why = f"{why} ({width}x{height} screenshots)"
            return False
        self.model = model
        self._say(why)
        return True

    def on_ground_truth(self) -> bool:
        """The server answers ground truth, which the 2014 Chrome game's server never does: a
        Science Birds game, until a flight says otherwise (not when the model was fixed or a
        flight has picked it). True when the model changed."""
        if self._fitted:
            return False
        self._truth = True
        model, why = pick_model(self.dialect, ground_truth=True)
        if model.name == self.model.name:
            return False
        self.model = model
        self._say(why)
        return True

    def on_flight(self, trail: Sequence[Sequence[float]], sling: Sequence[float],
                  release: Sequence[float], source: str = "ground truth"
                  ) -> tuple[bool, FlightCheck | None]:
        """An observed flight of a shot released at ``release``: the first one picks the model
        that fits it best (unless fixed), every one calibrates it. Returns (model changed or
        calibrated, the check; None when the trail is too short to say anything)."""
        pts = free_flight(trail)
        if len(pts) < MIN_TRAIL_POINTS:
            return False, None
        before = self.model
        try:
            error = before.trail_error(pts, sling, release)
            if not self._fitted:
                self._fitted = True
                fitted, errors = best_fit(pts, sling, release)
                if fitted.name != before.name:
                    self.model = fitted
                    shown = ", ".join(f"{k} {v:.1f} px" for k, v in errors.items())
                    self._say(f"the first flight fits {fitted.name} best ({shown})")
            fitted_error = self.model.trail_error(pts, sling, release)
            tuned = self.model.calibrate(pts, sling, release)
            after = tuned.trail_error(pts, sling, release)
            if after <= fitted_error:  # a calibration that explains the flight worse is dropped
                self.model = tuned
            else:
                after = fitted_error
        except LaunchError as exc:
            self.events("calibration_failed", f"the flight could not be fitted: {exc}",
                        logging.INFO)
            return False, None
        check = FlightCheck(len(pts), error, after, self.model.name, source)
        self.checks.append(check)
        self.events("flight", f"flight of {len(pts)} points ({source}): {before.name} "
                    f"predicted it within "
                    f"{error:.1f} px RMS, {self.model.name} calibrated {after:.1f} px",
                    logging.INFO, **check.to_json())
        return self.model != before, check

    def expect_trail(self, sling: Sequence[float], release: Sequence[float]) -> None:
        """A shot from the sling box ``sling`` released at ``release`` (screen px) was made
        where the server shows no flight: the trail in the next scene is its flight
        (:meth:`on_trail`)."""
        self._expected = (tuple(float(v) for v in sling), tuple(float(v) for v in release))

    def on_trail(self, trail: Sequence[Sequence[float]]) -> tuple[bool, FlightCheck | None]:
        """The trail vision found in the first scene after an expected shot (any other scene's
        is not that shot's): :meth:`on_flight` with it. The expectation is used up either way:
        a scene without a trail (the level ended, a reload) says nothing about the shot."""
        if self._expected is None:
            return False, None
        sling, release = self._expected
        self._expected = None
        if not trail:
            return False, None
        return self.on_flight(trail, sling, release, source="screenshot")

    def summary(self) -> dict[str, Any]:
        """For ``summary.json``: the model, why, its parameters and the flights seen."""
        return {"name": self.model.name, "why": self.why, "params": _params(self.model),
                "flights": [c.to_json() for c in self.checks]}


def _params(model: LaunchModel) -> dict[str, float]:
    """The model's numeric fields (its calibrated parameters)."""
    out: dict[str, float] = {}
    if not is_dataclass(model):
        return out
    for f in fields(model):
        value = getattr(model, f.name)
        if isinstance(value, float | int) and not isinstance(value, bool):
            out[f.name] = round(float(value), 6)
    return out
