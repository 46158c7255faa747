"""``cornershot sim`` and ``cornershot render``: the simulator from the command line.

* ``cornershot render LEVEL.xml -o OUT.png [--truth OUT.json]`` saves the level's first
  screenshot (and its ground truth / vision truth).
* ``cornershot sim LEVEL.xml --shot ANGLE[,TAP] --out DIR`` plays one shot with the launch angle
  ANGLE (degrees CCW from +x, y up: the drag direction of the AIBirds model) and an optional tap
  TAP (ms after release), saving frames ``frame_NNNN.png`` every ``--every`` simulated seconds
  and ``outcome.json`` (launch, pigs left, score, game state, simulated seconds), plus
  ``truth.json`` for the last frame.
* ``cornershot sim LEVEL.xml --sweep LO:HI[:STEP]`` verifies a level (:mod:`simulator.sweep`):
  the launch-angle ranges that win with a red bird, and those that kill with no contact first.

Both take ``--launch-model aibirds2014|sciencebirds`` (how birds are launched; default
:data:`simulator.launch.DEFAULT_LAUNCH_MODEL`) and ``--size WxH`` (840x480, or 640x480 as the
SAIL-ON and Phy-Q builds). A level that cannot be read is one line naming file:line and exit
status 2. Heavy modules are imported inside the handlers so that ``cornershot --help`` stays
fast.
"""

from __future__ import annotations

import argparse
import json
import logging
from pathlib import Path

log = logging.getLogger(__name__)


def _shot_spec(text: str) -> tuple[float, int]:
    parts = text.split(",")
    try:
        angle = float(parts[0])
        tap = int(parts[1]) if len(parts) > 1 and parts[1].strip() else 0
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected ANGLE[,TAP] (degrees, ms), e.g. 38.5 or 40,900; got {text!r}") from None
    if len(parts) > 2 or tap < 0 or not -90.0 < angle < 90.0:
        raise argparse.ArgumentTypeError(
            f"expected ANGLE in (-90, 90) degrees and TAP >= 0 ms, got {text!r}")
    return angle, tap


def _sweep_spec(text: str) -> tuple[float, float, float]:
    try:
        parts = [float(p) for p in text.split(":")]
    except ValueError:
        parts = []
    if len(parts) not in (2, 3) or parts[1] < parts[0] or (len(parts) == 3 and parts[2] <= 0):
        raise argparse.ArgumentTypeError(f"expected LO:HI[:STEP] degrees, e.g. -40:85:0.1; "
                                         f"got {text!r}")
    return parts[0], parts[1], parts[2] if len(parts) == 3 else 0.1


def _size_spec(text: str) -> tuple[int, int]:
    parts = text.lower().split("x")
    try:
        w, h = (int(p) for p in parts)
    except ValueError:
        w = h = 0
    if len(parts) != 2 or not (16 <= w <= 8192 and 16 <= h <= 8192):
        raise argparse.ArgumentTypeError(
            f"expected WxH with 16 <= W, H <= 8192 px, e.g. 840x480 or 640x480; got {text!r}")
    return w, h


def _common(p: argparse.ArgumentParser) -> None:
    p.add_argument("--size", type=_size_spec, default=(840, 480), metavar="WxH",
                   help="screenshot size (default 840x480; Phy-Q/SAIL-ON: 640x480)")
    p.add_argument("--launch-model", choices=("aibirds2014", "sciencebirds"), default=None,
                   help="how birds are launched (default: the simulator's, aibirds2014)")


def register(subparsers: argparse._SubParsersAction) -> None:
    render = subparsers.add_parser("render", help="save a simulated screenshot of a level")
    render.add_argument("level", type=Path, help="Science Birds level XML")
    render.add_argument("-o", "--out", type=Path, required=True, help="output PNG")
    render.add_argument("--truth", type=Path, default=None,
                        help="also write the truth JSON (sling box, pigs, birds, GeoJSON)")
    _common(render)
    render.set_defaults(func=_render)

    sim = subparsers.add_parser("sim", help="play one shot in the simulator and save frames")
    sim.add_argument("level", type=Path, help="Science Birds level XML")
    what = sim.add_mutually_exclusive_group(required=True)
    what.add_argument("--shot", type=_shot_spec, metavar="ANGLE[,TAP]",
                      help="launch angle in degrees (drag direction) and optional tap in ms")
    what.add_argument("--sweep", type=_sweep_spec, metavar="LO:HI[:STEP]",
                      help="shoot every angle LO…HI (degrees, step 0.1) with a red bird from a "
                           "fresh level; print the winning and the direct-kill angle ranges")
    sim.add_argument("--out", type=Path, default=None, help="output folder (with --shot)")
    sim.add_argument("--every", type=float, default=0.1,
                     help="simulated seconds between saved frames (0: only the last)")
    _common(sim)
    sim.set_defaults(func=_sim)


def _load(path: Path):
    from simulator.levels import LevelError, load_level

    try:
        return load_level(path)
    except LevelError as exc:
        log.error("%s", exc)
        return None


def _render(args: argparse.Namespace) -> int:
    from PIL import Image

    from simulator.backend import SimulatorBackend
    from simulator.groundtruth import screenshot_truth

    level = _load(args.level)
    if level is None:
        return 2
    width, height = args.size
    backend = SimulatorBackend([level], width=width, height=height,
                               launch_model=args.launch_model)
    image = backend.screenshot()
    args.out.parent.mkdir(parents=True, exist_ok=True)
    Image.fromarray(image).save(args.out)
    if args.truth is not None:
        truth = screenshot_truth(backend.view(), image_name=args.out.name, level=str(args.level))
        args.truth.write_text(json.dumps(truth, indent=1) + "\n")
    print(f"{args.out}: {image.shape[1]}×{image.shape[0]}, sling {backend.sling_box()}")
    return 0


def _sim(args: argparse.Namespace) -> int:
    from PIL import Image

    from simulator.backend import SimulatorBackend

    level = _load(args.level)
    if level is None:
        return 2
    width, height = args.size
    if args.sweep is not None:
        from simulator.launch import resolve_model
        from simulator.sweep import sweep

        lo, hi, step = args.sweep
        model = resolve_model(args.launch_model)
        found = sweep(level, lo, hi, step, model=model, width=width, height=height)
        print(json.dumps({"level": str(args.level), "launch_model": model.name,
                          "won": found["won"], "direct": found["direct"],
                          "shots": found["shots"]}))
        return 0
    if args.out is None:
        log.error("--shot needs --out DIR")
        return 2
    angle, tap = args.shot
    backend = SimulatorBackend([level], width=width, height=height,
                               launch_model=args.launch_model)
    args.out.mkdir(parents=True, exist_ok=True)
    frames: list[Path] = []

    def save(image) -> None:
        path = args.out / f"frame_{len(frames):04d}.png"
        Image.fromarray(image).save(path)
        frames.append(path)

    save(backend.screenshot())
    outcome = backend.play_angle(angle, tap, frame_every_s=args.every or None, on_frame=save)
    save(backend.screenshot())
    from simulator.groundtruth import screenshot_truth

    truth = screenshot_truth(backend.view(), image_name=frames[-1].name, level=str(args.level))
    (args.out / "truth.json").write_text(json.dumps(truth, indent=1) + "\n")
    outcome["frames"] = len(frames)
    outcome["level"] = str(args.level)
    (args.out / "outcome.json").write_text(json.dumps(outcome, indent=1) + "\n")
    print(json.dumps({k: outcome[k] for k in ("state", "pigs_left", "score", "sim_seconds")}))
    return 0
