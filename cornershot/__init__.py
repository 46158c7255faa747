"""Cornershot's top layer: what drives the whole agent from outside.

* :mod:`cornershot.eval` — ``cornershot eval``: many (level, strategy, seed) games on every
  core or a Ray cluster, results streamed to ``results.csv``, tables and a chart per group
  (``docs/eval.md``).
* :mod:`cornershot.env` — the Gymnasium environment ``Cornershot/AngryBirds-v0`` (extra
  ``env``); :mod:`cornershot.env_policy` — Cornershot's own strategy as a policy for it.

This package may import every area; no area imports it.
"""

from __future__ import annotations

from importlib.metadata import PackageNotFoundError, version


def package_version() -> str:
    """The installed ``cornershot`` distribution's version (``0+unknown`` from a bare tree)."""
    try:
        return version("cornershot")
    except PackageNotFoundError:
        return "0+unknown"


__all__ = ["package_version"]
