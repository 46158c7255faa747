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
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING

from game.cli_support import (
    LAUNCH_MODELS,
    UsageError,
    count,
    inside,
    number_type,
    output_dir,
    output_file,
    port,
    screen_size,
    seconds_or_zero,
    show_info,
)
from game.cli_support import seed as seed_type

if TYPE_CHECKING:  # the handler imports the protocol and the simulator (start-up time)
    from protocol.backend import GameBackend

Factory = Callable[[], "GameBackend"]

round_id = number_type(int, lo=1, hi=254, what="a round number")
minutes = number_type(float, lo=0, lo_open=True, what="minutes")
perturb_share = number_type(float, lo=0, hi=0.5, what="a share")


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "serve", help="serve the AIBirds protocol (the simulator or replayed screenshots)",
        description="Serve the AIBirds agent protocol on HOST:PORT until interrupted (or until "
        "the time limit + 3 minutes). Every connection gets its own game. With --replay the "
        "shots are logged to <DIR name>.shots.jsonl in --out (default: the working "
        "directory), never into DIR.",
    )
    p.add_argument("--host", default="127.0.0.1", help="address to bind (default 127.0.0.1)")
    p.add_argument("--port", type=port, default=2004,
                   help="TCP port (default 2004; 0 = any free port)")
    src = p.add_mutually_exclusive_group()
    src.add_argument("--replay", metavar="DIR",
                     help="serve the PNG screenshots in DIR (sorted by name) as levels 1..N")
    src.add_argument("--levels", nargs="*", metavar="PATH", default=None,
                     help="Science Birds level XML files or folders, played by the simulator "
                          "(default, also with neither option: the bundled levels)")
    p.add_argument("--time-limit", type=minutes, metavar="MIN", default=None,
                   help="round time limit in minutes: then termination replies (0xFF), "
                        "clients dropped 3 minutes later (default: none)")
    p.add_argument("--round", type=round_id, default=1, metavar="N",
                   help="round number sent in the configure reply, 1-254 (default 1)")
    p.add_argument("--dialect", choices=("aibirds", "sciencebirds"), default="aibirds",
                   help="wire dialect (default aibirds)")
    p.add_argument("--size", type=screen_size, default=None, metavar="WxH",
                   help="simulator screenshot size (default 840x480; Phy-Q and SAIL-ON: 640x480)")
    p.add_argument("--launch-model", choices=LAUNCH_MODELS, default=None,
                   help="how the simulator launches birds (default: the simulator's)")
    p.add_argument("--labels", choices=("dev", "plain"), default=None,
                   help="ground-truth labels: 'dev' as Science Birds' --dev mode writes them "
                        "(pig_basic_small_1, wood_rect_fat_1, TNT…; the default in the "
                        "sciencebirds dialect) or 'plain' (Object, Platform; aibirds default)")
    p.add_argument("--perturb", type=perturb_share, default=0.0, metavar="P",
                   help="each level's physics off by up to ±P (0-0.5): launch speed, gravity, "
                        "friction, restitution, density, damage, drawn per level from --seed "
                        "and never told to the client (default 0)")
    p.add_argument("--seed", type=seed_type, default=0, metavar="N",
                   help="seed of --perturb, said in the start line (default 0)")
    p.add_argument("--max-clients", type=count, default=64, metavar="N",
                   help="connections served at once; more are closed at once (default 64)")
    p.add_argument("--idle-timeout", type=seconds_or_zero, default=900.0, metavar="S",
                   help="close a connection silent for S seconds between requests "
                        "(default 900; 0 = never)")
    p.add_argument("--out", metavar="DIR", default=None,
                   help="with --replay: the folder for the shot log <DIR name>.shots.jsonl "
                        "(default: the working directory)")
    p.add_argument("--shot-log", metavar="FILE", default=None,
                   help="with --replay: the shot log's exact path (instead of --out)")
    p.set_defaults(func=serve)


