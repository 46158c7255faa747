"""Screenshot round trips over loopback: GameServer + AgentClient against a bare socket.

For 1 and 4 concurrent clients, each client asks for ``--rounds`` screenshots of W×H RGB
(840×480 = 1 209 608 bytes per reply). The baseline, measured in the same run, moves the
same bytes with a bare ``sendall`` / ``recv_into`` into a preallocated buffer; the protocol
figure includes request encoding, dispatch, the backend call, reply encoding and decoding into
a fresh numpy array. Reported: ms per screenshot (wall time / screenshots, all clients
together), MB/s (10^6 bytes) and the ratio protocol / baseline (target ≤ 2). The in-process
``LocalClient`` is timed in the same run for comparison.

``--reliability`` instead reports how the server and client hold up (issue 14): connections
at a file-descriptor limit and beyond ``--max-clients``, the log volume of 100 KB of junk,
and how long the client takes to notice a time-up or a dead server after a reconnect.
``--before DIR`` runs the same server-side probes against the ``protocol/`` package found in
DIR (e.g. ``git archive HEAD protocol | tar -x -C DIR``), for a same-run before/after.
"""

from __future__ import annotations

import argparse
import json
import os
import socket
import statistics
import struct
import subprocess
import sys
import tempfile
import textwrap
import threading
import time
from collections.abc import Callable

import numpy as np

from protocol.client import AgentClient
from protocol.codec import encode_screenshot
from protocol.local import LocalClient
from protocol.server import GameServer
from protocol.static import StaticBackend


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--rounds", type=int, default=200, help="screenshots per client (200)")
    parser.add_argument("--clients", default="1,4", help="client counts, comma separated (1,4)")
    parser.add_argument("--repeats", type=int, default=3,
                        help="alternating repeats per figure; the median is reported (3)")
    parser.add_argument("--width", type=int, default=840, metavar="PX",
                        help="screenshot width (840)")
    parser.add_argument("--height", type=int, default=480, metavar="PX",
                        help="screenshot height (480)")
    parser.add_argument("--markdown", action="store_true",
                        help="print the table as Markdown (for benchmarks/RESULTS.md)")
    parser.add_argument("--json", action="store_true",
                        help="throughput: print the figures as one JSON object")
    parser.add_argument("--reliability", action="store_true",
                        help="report the reliability figures instead of throughput")
    parser.add_argument("--before", metavar="DIR", default=None,
                        help="with --reliability: also probe the protocol/ package in DIR")


# ----------------------------------------------------------------------------- baseline
class _BareServer:
    """Answers every byte it receives with the same prebuilt payload."""

    def __init__(self, payload: bytes) -> None:
        self.payload = payload
        self.listener = socket.create_server(("127.0.0.1", 0))
        self.port = self.listener.getsockname()[1]
        self.threads: list[threading.Thread] = []
        threading.Thread(target=self._accept, daemon=True).start()

    def _accept(self) -> None:
        while True:
            try:
                conn, _ = self.listener.accept()
            except OSError:
                return
            conn.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
            t = threading.Thread(target=self._serve, args=(conn,), daemon=True)
            t.start()
            self.threads.append(t)

    def _serve(self, conn: socket.socket) -> None:
        with conn:
            while conn.recv(1):
                conn.sendall(self.payload)

    def close(self) -> None:
        self.listener.close()


def _bare_client(port: int, n_bytes: int) -> Callable[[int], None]:
    sock = socket.create_connection(("127.0.0.1", port))
    sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
    buf = bytearray(n_bytes)
    view = memoryview(buf)

    def rounds(n: int) -> None:
        for _ in range(n):
            sock.sendall(b"\x0b")
            off = 0
            while off < n_bytes:
                k = sock.recv_into(view[off:])
                if not k:
                    raise ConnectionError("baseline server closed")
                off += k

    rounds.close = sock.close  # type: ignore[attr-defined]
    return rounds


# ----------------------------------------------------------------------------- protocol
def _protocol_client(port: int) -> Callable[[int], None]:
    client = AgentClient(port=port, timeout=30).connect()

    def rounds(n: int) -> None:
        for _ in range(n):
            client.do_screenshot()

    rounds.close = client.close  # type: ignore[attr-defined]
    return rounds


