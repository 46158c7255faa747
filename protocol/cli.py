"""``cornershot serve``: an AIBirds protocol server over recorded screenshots or the simulator.

::

    cornershot serve [--host 127.0.0.1] [--port 2004] [--replay DIR | --levels [PATH...]]
                     [--time-limit MIN] [--round N] [--dialect aibirds|sciencebirds]
                     [--shot-log FILE]
"""

from __future__ import annotations

import argparse
import sys


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "serve", help="serve the AIBirds protocol (replayed screenshots or the simulator)",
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
                          "(default, also with neither option: the bundled fixtures/levels)")
    p.add_argument("--time-limit", type=float, metavar="MIN", default=None,
                   help="round time limit in minutes: then termination replies (0xFF), "
                        "clients dropped 3 minutes later")
    p.add_argument("--round", type=int, default=1, metavar="N",
                   help="round number sent in the configure reply (default 1)")
    p.add_argument("--dialect", choices=("aibirds", "sciencebirds"), default="aibirds",
                   help="wire dialect (default aibirds)")
    p.add_argument("--shot-log", metavar="FILE", default=None,
                   help="with --replay: where shots are logged as JSON lines "
                        "(default DIR.shots.jsonl beside DIR)")
    p.set_defaults(func=serve)


def _fail(message: str) -> int:
    print(f"cornershot serve: {message}", file=sys.stderr)
    return 2


def serve(args: argparse.Namespace) -> int:
    import importlib
    import logging

    from protocol.server import GameServer

    if args.replay is not None:
        from protocol.replay import ReplayBackend

        try:
            ReplayBackend(args.replay, args.shot_log)  # fail now, not per connection
        except ValueError as exc:
            return _fail(str(exc))

        def factory():  # noqa: ANN202 - a GameBackend
            return ReplayBackend(args.replay, args.shot_log)

        what = f"replaying {args.replay}"
    else:
        try:  # the simulator is another area's; name both modules the contract promises
            load_levels = importlib.import_module("simulator.levels").load_levels
            SimulatorBackend = importlib.import_module("simulator.backend").SimulatorBackend
        except (ImportError, AttributeError) as exc:
            return _fail(
                f"--levels needs the simulator (simulator.levels.load_levels and "
                f"simulator.backend.SimulatorBackend), which cannot be imported: {exc}"
            )
        paths = args.levels
        if not paths:  # neither option, or --levels with no paths: the bundled levels
            paths = importlib.import_module("simulator.levels").bundled_level_paths()
        try:
            levels = load_levels(paths)
        except (ValueError, OSError) as exc:  # LevelError is a ValueError
            return _fail(f"cannot load levels: {exc}")
        if not levels:
            return _fail(f"no levels found in {' '.join(map(str, paths))}")

        def factory():  # noqa: ANN202
            return SimulatorBackend(levels)

        what = f"simulating {len(levels)} level(s)"
        if not args.levels:
            what += " (the bundled levels)"
    try:
        server = GameServer(factory, host=args.host, port=args.port,
                            time_limit_min=args.time_limit, round_id=args.round,
                            dialect=args.dialect)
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
