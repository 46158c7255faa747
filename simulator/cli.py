"""``cornershot sim`` and ``cornershot render``: the simulator from the command line.

* ``cornershot render LEVEL.xml -o OUT.png [--truth OUT.json]`` saves the level's first
  screenshot (and its ground truth / vision truth); ``--out`` is a deprecated spelling of
  ``-o``.
* ``cornershot sim LEVEL.xml --shot ANGLE[,TAP] --out DIR`` plays one shot with the launch angle
  ANGLE (degrees CCW from +x, y up: the drag direction of the AIBirds model) and an optional tap
  TAP (ms after release), saving frames ``frame_NNNN.png`` every ``--every`` simulated seconds
  and ``outcome.json`` (launch, pigs left, score, game state, simulated seconds), plus
  ``truth.json`` for the last frame; it prints a line (``--json``: the outcome's state, pigs
  left, score and simulated seconds as one JSON object).
* ``cornershot sim LEVEL.xml --sweep LO:HI[:STEP]`` verifies a level (:mod:`simulator.sweep`):
  the launch-angle ranges that win with a red bird, and those that kill with no contact first
  (a progress bar on stderr; ``--json``: one JSON object).

Both take ``--launch-model aibirds2014|sciencebirds`` (how birds are launched; default
:data:`simulator.launch.DEFAULT_LAUNCH_MODEL`) and ``--size WxH`` (840x480, or 640x480 as the
SAIL-ON and Phy-Q builds). A level that cannot be read, a missing file or an output that
cannot be written is one line (naming file:line for a broken level) and exit status 2. The
simulator is imported inside the handlers so that ``cornershot --help`` stays fast (numpy,
pymunk, cv2, Pillow: 229 ms measured, against ~75 ms for the whole parser; the level parser
alone 10 ms).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import TYPE_CHECKING

from game.cli_support import (
    LAUNCH_MODELS,
    UsageError,
    add_alias,
    input_file,
    output_dir,
    output_file,
    progress,
    screen_size,
    seconds_or_zero,
)

if TYPE_CHECKING:  # the handlers import the simulator themselves (start-up time)
    import numpy as np

    from simulator.levels import Level


def _shot_spec(text: str) -> tuple[float, int]:
    parts = text.split(",")
    try:
        angle = float(parts[0])
        tap = int(parts[1]) if len(parts) > 1 and parts[1].strip() else 0
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"got {text!r} (expected ANGLE[,TAP] in degrees and ms, e.g. 38.5 or 40,900)"
        ) from None
    if len(parts) > 2 or tap < 0 or not -90.0 < angle < 90.0:
        raise argparse.ArgumentTypeError(
            f"got {text!r} (expected ANGLE in (-90, 90) degrees and TAP >= 0 ms)")
    return angle, tap


def _sweep_spec(text: str) -> tuple[float, float, float]:
    try:
        parts = [float(p) for p in text.split(":")]
    except ValueError:
        parts = []
    if len(parts) not in (2, 3) or parts[1] < parts[0] or (len(parts) == 3 and parts[2] <= 0):
        raise argparse.ArgumentTypeError(
            f"got {text!r} (expected LO:HI[:STEP] degrees with LO <= HI, e.g. -40:85:0.1)")
    return parts[0], parts[1], parts[2] if len(parts) == 3 else 0.1


def _common(p: argparse.ArgumentParser) -> None:
    p.add_argument("--size", type=screen_size, default="840x480", metavar="WxH",
                   help="screenshot size (default 840x480; Phy-Q/SAIL-ON: 640x480)")
    p.add_argument("--launch-model", choices=LAUNCH_MODELS, default=None,
                   help="how birds are launched (default: the simulator's own, "
                   "simulator.launch.DEFAULT_LAUNCH_MODEL)")


def register(subparsers: argparse._SubParsersAction) -> None:
    render = subparsers.add_parser(
        "render", help="save a simulated screenshot of a level",
        description="Load a Science Birds level, let it settle and save its first screenshot "
        "(and with --truth its ground truth).")
    render.add_argument("level", type=Path, metavar="LEVEL.xml", help="Science Birds level XML")
    render.add_argument("-o", "--output", type=Path, default=None, metavar="FILE",
                        help="the PNG to write (needed)")
    add_alias(render, "--out", "--output", type=Path)
    render.add_argument("--truth", type=Path, default=None, metavar="FILE",
                        help="also write the truth JSON (sling box, pigs, birds, GeoJSON)")
    _common(render)
    render.set_defaults(func=_render)

    sim = subparsers.add_parser(
        "sim", help="play one shot in the simulator and save frames, or sweep launch angles",
        description="--shot: one shot, frames and outcome.json saved into --out DIR. "
        "--sweep: every angle of a range, the winning and direct-kill ranges printed (a "
        "progress bar on stderr).")
    sim.add_argument("level", type=Path, metavar="LEVEL.xml", help="Science Birds level XML")
    what = sim.add_mutually_exclusive_group(required=True)
    what.add_argument("--shot", type=_shot_spec, metavar="ANGLE[,TAP]",
                      help="launch angle in degrees (drag direction) and optional tap in ms")
    what.add_argument("--sweep", type=_sweep_spec, metavar="LO:HI[:STEP]",
                      help="shoot every angle LO…HI (degrees, step 0.1) with a red bird from a "
                           "fresh level; print the winning and the direct-kill angle ranges")
    sim.add_argument("--out", type=Path, default=None, metavar="DIR",
                     help="with --shot (needed): folder for frame_NNNN.png, outcome.json and "
                     "truth.json")
    sim.add_argument("--every", type=seconds_or_zero, default=0.1, metavar="S",
                     help="simulated seconds between saved frames (default 0.1; 0: only the "
                     "first and the last)")
    sim.add_argument("--json", action="store_true",
                     help="print the outcome (or the sweep's ranges) as one JSON line")
    _common(sim)
    sim.set_defaults(func=_sim)


def _load(path: Path) -> Level:
    from simulator.levels import LevelError, load_level

    input_file(path, "LEVEL.xml")
    try:
        return load_level(path)
    except LevelError as exc:
        raise UsageError(str(exc)) from None


def _render(args: argparse.Namespace) -> int:
    from PIL import Image

    from simulator.backend import SimulatorBackend
    from simulator.groundtruth import screenshot_truth

    if args.output is None:
        raise UsageError("-o FILE is needed", "expected the PNG to write")
    level = _load(args.level)
    out = output_file(args.output, "-o")
    truth_path = output_file(args.truth, "--truth") if args.truth is not None else None
    width, height = args.size
    backend = SimulatorBackend([level], width=width, height=height,
                               launch_model=args.launch_model)
    image = backend.screenshot()
    Image.fromarray(image).save(out)
    if truth_path is not None:
        truth = screenshot_truth(backend.view(), image_name=out.name, level=str(args.level))
        truth_path.write_text(json.dumps(truth, indent=1) + "\n")
    print(f"{out}: {image.shape[1]}×{image.shape[0]}, sling {backend.sling_box()}")
    return 0


def _sim(args: argparse.Namespace) -> int:
    level = _load(args.level)
    if args.sweep is not None:
        return _sweep(args, level)
    if args.out is None:
        raise UsageError("--shot needs --out DIR", "expected a folder for the frames")
    out = output_dir(args.out, "--out")
    from PIL import Image

    from simulator.backend import SimulatorBackend
    from simulator.groundtruth import screenshot_truth

    angle, tap = args.shot
    width, height = args.size
    backend = SimulatorBackend([level], width=width, height=height,
                               launch_model=args.launch_model)
    frames: list[Path] = []

    def save(image: np.ndarray) -> None:
        path = out / f"frame_{len(frames):04d}.png"
        Image.fromarray(image).save(path)
        frames.append(path)

    save(backend.screenshot())
    outcome = backend.play_angle(angle, tap, frame_every_s=args.every or None, on_frame=save)
    save(backend.screenshot())
    truth = screenshot_truth(backend.view(), image_name=frames[-1].name, level=str(args.level))
    (out / "truth.json").write_text(json.dumps(truth, indent=1) + "\n")
    outcome["frames"] = len(frames)
    outcome["level"] = str(args.level)
    (out / "outcome.json").write_text(json.dumps(outcome, indent=1) + "\n")
    short = {k: outcome[k] for k in ("state", "pigs_left", "score", "sim_seconds")}
    if args.json:
        print(json.dumps(short))
    else:
        print(f"{args.level}: {short['state']}, {short['pigs_left']} pig(s) left, score "
              f"{short['score']}, {short['sim_seconds']} simulated s; {len(frames)} frames "
              f"and outcome.json in {out}")
    return 0


def _sweep(args: argparse.Namespace, level: Level) -> int:
    from simulator.launch import resolve_model
    from simulator.sweep import sweep

    lo, hi, step = args.sweep
    width, height = args.size
    model = resolve_model(args.launch_model)
    n = int(round((hi - lo) / step)) + 1
    with progress(n, desc="sweep", unit="shot") as bar:
        found = sweep(level, lo, hi, step, model=model, width=width, height=height,
                      on_shot=lambda r: bar.update(1))
    if args.json:
        print(json.dumps({"level": str(args.level), "launch_model": model.name,
                          "won": found["won"], "direct": found["direct"],
                          "shots": found["shots"]}))
        return 0

    def ranges(rs: list[tuple[float, float]]) -> str:
        return ", ".join(f"{a:g}" if a == b else f"{a:g}…{b:g}" for a, b in rs) or "none"

    print(f"{args.level} ({model.name}, {found['shots']} shots {lo:g}…{hi:g} step {step:g}): "
          f"won at {ranges(found['won'])}; direct kills at {ranges(found['direct'])}")
    return 0