def _measure(make_client: Callable[[], Callable[[int], None]], n_clients: int,
             rounds: int) -> float:
    """Wall seconds for ``n_clients`` concurrent clients doing ``rounds`` round trips each."""
    clients = [make_client() for _ in range(n_clients)]
    for c in clients:
        c(3)  # warm up
    start = threading.Barrier(n_clients + 1)
    errors: list[BaseException] = []

    def work(c: Callable[[int], None]) -> None:
        start.wait()
        try:
            c(rounds)
        except BaseException as exc:  # reported below
            errors.append(exc)

    threads = [threading.Thread(target=work, args=(c,)) for c in clients]
    for t in threads:
        t.start()
    start.wait()
    t0 = time.perf_counter()
    for t in threads:
        t.join()
    elapsed = time.perf_counter() - t0
    for c in clients:
        c.close()  # type: ignore[attr-defined]
    if errors:
        raise errors[0]
    return elapsed


def _local_ms(image: np.ndarray, rounds: int, repeats: int) -> float:
    """ms per screenshot through ``LocalClient`` (no socket), median of ``repeats``."""
    client = LocalClient(lambda: StaticBackend(image))
    client.do_screenshot()
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        for _ in range(rounds):
            client.do_screenshot()
        times.append(time.perf_counter() - t0)
    client.close()
    return 1e3 * statistics.median(times) / rounds


def run(args: argparse.Namespace) -> int:
    if args.reliability:
        return run_reliability(args)
    w, h = args.width, args.height
    image = np.random.default_rng(0).integers(0, 256, (h, w, 3), dtype=np.uint8)
    payload = bytes(encode_screenshot(image))
    n_bytes = len(payload)
    assert n_bytes == 8 + w * h * 3
    struct.unpack("!ii", payload[:8])

    bare = _BareServer(payload)
    server = GameServer(lambda: StaticBackend(image), port=0).start()
    port = server.address[1]
    rows = []
    try:
        for n_clients in [int(x) for x in args.clients.split(",") if x.strip()]:
            base_t, proto_t = [], []
            for _ in range(args.repeats):  # alternate, so that machine noise hits both
                base_t.append(_measure(lambda: _bare_client(bare.port, n_bytes),
                                       n_clients, args.rounds))
                proto_t.append(_measure(lambda: _protocol_client(port), n_clients, args.rounds))
            shots = n_clients * args.rounds
            b, p = statistics.median(base_t), statistics.median(proto_t)
            rows.append((n_clients, 1e3 * b / shots, n_bytes * shots / b / 1e6,
                         1e3 * p / shots, n_bytes * shots / p / 1e6, p / b))
    finally:
        server.stop()
        bare.close()

    if args.json:  # the same figures as the table, and the in-process client's
        print(json.dumps({"width": w, "height": h, "bytes": n_bytes, "rounds": args.rounds,
                          "repeats": args.repeats, "local_ms": round(_local_ms(
                              image, args.rounds, args.repeats), 4),
                          "rows": [dict(zip(("clients", "bare_ms", "bare_mb_s", "protocol_ms",
                                             "protocol_mb_s", "ratio"), r)) for r in rows]}))
        return 0
    print(f"screenshot {w}×{h} = {n_bytes} bytes per reply; {args.rounds} per client, "
          f"median of {args.repeats}")
    if args.markdown:
        print("| clients | bare socket ms/shot | bare MB/s | protocol ms/shot | protocol MB/s "
              "| protocol / bare |")
        print("|---|---|---|---|---|---|")
        for r in rows:
            print(f"| {r[0]} | {r[1]:.3f} | {r[2]:.0f} | {r[3]:.3f} | {r[4]:.0f} | {r[5]:.2f}× |")
    else:
        print(f"{'clients':>7} {'bare ms':>9} {'bare MB/s':>10} {'proto ms':>9} "
              f"{'proto MB/s':>11} {'ratio':>6}")
        for r in rows:
            print(f"{r[0]:>7} {r[1]:>9.3f} {r[2]:>10.0f} {r[3]:>9.3f} {r[4]:>11.0f} "
                  f"{r[5]:>5.2f}×")
    local = _local_ms(image, args.rounds, args.repeats)
    print(f"in process (LocalClient, no socket): {local:.3f} ms per screenshot")
    worst = max(r[5] for r in rows)
    print(f"target protocol/bare ≤ 2×: {'met' if worst <= 2.0 else 'NOT met'} "
          f"(worst {worst:.2f}×)")
    return 0


