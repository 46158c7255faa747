"""``cornershot trajectory``: release points and tap times of the launch model for one target.

``cornershot trajectory --sling 179,262,18,73 --target 560,330 --tap-percent 60 --json`` prints
``{"reference_point": [x, y], "scale": s, "shots": [{"launch_angle_deg", "release", "dx", "dy",
"tap_ms"}, …]}`` (screen px, y down; angles degrees CCW from +x, y up), the low solution first.
Heavy imports stay inside the handler so that ``cornershot --help`` starts fast.
"""

from __future__ import annotations

import argparse
import json
import sys


def _ints(text: str, n: int, what: str) -> tuple[int, ...]:
    parts = [p.strip() for p in text.split(",")]
    try:
        values = tuple(int(round(float(p))) for p in parts)
    except ValueError:
        values = ()
    if len(values) != n:
        raise argparse.ArgumentTypeError(
            f"expected {what} as {n} comma-separated numbers, got {text!r}"
        )
    return values


def _sling(text: str) -> tuple[int, ...]:
    values = _ints(text, 4, "X,Y,W,H")
    if values[2] <= 0 or values[3] <= 0:
        raise argparse.ArgumentTypeError(f"expected a sling box with W, H > 0, got {text!r}")
    return values


def _target(text: str) -> tuple[int, ...]:
    return _ints(text, 2, "X,Y")


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``trajectory`` sub-command."""
    p = subparsers.add_parser(
        "trajectory",
        help="release points and tap times of the AIBirds launch model for a target",
        description="Solve the AIBirds launch model for a target pixel: low and high shots.",
    )
    p.add_argument("--sling", type=_sling, required=True, metavar="X,Y,W,H",
                   help="slingshot bounding box, screen px (y down)")
    p.add_argument("--target", type=_target, required=True, metavar="X,Y",
                   help="target point, screen px (y down)")
    p.add_argument("--tap-percent", type=float, default=0.0, metavar="P",
                   help="tap at P %% of the way from the sling to the target (0 = no tap)")
    p.add_argument("--scale-factor", type=float, default=None, metavar="F",
                   help="speed scale factor of the model (default 1.005)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=_run)


def trajectory_report(
    sling: tuple[int, int, int, int],
    target: tuple[int, int],
    tap_percent: float = 0.0,
    scale_factor: float | None = None,
) -> dict:
    """The ``--json`` object for a sling box and a target (screen px).

    >>> r = trajectory_report((179, 262, 18, 73), (560, 330), 60)
    >>> r["reference_point"], r["scale"], r["shots"][0]["dx"], r["shots"][0]["tap_ms"]
    ([188, 273], 91, -725, 787)
    """
    from game.launch.aibirds2014 import (
        TrajectoryModel,
        reference_point,
        release_angle,
        scene_scale,
    )

    model = TrajectoryModel() if scale_factor is None else TrajectoryModel(scale_factor)
    rx, ry = reference_point(sling)
    shots = []
    for release in model.release_points(sling, target):
        angle = release_angle(sling, release)
        shots.append({
            "launch_angle_deg": round(angle, 4),
            "release": [release[0], release[1]],
            "dx": int(release[0] - rx),
            "dy": int(release[1] - ry),
            "tap_ms": model.tap_time_ms(sling, target, angle, tap_percent),
        })
    return {"reference_point": [int(rx), int(ry)], "scale": int(scene_scale(sling)),
            "shots": shots}


def _run(args: argparse.Namespace) -> int:
    from game.launch.aibirds2014 import TrajectoryError

    try:
        report = trajectory_report(args.sling, args.target, args.tap_percent, args.scale_factor)
    except TrajectoryError as exc:
        print(f"cornershot trajectory: {exc}", file=sys.stderr)
        return 2
    if args.json:
        print(json.dumps(report))
        return 0
    rx, ry = report["reference_point"]
    print(f"reference point ({rx}, {ry}), scale {report['scale']} px per model unit")
    if not report["shots"]:
        print("target out of reach")
        return 1
    for name, shot in zip(("low", "high"), report["shots"]):
        print(f"{name:>4}: launch {shot['launch_angle_deg']:.2f} deg, release "
              f"({shot['release'][0]}, {shot['release'][1]}), dx {shot['dx']}, dy {shot['dy']}, "
              f"tap {shot['tap_ms']} ms")
    return 0
