"""``cornershot vision IMG… [--json] [--overlay DIR] [--grid E]``: run vision on screenshots."""

from __future__ import annotations

import argparse


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser("vision", help="analyse screenshots: sling, pigs, birds, blocks")
    p.add_argument("images", nargs="+", metavar="IMG", help="PNG screenshots")
    p.add_argument("--json", action="store_true", help="one JSON line per image")
    p.add_argument("--overlay", metavar="DIR", help="write annotated PNGs into DIR")
    p.add_argument("--grid", type=int, metavar="E", default=None,
                   help="with --overlay: draw the planner's zone grid of edge E px")
    p.add_argument("--representation", metavar="DIR",
                   help="write the BTC zone representation PNGs into DIR")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    # imported here, not at the top: `cornershot` imports every command module to build its
    # parser, and OpenCV would slow every command's start
    import json
    import sys
    from pathlib import Path

    from vision.image_io import read_rgb, write_rgb
    from vision.overlay_draw import draw_overlay
    from vision.pipeline import analyse

    status = 0
    for name in args.images:
        path = Path(name)
        image, error = read_rgb(path)
        scene = analyse(image) if image is not None else None
        if image is None or scene is None:
            status = 1
            if args.json:
                print(json.dumps({"file": str(path), "error": error}))
            else:
                print(f"{path}: {error}", file=sys.stderr)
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
        if args.overlay:
            out = Path(args.overlay)
            out.mkdir(parents=True, exist_ok=True)
            write_rgb(out / f"{path.stem}.overlay.png", draw_overlay(image, scene, args.grid))
        if args.representation and scene.representation is not None:
            out = Path(args.representation)
            out.mkdir(parents=True, exist_ok=True)
            write_rgb(out / f"{path.stem}.rep.png", scene.representation)
        if scene.sling is None:
            status = 1
    return status