# ----------------------------------------------------------------------------- reliability
SERVER_SCRIPT = textwrap.dedent("""
    import json, logging, resource, sys
    import numpy as np
    from protocol.server import GameServer
    from protocol.static import StaticBackend
    cfg = json.loads(sys.argv[1])
    logging.basicConfig(level=logging.INFO, stream=sys.stderr,
                        format="%(levelname)s %(name)s: %(message)s")
    if cfg.get("nofile"):
        resource.setrlimit(resource.RLIMIT_NOFILE, (cfg["nofile"], cfg["nofile"]))
    srv = GameServer(lambda: StaticBackend(np.zeros((8, 8, 3), np.uint8)), port=0,
                     **cfg.get("server", {}))
    print(srv.address[1], flush=True)
    srv.serve_forever()
""")

CLIENT_SCRIPT = textwrap.dedent("""
    import json, sys, time
    from protocol.client import AgentClient
    port, probe, timeout = int(sys.argv[1]), sys.argv[2], float(sys.argv[3])
    c = AgentClient(port=port, timeout=timeout).connect()
    t0 = time.monotonic()
    try:
        if probe == "configure":
            out = c.configure(1)
        elif probe == "state":
            out = c.get_game_state().name
        elif probe == "reconnect":
            c.get_game_state(); c.close(); c.connect(); t0 = time.monotonic()
            out = c.load_level(1)
        elif probe == "stray":
            c.shoot(188, 273, -725, 83, 0, 0); time.sleep(0.3)
            out = c.get_game_state().name
        elif probe == "screenshot":
            out = list(c.do_screenshot().shape)
        result = repr(out)
    except Exception as exc:
        result = type(exc).__name__
    print(json.dumps({"s": time.monotonic() - t0, "result": result}))
""")


def _env(root: str | None) -> dict[str, str]:
    """The child's environment; with ``root`` (also its working directory, so ``-c`` finds
    that ``protocol/`` before the installed one) first on the path."""
    env = dict(os.environ)
    if root is not None:
        env["PYTHONPATH"] = os.pathsep.join([root, env.get("PYTHONPATH", "")])
    return env


class _ServerProcess:
    """``GameServer`` in a child process (its own descriptor limit; its log in a file)."""

    def __init__(self, cfg: dict, root: str | None) -> None:
        self.log_path = _tmp_log()
        self.log = open(self.log_path, "w+b")  # noqa: SIM115 - closed in close()
        self.proc = subprocess.Popen([sys.executable, "-c", SERVER_SCRIPT, json.dumps(cfg)],
                                     stdout=subprocess.PIPE, stderr=self.log, text=True,
                                     env=_env(root), cwd=root)
        assert self.proc.stdout is not None
        self.port = int(self.proc.stdout.readline())

    def alive(self) -> bool:
        return self.proc.poll() is None

    def log_size(self) -> tuple[int, int]:
        """(bytes, lines) logged so far."""
        self.log.flush()
        self.log.seek(0)
        data = self.log.read()
        return len(data), data.count(b"\n")

    def close(self) -> None:
        self.proc.kill()
        self.proc.wait(10)
        self.log.close()
        os.unlink(self.log_path)


def _tmp_log() -> str:
    fd, path = tempfile.mkstemp(prefix="cornershot-bench-", suffix=".log")
    os.close(fd)
    return path


def _ask_state(port: int, n: int,
               wait_s: float) -> tuple[list[socket.socket], dict[str, float]]:
    """``n`` connections each asking getState: how many were served, closed, left hanging."""
    socks: list[socket.socket] = []
    counts: dict[str, float] = {"served": 0, "closed": 0, "hung": 0}
    for _ in range(n):
        try:
            socks.append(socket.create_connection(("127.0.0.1", port), timeout=wait_s))
        except OSError:
            counts["closed"] += 1
    for s in socks:
        s.settimeout(wait_s)
        try:
            s.sendall(b"\x0c")
            got = s.recv(1)
        except TimeoutError:
            counts["hung"] += 1
            continue
        except OSError:
            got = b""
        counts["served" if got else "closed"] += 1
    return socks, counts


def _fd_probe(root: str | None, server: dict, nofile: int, n: int) -> dict[str, object]:
    srv = _ServerProcess({"nofile": nofile, "server": server}, root)
    try:
        t0 = time.monotonic()
        socks, counts = _ask_state(srv.port, n, 5.0)
        counts["answer_s"] = round(time.monotonic() - t0, 2)
        for s in socks:
            s.close()
        time.sleep(0.5)
        alive = srv.alive()
        again = _ask_state(srv.port, 1, 5.0)[1]["served"] if alive else 0
        return {**counts, "alive": alive, "served_after": again}
    finally:
        srv.close()


