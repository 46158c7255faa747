"""``cornershot vision IMG… [--json] [--out DIR] [--grid E] [--representation DIR]``.

Runs vision on screenshots: one line per image (``--json``: one JSON object per image), an
annotated ``<stem>.overlay.png`` per image into ``--out DIR`` (``--overlay DIR`` is its
deprecated spelling) and the BTC zone representation ``<stem>.rep.png`` into
``--representation DIR``. A missing input file or an output folder that cannot be written is
bad input (one line, exit 2, before any work); an image that cannot be decoded, is larger than
:data:`MAX_PIXELS` or shows no sling is that image's error (its line says why) and makes the
exit status 1.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from game.cli_support import add_alias, input_file, number_type, output_dir

#: The largest image decoded (pixels): 16× a 4K screenshot's need, and a 30000×30000 PNG of
#: 2.7 MB (5 GB decoded) is refused from its header (issue 14, item 13).
MAX_PIXELS = 4096 * 4096
edge_px = number_type(int, lo=1, hi=64, what="an edge length in px")


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "vision", help="analyse screenshots: sling, pigs, birds, blocks",
        description="Run the vision pipeline on screenshots; one line per image (--json: "
        "one JSON object). Exit 1 when an image could not be analysed or shows no sling.")
    p.add_argument("images", nargs="+", metavar="IMG", help="PNG screenshots")
    p.add_argument("--json", action="store_true", help="one JSON object per image")
    p.add_argument("--out", metavar="DIR", help="write annotated <stem>.overlay.png into DIR")
    add_alias(p, "--overlay", "--out")
    p.add_argument("--grid", type=edge_px, metavar="E", default=None,
                   help="with --out: draw the planner's zone grid of edge E px")
    p.add_argument("--representation", metavar="DIR",
                   help="write the BTC zone representation <stem>.rep.png into DIR")
    p.set_defaults(func=run)


def _too_large(path: str) -> str | None:
    """Why ``path`` is not decoded (more than :data:`MAX_PIXELS`), from its header alone."""
    from PIL import Image, UnidentifiedImageError

    try:
        with Image.open(path) as im:
            w, h = im.size
    except (OSError, UnidentifiedImageError, Image.DecompressionBombError):
        return None  # OpenCV says what is wrong with it
    if w * h > MAX_PIXELS:
        return f"{w}x{h} px is too large (expected at most {MAX_PIXELS} pixels)"
    return None


def run(args: argparse.Namespace) -> int:
    # imported here, not at the top: `cornershot` imports every command module to build its
    # parser, and vision (OpenCV, numpy; Pillow in _too_large) adds 157 ms measured to the
    # ~75 ms every command starts in
    from vision.image_io import read_rgb, write_rgb
    from vision.overlay_draw import draw_overlay
    from vision.pipeline import analyse

    for name in args.images:
        input_file(name, "IMG")
    overlays = output_dir(args.out, "--out") if args.out else None
    reps = output_dir(args.representation, "--representation") if args.representation else None
    status = 0
    for name in args.images:
        path = Path(name)
        error = _too_large(name)
        image, error = (None, error) if error else read_rgb(path)
        scene = analyse(image) if image is not None else None
        if image is None or scene is None:
            status = 1
            if args.json:
                print(json.dumps({"file": str(path), "error": error}))
            else:
                print(f"cornershot vision: {path}: {error}", file=sys.stderr)
            continue
        if args.json:
            print(json.dumps({"file": str(path), **scene.to_json()}))
        else:
            s = scene.sling
            sling = f"sling {s.box} ref {s.reference_point} scale {s.scale}" if s else (
                f"no sling ({scene.reason})")
            print(f"{path}: {sling}; {len(scene.pigs)} pigs, bird on sling "
                  f"{scene.bird_on_sling}, {len(scene.blocks)} blocks, {len(scene.tnt)} TNT, "
                  f"{len(scene.hills)} hills, ground y {scene.ground_y}")
        if overlays is not None:
            write_rgb(overlays / f"{path.stem}.overlay.png", draw_overlay(image, scene,
                                                                          args.grid))
        if reps is not None and scene.representation is not None:
            write_rgb(reps / f"{path.stem}.rep.png", scene.representation)
        if scene.sling is None:
            status = 1
    return status
