"""``cornershot`` sub-commands of the planner area.

:func:`register` calls one small ``register_<command>`` function per command, so another
command (e.g. ``trajectory``) is added by writing its own ``register_…`` function below and one
line in :func:`register`. Heavy modules are imported inside the handlers (start-up stays fast).
"""

from __future__ import annotations

import argparse
import json
import sys


def _point(text: str) -> tuple[float, float]:
    try:
        x, y = (float(v) for v in text.split(","))
    except ValueError as exc:
        raise argparse.ArgumentTypeError(f"expected X,Y (image pixels), got {text!r}") from exc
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
                    "after rebounds.",
    )
    p.add_argument("representation", metavar="REPR.png", help="representation image")
    p.add_argument("--origin", type=_point, required=True, metavar="X,Y",
                   help="launch point, image px (y down)")
    p.add_argument("--target", type=_point, required=True, metavar="X,Y",
                   help="target point, image px (y down)")
    p.add_argument("--velocity", type=float, required=True, help="launch speed")
    p.add_argument("--gravity", type=float, default=9.81)
    p.add_argument("--restitution", type=float, default=0.4)
    p.add_argument("--friction", type=float, default=0.4)
    p.add_argument("--edge", type=int, default=8, help="zone edge length in px (default 8)")
    p.add_argument("--max-expansions", type=int, default=50000)
    p.add_argument("--target-type", type=int, default=9, help="type id of the target (9 pig)")
    p.add_argument("--no-refine", action="store_true",
                   help="qualitative search only (no numeric refinement)")
    p.add_argument("--speed-ref", type=float, default=None, metavar="V",
                   help="refinement: launch speed follows the AIBirds table, VELOCITY being that "
                        "of table speed V (the BTC game model uses 2.763); default: constant")
    p.add_argument("--core", type=float, default=None, metavar="DEG",
                   help="refinement: keep angles whose ±DEG neighbours hit too (default 0.2)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--overlay", metavar="OUT.png", help="draw zones, paths and intervals")
    p.set_defaults(func=_plan)


def _plan(args: argparse.Namespace) -> int:
    from planner.rebound import PlanError, SearchParams, plan_rebounds
    from planner.zones import RepresentationError, load_representation

    try:
        rep = load_representation(args.representation)
        params = SearchParams(speed_ref=args.speed_ref, core_deg=args.core)
        res = plan_rebounds(rep, args.origin, args.target, args.velocity, args.gravity,
                            args.restitution, args.friction, edge=args.edge,
                            max_expansions=args.max_expansions, target_type=args.target_type,
                            refine=not args.no_refine, params=params)
    except (RepresentationError, PlanError, ValueError) as exc:
        print(f"cornershot plan: {exc}", file=sys.stderr)
        return 2
    if args.overlay:
        from PIL import Image

        from planner.overlay_draw import draw_plan

        img = draw_plan(rep, res, args.origin, args.target, velocity=args.velocity,
                        gravity=args.gravity, restitution=args.restitution,
                        friction=args.friction)
        Image.fromarray(img).save(args.overlay)
    if args.json:
        print(json.dumps(res.to_json()))
    else:
        ivs = ", ".join(f"[{lo:.2f}, {hi:.2f}]" for lo, hi in res.intervals) or "none"
        print(f"intervals: {ivs}")
        for s in res.solutions:
            pts = " ".join(f"({x:.0f},{y:.0f})" for x, y in s.turn_points)
            print(f"  solution [{s.interval[0]:.2f}, {s.interval[1]:.2f}] after "
                  f"{s.expansions} expansions, turns {pts or '-'}")
        print(f"expansions: {res.expansions}  seconds: {res.seconds:.3f}")
    return 0
