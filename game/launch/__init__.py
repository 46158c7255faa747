"""The launch models of the two real games, behind one interface (:class:`LaunchModel`).

* :mod:`game.launch.aibirds2014` — the 2014 Chrome game as the organisers' trajectory planner
  computes it (the AIBirds competition's original game).
* :mod:`game.launch.sciencebirds` — Science Birds (Unity), from the game's launch code.

``get_model(name)`` builds one by name (:data:`MODEL_NAMES`); :func:`pick_model` chooses the
model for the game being played from what an agent knows (the protocol dialect, the screenshot
size, an observed flight) and says why; :func:`best_fit` tells which model explains an observed
flight better.

>>> get_model("sciencebirds").name, MODEL_NAMES
('sciencebirds', ('aibirds2014', 'sciencebirds'))
>>> model, why = pick_model(dialect="aibirds", screenshot_size=(640, 480))
>>> model.name, why
('sciencebirds', '640x480 screenshots are Science Birds (SAIL-ON/Phy-Q)')
"""

from __future__ import annotations

from collections.abc import Sequence

from game.launch.aibirds2014 import AIBirds2014
from game.launch.base import Aim, Flight, LaunchError, LaunchModel
from game.launch.sciencebirds import ScienceBirds

__all__ = ["MODEL_NAMES", "Aim", "Flight", "LaunchError", "LaunchModel", "best_fit",
           "get_model", "pick_model"]

_MODELS: dict[str, type[LaunchModel]] = {"aibirds2014": AIBirds2014, "sciencebirds": ScienceBirds}
#: Every model name, the registry's keys.
MODEL_NAMES: tuple[str, ...] = tuple(_MODELS)


def get_model(name: str, **params: float) -> LaunchModel:
    """A launch model by name with its default (or given) parameters."""
    try:
        cls = _MODELS[name]
    except KeyError:
        raise LaunchError(f"expected a launch model in {', '.join(MODEL_NAMES)}, got {name!r}")\
            from None
    return cls(**params)


def best_fit(trail: Sequence[Sequence[float]], sling: Sequence[float], release: Sequence[float],
             models: Sequence[LaunchModel] | None = None) -> tuple[LaunchModel, dict[str, float]]:
    """The model whose (calibrated) flight of ``release`` lies closest to an observed trail
    (screen px, y down), and each model's RMS vertical error in px by name.

    Each model is first calibrated on the trail (what the agent would do after the shot), so
    the comparison is of the models' shapes, not of a scale guess."""
    candidates = list(models) if models is not None else [get_model(n) for n in MODEL_NAMES]
    if not candidates:
        raise LaunchError("expected at least one model to compare, got none")
    errors: dict[str, float] = {}
    fitted: dict[str, LaunchModel] = {}
    for model in candidates:
        tuned = model.calibrate(trail, sling, release)
        fitted[model.name] = tuned
        errors[model.name] = tuned.trail_error(trail, sling, release)
    best = min(errors, key=lambda n: errors[n])
    return fitted[best], errors


def pick_model(dialect: str | None = None, screenshot_size: tuple[int, int] | None = None,
               trail: Sequence[Sequence[float]] | None = None,
               sling: Sequence[float] | None = None,
               release: Sequence[float] | None = None,
               ground_truth: bool = False) -> tuple[LaunchModel, str]:
    """The launch model for the game being played and one line saying why.

    In order of strength: an observed flight (``trail`` with its ``sling`` and ``release``,
    screen px) picks the model that fits it best; a 640×480 screenshot is Science Birds (the
    SAIL-ON and Phy-Q builds); the ``sciencebirds`` protocol dialect is Science Birds; a server
    that answers ground truth (``ground_truth``: MIDs 61–64, which the 2014 Chrome game's
    server does not have) is Science Birds; anything else (the ``aibirds`` dialect at 840×480)
    is the 2014 Chrome game.
    """
    if trail is not None:
        if sling is None or release is None:
            raise LaunchError("expected the sling box and the release point with a trail")
        model, errors = best_fit(trail, sling, release)
        shown = ", ".join(f"{k} {v:.1f} px" for k, v in errors.items())
        return model, f"the observed flight fits {model.name} best ({shown})"
    if screenshot_size is not None and tuple(screenshot_size) == (640, 480):
        return ScienceBirds(), "640x480 screenshots are Science Birds (SAIL-ON/Phy-Q)"
    if dialect == "sciencebirds":
        return ScienceBirds(), "the sciencebirds protocol dialect"
    if dialect not in (None, "aibirds"):
        raise LaunchError(f"expected the dialect 'aibirds' or 'sciencebirds', got {dialect!r}")
    if ground_truth:
        return ScienceBirds(), ("the server answers ground truth (Science Birds; the 2014 "
                                "Chrome game's server has none)")
    return AIBirds2014(), "the aibirds dialect (the 2014 Chrome game)"
