"""Screenshot round trips over loopback: GameServer + AgentClient against a bare socket.

For 1 and 4 concurrent clients, each client asks for ``--rounds`` screenshots of W×H RGB
(840×480 = 1 209 608 bytes per reply). The baseline, measured in the same run, moves the
same bytes with a bare ``sendall`` / ``recv_into`` into a preallocated buffer; the protocol
figure includes request encoding, dispatch, the backend call, reply encoding and decoding into
a fresh numpy array. Reported: ms per screenshot (wall time / screenshots, all clients
together), MB/s (10^6 bytes) and the ratio protocol / baseline (target ≤ 2).
"""

from __future__ import annotations

import argparse
import socket
import statistics
import struct
import threading
import time
from collections.abc import Callable

import numpy as np


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--rounds", type=int, default=200, help="screenshots per client (200)")
    parser.add_argument("--clients", default="1,4", help="client counts, comma separated (1,4)")
    parser.add_argument("--repeats", type=int, default=3,
                        help="alternating repeats per figure; the median is reported (3)")
    parser.add_argument("--width", type=int, default=840)
    parser.add_argument("--height", type=int, default=480)
    parser.add_argument("--markdown", action="store_true",
                        help="print the table as Markdown (for benchmarks/RESULTS.md)")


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
    from protocol.client import AgentClient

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


def run(args: argparse.Namespace) -> int:
    from protocol.codec import encode_screenshot
    from protocol.server import GameServer
    from protocol.static import StaticBackend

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
    worst = max(r[5] for r in rows)
    print(f"target protocol/bare ≤ 2×: {'met' if worst <= 2.0 else 'NOT met'} "
          f"(worst {worst:.2f}×)")
    return 0