def _check(args: argparse.Namespace) -> str | None:
    """The first bad combination of options, as a message; None when all are usable (each
    value alone was checked by the parser)."""
    if args.replay is None:
        for name in ("out", "shot_log"):
            if getattr(args, name) is not None:
                return f"--{name.replace('_', '-')} applies to --replay, not to the simulator"
        return None
    if args.perturb:
        return "--perturb applies to the simulator, not to --replay"
    for name in ("size", "launch_model", "labels"):
        if getattr(args, name) is not None:
            return f"--{name.replace('_', '-')} applies to the simulator, not to --replay"
    return None


def serve(args: argparse.Namespace) -> int:
    # Imported here (and in the factories), not at the top: the protocol server and the
    # simulator (numpy, pymunk, cv2) add 214 ms measured to the ~75 ms every ``cornershot``
    # command starts in.
    from protocol.server import GameServer

    problem = _check(args)
    if problem:
        raise UsageError(problem)
    factory, what = (_replay_factory(args) if args.replay is not None
                     else _simulator_factory(args))
    try:
        server = GameServer(factory, host=args.host, port=args.port,
                            time_limit_min=args.time_limit, round_id=args.round,
                            dialect=args.dialect, max_clients=args.max_clients,
                            idle_timeout=args.idle_timeout or None)
    except ValueError as exc:
        raise UsageError(str(exc)) from None
    except OSError as exc:
        raise UsageError(f"cannot serve on {args.host}:{args.port}: {exc.strerror or exc}",
                         "expected a free port and an address of this machine") from None
    host, port = server.address
    show_info("protocol.server")  # connections come and go on stderr, also without -v
    print(f"cornershot serve: {what} on {host}:{port} ({args.dialect}); Ctrl-C stops",
          flush=True)
    try:
        server.serve_forever()
    except KeyboardInterrupt:
        pass
    finally:
        server.stop()
    return 0


def _shot_log(args: argparse.Namespace) -> Path:
    """Where ``--replay`` logs its shots: ``--shot-log``, else ``--out``/the working
    directory; never inside the replayed folder."""
    from protocol.replay import default_shot_log

    if args.shot_log is not None:
        log_path = Path(args.shot_log)
    else:
        log_path = default_shot_log(args.replay, args.out if args.out is not None else Path.cwd())
    if inside(log_path, args.replay):
        raise UsageError(f"the shot log {log_path} would be inside the replayed folder "
                         f"{args.replay}", "expected --out or --shot-log outside DIR: serve "
                         "never writes into its input")
    if args.shot_log is None and args.out is not None:
        output_dir(args.out, "--out")
    return output_file(log_path, "--shot-log" if args.shot_log else "--out")


def _replay_factory(args: argparse.Namespace) -> tuple[Factory, str]:
    from protocol.replay import ReplayBackend

    log_path = _shot_log(args)
    try:
        ReplayBackend(args.replay, log_path)  # fail now, not per connection
    except ValueError as exc:
        raise UsageError(str(exc)) from None

    def factory() -> ReplayBackend:
        return ReplayBackend(args.replay, log_path)

    return factory, f"replaying {args.replay}, shots logged to {log_path}"


def _simulator_factory(args: argparse.Namespace) -> tuple[Factory, str]:
    from simulator.backend import SimulatorBackend
    from simulator.groundtruth import Labels
    from simulator.levels import bundled_level_paths, load_levels

    paths = args.levels or bundled_level_paths()  # neither option, or --levels alone
    try:
        levels = load_levels(paths)
    except (ValueError, OSError) as exc:  # LevelError is a ValueError
        raise UsageError(f"cannot load levels: {exc}") from None
    if not levels:
        raise UsageError(f"no levels found in {' '.join(map(str, paths))}",
                         "expected Science Birds level .xml files or folders of them")
    width, height = args.size or (840, 480)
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
