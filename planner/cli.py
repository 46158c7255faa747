"""``cornershot`` sub-commands of the planner area.

:func:`register` calls one small ``register_<command>`` function per command, so another
command (e.g. ``trajectory``) is added by writing its own ``register_…`` function below and one
line in :func:`register`. The defaults are the planner's own (:mod:`planner.defaults`: the
model ``cornershot bench btc`` measures), so ``plan`` and the bench give the same intervals.
"""

from __future__ import annotations

import argparse
import json
import sys

from game.cells import Cell
from game.cli_support import (
    UsageError,
    add_alias,
    count_or_zero,
    input_file,
    number_type,
    output_file,
)
from planner.defaults import CORE_DEG, MAX_EXPANSIONS, SPEED_REF

positive = number_type(float, lo=0, lo_open=True, what="a number")
share = number_type(float, lo=0, hi=1, what="a share")
edge_px = number_type(int, lo=1, hi=64, what="an edge length in px")
non_negative = number_type(float, lo=0, what="a number")


def _point(text: str) -> tuple[float, float]:
    try:
        x, y = (float(v) for v in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"got {text!r} (expected X,Y in image pixels)"
                                         ) from None
    return (x, y)


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the planner's commands to the ``cornershot`` parser."""
    register_plan(subparsers)


def register_plan(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "plan",
        help="rebound planner: launch-angle intervals that hit a target (Behind The Corner)",
        description="Find the launch-angle intervals (deg CCW from +x, y up) from ORIGIN that "
                    "hit TARGET in a representation PNG (type/normal encoding), possibly "
                    "after rebounds. The defaults are the model cornershot bench btc scores.",
    )
    p.add_argument("representation", metavar="REPR.png", help="representation image")
    p.add_argument("--origin", type=_point, required=True, metavar="X,Y",
                   help="launch point, image px (y down)")
    p.add_argument("--target", type=_point, required=True, metavar="X,Y",
                   help="target point, image px (y down)")
    p.add_argument("--velocity", type=positive, required=True, metavar="V",
                   help="launch speed, px per time unit (with --speed-ref: the speed of that "
                        "table speed)")
    p.add_argument("--gravity", type=positive, default=9.81, metavar="G",
                   help="gravity, in the velocity's units (only velocity²/gravity matters; "
                        "default %(default)s)")
    p.add_argument("--restitution", type=share, default=0.4, metavar="E",
                   help="share of the normal speed a bounce keeps, 0-1 (default %(default)s)")
    p.add_argument("--friction", type=share, default=0.4, metavar="MU",
                   help="share of the tangential speed a bounce keeps, the Coulomb μ of a "
                        "slide, 0-1 (default %(default)s)")
    p.add_argument("--edge", type=edge_px, default=8, metavar="PX",
                   help="zone edge length in px, 1-64 (default %(default)s)")
    p.add_argument("--max-expansions", type=count_or_zero, default=MAX_EXPANSIONS, metavar="N",
                   help="work bound: states the search expands at most (default "
                        "%(default)s)")
    p.add_argument("--target-type", type=int, default=int(Cell.PIG), metavar="ID",
                   help=f"cell type id of the target ({int(Cell.PIG)} pig, {int(Cell.TNT)} TNT; "
                        "default %(default)s)")
    p.add_argument("--no-refine", action="store_true",
                   help="qualitative search only (no numeric refinement)")
    p.add_argument("--speed-ref", type=non_negative, default=SPEED_REF, metavar="V",
                   help="refinement: the launch speed follows the AIBirds table, VELOCITY being "
                        "that of table speed V; 0 = every angle at VELOCITY, the paper's model "
                        "(default %(default)s)")
    p.add_argument("--core", type=non_negative, default=CORE_DEG, metavar="DEG",
                   help="refinement: keep angles whose ±DEG neighbours hit too (default "
                        "%(default)s)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("-o", "--output", metavar="FILE",
                   help="draw zones, paths and intervals into this PNG")
    add_alias(p, "--overlay", "--output")
    p.set_defaults(func=_plan)


def _plan(args: argparse.Namespace) -> int:
    # Imported here, not at the top: planner.rebound loads numpy and OpenCV (159 ms measured,
    # against ~75 ms for the whole `cornershot` parser), which every other command would pay.
    from planner.rebound import PlanError, SearchParams, plan_rebounds
    from planner.zones import RepresentationError, load_representation

    input_file(args.representation, "REPR.png")
    overlay = output_file(args.output, "-o") if args.output else None
    try:
        rep = load_representation(args.representation)
        params = SearchParams(speed_ref=args.speed_ref or None, core_deg=args.core)
        res = plan_rebounds(rep, args.origin, args.target, args.velocity, args.gravity,
                            args.restitution, args.friction, edge=args.edge,
                            max_expansions=args.max_expansions, target_type=args.target_type,
                            refine=not args.no_refine, params=params)
    except (RepresentationError, PlanError, ValueError) as exc:
        raise UsageError(str(exc)) from None
    if args.json:
        print(json.dumps(res.to_json()))
    else:
        ivs = ", ".join(f"[{lo:.2f}, {hi:.2f}]" for lo, hi in res.intervals) or "none"
        print(f"intervals: {ivs}")
        for s in res.solutions:
            pts = " ".join(f"({x:.0f},{y:.0f})" for x, y in s.turn_points)
            print(f"  solution [{s.interval[0]:.2f}, {s.interval[1]:.2f}] after "
                  f"{s.expansions} expansions, turns {pts or '-'}")
        print(f"expansions: {res.expansions} (stopped: {res.stop})  refined angles: "
              f"{res.refine_angles}  seconds: {res.seconds:.3f}")
    if overlay is not None:
        from PIL import Image  # drawing only when asked for (see above)

        from planner.overlay_draw import draw_plan

        img = draw_plan(rep, res, args.origin, args.target, velocity=args.velocity,
                        gravity=args.gravity, restitution=args.restitution,
                        friction=args.friction, params=params)
        try:
            Image.fromarray(img).save(overlay)
        except (OSError, ValueError) as exc:
            raise UsageError(f"-o: cannot write {overlay}: {exc}",
                             "expected a writable .png file") from None
    sys.stdout.flush()
    return 0
