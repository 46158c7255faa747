"""``cornershot trajectory``: release points and tap times of a launch model for one target.

``cornershot trajectory --sling 179,262,18,73 --target 560,330 --tap-percent 60 --json``
prints ``{"model": "aibirds2014", "reference_point": [x, y], "scale": s, "shots": [{"label":
"low"|"high", "launch_angle_deg", "release", "dx", "dy", "tap_ms"}, …]}`` (screen px, y down;
angles degrees CCW from +x, y up), the low solution first. ``--model sciencebirds`` uses the
Science Birds model (its reference point is the bird's rest point, not rounded; ``--ppu`` fixes
its px per world unit). Bad input (a malformed box, a tap percentage outside 0–100) is one line
on stderr and exit status 2; a target out of reach (no shot) exit status 1. The launch models
are imported inside the functions so that ``cornershot --help`` starts fast (they load numpy:
95 ms measured, against ~75 ms for the whole parser).
"""

from __future__ import annotations

import argparse
import json
import sys

from game.cli_support import LAUNCH_MODELS, UsageError, number_type

positive = number_type(float, lo=0, lo_open=True, what="a number")


def _ints(text: str, n: int, what: str) -> tuple[int, ...]:
    parts = [p.strip() for p in text.split(",")]
    try:
        values = tuple(int(round(float(p))) for p in parts)
    except (ValueError, OverflowError):
        values = ()
    if len(values) != n:
        raise argparse.ArgumentTypeError(
            f"got {text!r} (expected {what} as {n} comma-separated numbers)"
        )
    return values


def _sling(text: str) -> tuple[int, ...]:
    values = _ints(text, 4, "X,Y,W,H")
    if values[2] <= 0 or values[3] <= 0:
        raise argparse.ArgumentTypeError(f"got {text!r} (expected a sling box with W, H > 0)")
    return values


def _target(text: str) -> tuple[int, ...]:
    return _ints(text, 2, "X,Y")


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``trajectory`` sub-command."""
    p = subparsers.add_parser(
        "trajectory",
        help="release points and tap times of a launch model for a target",
        description="Solve a game's launch model for a target pixel: low and high shots "
        "(exit 1 when the target is out of reach).",
    )
    p.add_argument("--sling", type=_sling, required=True, metavar="X,Y,W,H",
                   help="slingshot bounding box, screen px (y down)")
    p.add_argument("--target", type=_target, required=True, metavar="X,Y",
                   help="target point, screen px (y down)")
    p.add_argument("--model", choices=LAUNCH_MODELS, default="aibirds2014",
                   help="launch model: the 2014 Chrome game (default) or Science Birds")
    p.add_argument("--tap-percent", type=float, default=0.0, metavar="P",
                   help="tap at P %% of the way from the sling to the target (0-100, 0 = no "
                   "tap; default 0)")
    p.add_argument("--scale-factor", type=positive, default=None, metavar="F",
                   help="aibirds2014: speed scale factor (default 1.005)")
    p.add_argument("--ppu", type=positive, default=None, metavar="PX",
                   help="sciencebirds: px per world unit (default: from the sling box)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=_run)


def trajectory_report(
    sling: tuple[int, int, int, int],
    target: tuple[int, int],
    tap_percent: float = 0.0,
    scale_factor: float | None = None,
    model_name: str = "aibirds2014",
    ppu: float | None = None,
) -> dict:
    """The ``--json`` object for a sling box and a target (screen px).

    >>> r = trajectory_report((179, 262, 18, 73), (560, 330), 60)
    >>> r["reference_point"], r["scale"], r["shots"][0]["dx"], r["shots"][0]["tap_ms"]
    ([188, 273], 91, -725, 787)
    >>> r["shots"][0]["label"]
    'low'
    """
    from game.launch import get_model
    from game.launch.base import check_percent

    check_percent(tap_percent)
    params: dict = {}
    if model_name == "aibirds2014" and scale_factor is not None:
        params["scale_factor"] = scale_factor
    if model_name == "sciencebirds" and ppu is not None:
        params["px_per_unit"] = ppu
    model = get_model(model_name, **params)
    rx, ry = model.reference_point(sling)
    shots = []
    for aim in model.aim(sling, target):
        shots.append({
            "label": aim.label,
            "launch_angle_deg": round(aim.launch_angle_deg, 4),
            "release": [aim.release[0], aim.release[1]],
            "dx": int(round(aim.release[0] - rx)),
            "dy": int(round(aim.release[1] - ry)),
            "tap_ms": model.tap_ms(sling, aim.release, target, tap_percent),
        })
    ref = [int(rx), int(ry)] if model_name == "aibirds2014" else [round(rx, 2), round(ry, 2)]
    return {"model": model_name, "reference_point": ref, "scale": int(sling[2] + sling[3]),
            "shots": shots}


def _run(args: argparse.Namespace) -> int:
    from game.launch.base import LaunchError

    try:
        report = trajectory_report(args.sling, args.target, args.tap_percent, args.scale_factor,
                                   args.model, args.ppu)
    except LaunchError as exc:
        raise UsageError(str(exc)) from None
    if args.json:
        print(json.dumps(report))
        return 0 if report["shots"] else 1
    rx, ry = report["reference_point"]
    print(f"{report['model']}: reference point ({rx}, {ry}), scale {report['scale']} px")
    if not report["shots"]:
        print("target out of reach", file=sys.stderr)
        return 1
    for shot in report["shots"]:
        print(f"{shot['label']:>4}: launch {shot['launch_angle_deg']:.2f} deg, release "
              f"({shot['release'][0]}, {shot['release'][1]}), dx {shot['dx']}, dy {shot['dy']}, "
              f"tap {shot['tap_ms']} ms")
    return 0