def _junk_probe(root: str | None, n_bytes: int = 100_000) -> dict:
    srv = _ServerProcess({}, root)
    try:
        before = srv.log_size()
        with socket.create_connection(("127.0.0.1", srv.port), timeout=10) as s:
            done = threading.Thread(target=_send_quietly, args=(s, b"\x63" * n_bytes))
            done.start()
            answered = 0
            s.settimeout(3.0)
            try:
                while answered < n_bytes and (chunk := s.recv(65536)):
                    answered += len(chunk)
            except OSError:
                pass
            done.join(10)
        time.sleep(0.3)
        size, lines = srv.log_size()
        return {"answered": answered, "log_bytes": size - before[0],
                "log_lines": lines - before[1]}
    finally:
        srv.close()


def _send_quietly(sock: socket.socket, data: bytes) -> None:
    try:
        sock.sendall(data)
    except OSError:
        pass


def _client_probe(root: str | None, probe: str, replies: list[bytes], timeout: float) -> dict:
    """Run the client of ``root`` against a scripted fake server; ``(seconds, outcome)``."""
    listener = socket.create_server(("127.0.0.1", 0))
    port = listener.getsockname()[1]
    stop = threading.Event()

    def serve() -> None:
        for conn_replies in ([replies] if probe != "reconnect" else [[b"\x05"], []]):
            try:
                conn, _ = listener.accept()
            except OSError:  # the probe is over (the listener closed)
                return
            conn.settimeout(1.0)
            for reply in conn_replies:
                try:
                    conn.recv(64)
                except TimeoutError:
                    continue
                conn.sendall(reply)
            stop.wait(60)
            conn.close()

    threading.Thread(target=serve, daemon=True).start()
    try:
        out = subprocess.run([sys.executable, "-c", CLIENT_SCRIPT, str(port), probe,
                              str(timeout)], capture_output=True, text=True, env=_env(root),
                             cwd=root, timeout=timeout + 60)
        data = json.loads(out.stdout.strip().splitlines()[-1])
        return {"s": round(data["s"], 2), "result": data["result"]}
    finally:
        stop.set()
        listener.close()


#: (name, probe, replies the fake server gives, what a correct client does)
CLIENT_PROBES: list[tuple[str, str, list[bytes], str]] = [
    ("configure after the 2014 server's 0x02 time-up", "configure", [b"\x02"],
     "ServerTerminated"),
    ("getState 0x02 with the time-up probe answered 0x02", "state", [b"\x02", b"\x02"],
     "ServerTerminated"),
    ("loadLevel after a reconnect, never answered", "reconnect", [], "RequestTimeout"),
    ("a stray byte right after a shot's reply, then getState LOST", "stray",
     [b"\x01\x06", b"\x07"], "never 'WON'"),
    ("screenshot header 8192×8192", "screenshot", [struct.pack("!ii", 8192, 8192)],
     "ReplyMismatch"),
]


def run_reliability(args: argparse.Namespace) -> int:
    roots: list[tuple[str, str | None]] = [("now", None)]
    if args.before:
        roots.insert(0, ("before", os.path.abspath(args.before)))
    print(f"load: {os.getloadavg()[0]:.2f} (1-min average), {os.cpu_count()} cores")
    rows: list[list[str]] = []
    for label, server, nofile, n in (
            ("128 fds, cap 64 (default)", {"backlog": 256, "max_clients": 64}, 128, 300),
            ("128 fds, cap 1000 (no cap in reach)", {"backlog": 256, "max_clients": 1000},
             128, 300)):
        row = [f"{n} connections at {label}"]
        for name, root in roots:
            cfg = server if name == "now" else {"backlog": 256}
            r = _fd_probe(root, cfg, nofile, n)
            row.append(f"{r['served']} served, {r['closed']} closed or refused, {r['hung']} hung in"
                       f" {r['answer_s']} s; alive {r['alive']}; served after:"
                       f" {r['served_after']}")
        rows.append(row)
    row = ["100 KB of unknown bytes at INFO"]
    for _, root in roots:
        r = _junk_probe(root)
        row.append(f"{r['answered']} ERR bytes, {r['log_lines']} log lines,"
                   f" {r['log_bytes']} log bytes")
    rows.append(row)
    for title, probe, replies, want in CLIENT_PROBES:
        row = [f"{title} (timeout 30 s; correct: {want})"]
        for _, root in roots:
            r = _client_probe(root, probe, replies, 30.0)
            row.append(f"{r['result']} after {r['s']} s")
        rows.append(row)
    heads = [name for name, _ in roots]
    print("| probe | " + " | ".join(heads) + " |")
    print("|---|" + "---|" * len(heads))
    for row in rows:
        print("| " + " | ".join(row) + " |")
    return 0
