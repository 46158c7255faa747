"""``cornershot serve``: an AIBirds protocol server over the simulator or recorded screenshots.

::

    cornershot serve [--host 127.0.0.1] [--port 2004] [--replay DIR | --levels [PATH...]]
                     [--time-limit MIN] [--round N] [--dialect aibirds|sciencebirds]
                     [--size WxH] [--launch-model NAME] [--labels dev|plain]
                     [--max-clients N] [--idle-timeout S] [--shot-log FILE]

Bad input (a port out of range, a size that is not ``WxH``, a level file that cannot be read,
a port in use) is one line on stderr and exit status 2.

The command lives in the simulator layer because it joins the two: the protocol's
:class:`protocol.server.GameServer` serving :class:`simulator.backend.SimulatorBackend` games
(``protocol/`` itself imports nothing above it).
"""

from __future__ import annotations

import argparse
import logging
import sys
from collections.abc import Callable

from game.launch import MODEL_NAMES
from protocol.backend import GameBackend

Factory = Callable[[], GameBackend]

#: Screenshot sides the simulator serves (the games use 840×480 and 640×480).
MIN_SIDE, MAX_SIDE = 16, 4096


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "serve", help="serve the AIBirds protocol (the simulator or replayed screenshots)",
        description="Serve the AIBirds agent protocol on HOST:PORT until interrupted (or until "
        "the time limit + 3 minutes). Every connection gets its own game.",
    )
    p.add_argument("--host", default="127.0.0.1", help="address to bind (default 127.0.0.1)")
    p.add_argument("--port", type=int, default=2004, help="TCP port (default 2004; 0 = any)")
    src = p.add_mutually_exclusive_group()
    src.add_argument("--replay", metavar="DIR",
                     help="serve the PNG screenshots in DIR (sorted by name) as levels 1..N")
    src.add_argument("--levels", nargs="*", metavar="PATH", default=None,
                     help="Science Birds level XML files or folders, played by the simulator "
                          "(default, also with neither option: the bundled levels)")
    p.add_argument("--time-limit", type=float, metavar="MIN", default=None,
                   help="round time limit in minutes: then termination replies (0xFF), "
                        "clients dropped 3 minutes later")
    p.add_argument("--round", type=int, default=1, metavar="N",
                   help="round number sent in the configure reply (default 1)")
    p.add_argument("--dialect", choices=("aibirds", "sciencebirds"), default="aibirds",
                   help="wire dialect (default aibirds)")
    p.add_argument("--size", default=None, metavar="WxH",
                   help="simulator screenshot size (default 840x480; Phy-Q and SAIL-ON: 640x480)")
    p.add_argument("--launch-model", choices=MODEL_NAMES, default=None,
                   help="how the simulator launches birds (default: the simulator's)")
    p.add_argument("--labels", choices=("dev", "plain"), default=None,
                   help="ground-truth labels: 'dev' as Science Birds' --dev mode writes them "
                        "(pig_basic_small_1, wood_rect_fat_1, TNT…; the default in the "
                        "sciencebirds dialect) or 'plain' (Object, Platform; aibirds default)")
    p.add_argument("--perturb", type=float, default=0.0, metavar="P",
                   help="each level's physics off by up to ±P (0-0.5): launch speed, gravity, "
                        "friction, restitution, density, damage, drawn per level from --seed "
                        "and never told to the client (default 0)")
    p.add_argument("--seed", type=int, default=0, metavar="S", help="seed of --perturb")
    p.add_argument("--max-clients", type=int, default=64, metavar="N",
                   help="connections served at once; more are closed at once (default 64)")
    p.add_argument("--idle-timeout", type=float, default=900.0, metavar="S",
                   help="close a connection silent for S seconds between requests "
                        "(default 900; 0 = never)")
    p.add_argument("--shot-log", metavar="FILE", default=None,
                   help="with --replay: where shots are logged as JSON lines "
                        "(default DIR.shots.jsonl beside DIR)")
    p.set_defaults(func=serve)


def _fail(message: str) -> int:
    print(f"cornershot serve: {message}", file=sys.stderr)
    return 2


def parse_size(text: str) -> tuple[int, int]:
    """``"640x480"`` → ``(640, 480)``; ``ValueError`` saying what was expected.

    >>> parse_size("640x480"), parse_size("840×480")
    ((640, 480), (840, 480))
    """
    parts = text.lower().replace("×", "x").split("x")
    try:
        w, h = (int(v) for v in parts)
    except ValueError:
        raise ValueError(f"--size: expected WxH such as 640x480, got {text!r}") from None
    if not (MIN_SIDE <= w <= MAX_SIDE and MIN_SIDE <= h <= MAX_SIDE):
        raise ValueError(f"--size: expected sides {MIN_SIDE}-{MAX_SIDE} px, got {w}x{h}")
    return w, h


