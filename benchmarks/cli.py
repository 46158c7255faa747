"""``cornershot bench NAME``: one benchmark module per name, each in ``benchmarks/NAME.py``.

A benchmark module defines ``add_arguments(parser)`` and ``run(args) -> int``. Figures are
reported as ratios against a baseline measured in the same process, because the machines are
shared and noisy.
"""

from __future__ import annotations

import argparse
import importlib

#: bench name -> module implementing it
BENCHMARKS: dict[str, str] = {
    "protocol": "benchmarks.protocol",
    "btc": "benchmarks.btc",
    "vision": "benchmarks.vision",
    "sim": "benchmarks.sim",
    "agent": "benchmarks.agent", "fidelity": "benchmarks.fidelity", "launch": "benchmarks.launch",
    "records": "benchmarks.records",
    "reconstruct": "benchmarks.reconstruct",
}


def register(subparsers: argparse._SubParsersAction) -> None:
    bench = subparsers.add_parser(
        "bench", help="run a benchmark (protocol, btc, vision, sim, agent)"
    )
    inner = bench.add_subparsers(dest="benchmark", metavar="NAME", required=True)
    for name, module_name in BENCHMARKS.items():
        try:
            module = importlib.import_module(module_name)
        except ModuleNotFoundError as exc:
            if exc.name == module_name:
                continue
            raise
        parser = inner.add_parser(name, help=(module.__doc__ or name).strip().splitlines()[0])
        module.add_arguments(parser)
        parser.set_defaults(func=module.run)