def _check(args: argparse.Namespace) -> str | None:
    """The first bad option, as a message; None when all are usable."""
    if not 0 <= args.port <= 65535:
        return f"--port: expected a TCP port 0-65535 (0 = any free port), got {args.port}"
    if args.max_clients < 1:
        return f"--max-clients: expected at least 1, got {args.max_clients}"
    if not args.idle_timeout >= 0:
        return f"--idle-timeout: expected seconds >= 0 (0 = never), got {args.idle_timeout}"
    if args.time_limit is not None and not args.time_limit > 0:
        return f"--time-limit: expected minutes > 0, got {args.time_limit}"
    if not 1 <= args.round <= 254:
        return f"--round: expected 1-254, got {args.round}"
    if not 0.0 <= args.perturb <= 0.5:
        return f"--perturb: expected 0-0.5, got {args.perturb}"
    if args.replay is not None:
        if args.perturb:
            return "--perturb applies to the simulator, not to --replay"
        for name in ("size", "launch_model", "labels"):
            if getattr(args, name) is not None:
                return f"--{name.replace('_', '-')} applies to the simulator, not to --replay"
    elif args.size is not None:
        try:
            parse_size(args.size)
        except ValueError as exc:
            return str(exc)
    return None


def serve(args: argparse.Namespace) -> int:
    # Imported here, not at the top: simulator.backend pulls in pymunk and cv2 (0.34 s
    # measured), which every other ``cornershot`` command would pay at start-up.
    from protocol.server import GameServer

    problem = _check(args)
    if problem:
        return _fail(problem)
    built = _replay_factory(args) if args.replay is not None else _simulator_factory(args)
    if isinstance(built, int):
        return built
    factory, what = built
    try:
        server = GameServer(factory, host=args.host, port=args.port,
                            time_limit_min=args.time_limit, round_id=args.round,
                            dialect=args.dialect, max_clients=args.max_clients,
                            idle_timeout=args.idle_timeout or None)
    except ValueError as exc:
        return _fail(str(exc))
    except OSError as exc:
        return _fail(f"cannot serve on {args.host}:{args.port}: {exc.strerror or exc}")
    host, port = server.address
    logging.getLogger("protocol.server").setLevel(
        min(logging.INFO, logging.getLogger().getEffectiveLevel())
    )
    print(f"cornershot serve: {what} on {host}:{port} ({args.dialect}); Ctrl-C stops",
          flush=True)
    try:
        server.serve_forever()
    except KeyboardInterrupt:
        pass
    finally:
        server.stop()
    return 0


def _replay_factory(args: argparse.Namespace) -> tuple[Factory, str] | int:
    from protocol.replay import ReplayBackend

    try:
        ReplayBackend(args.replay, args.shot_log)  # fail now, not per connection
    except ValueError as exc:
        return _fail(str(exc))

    def factory() -> ReplayBackend:
        return ReplayBackend(args.replay, args.shot_log)

    return factory, f"replaying {args.replay}"


def _simulator_factory(args: argparse.Namespace) -> tuple[Factory, str] | int:
    from simulator.backend import SimulatorBackend
    from simulator.groundtruth import Labels
    from simulator.levels import bundled_level_paths, load_levels

    paths = args.levels or bundled_level_paths()  # neither option, or --levels alone
    try:
        levels = load_levels(paths)
    except (ValueError, OSError) as exc:  # LevelError is a ValueError
        return _fail(f"cannot load levels: {exc}")
    if not levels:
        return _fail(f"no levels found in {' '.join(map(str, paths))}")
    width, height = parse_size(args.size) if args.size else (840, 480)
    labels: Labels = "dev" if args.dialect == "sciencebirds" else "plain"
    if args.labels is not None:
        labels = "dev" if args.labels == "dev" else "plain"

    def factory() -> SimulatorBackend:
        return SimulatorBackend(levels, width=width, height=height,
                                launch_model=args.launch_model, labels=labels,
                                perturb=args.perturb, seed=args.seed)

    what = f"simulating {len(levels)} level(s) at {width}x{height}, {labels} labels"
    if args.perturb:
        what += f", physics perturbed by up to ±{args.perturb:g} (seed {args.seed})"
    if not args.levels:
        what += " (the bundled levels)"
    return factory, what
