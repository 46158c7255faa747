"""What an evaluation runs: one :class:`Task` per (level, strategy, seed), and its settings.

A task is self-contained: it carries the parsed :class:`simulator.levels.Level` (read once,
here, in the process that plans the run), so a worker — a local process or a Ray worker on
another machine — needs no level files. A task is known by its :attr:`Task.key`: the level's
name, the first 12 hex digits of the file's SHA-256 (an edited file is a new task), the
strategy and the seed.

Names and groups. A level's name is the shortest tail of its path with at least two parts
that no other level of the run shares (``phyq/2_4_1_1.xml``, ``levels/lucasnfe_level-1.xml``),
so results do not depend on the directory the command ran in. Its group is the Phy-Q scenario
for ``A_B_C_D.xml`` names (``"2.4"``), else the folder it lies in.
"""

from __future__ import annotations

import hashlib
import math
import re
from collections.abc import Iterable, Sequence
from dataclasses import asdict, dataclass, replace
from pathlib import Path
from typing import Any

from agent.config import PlayConfig
from game.launch import MODEL_NAMES
from simulator.levels import Level, LevelError, load_level
from simulator.perturb import MAX_SERVED
from strategy.ladder import STRATEGIES

#: Phy-Q task files: scenario A.B, template C, instance D.
PHYQ_NAME = re.compile(r"^(\d+)_(\d+)_(\d+)_(\d+)$")


class EvalError(ValueError):
    """An evaluation that cannot start (no levels, bad settings); the message says why."""


@dataclass(frozen=True)
class Settings:
    """What shapes every task of a run besides its level, strategy and seed (a resumed run
    must have the same); the agent's defaults are :class:`agent.config.PlayConfig`'s.
    ``attempts`` losses on the level before the agent gives up; ``plan_budget_s`` /
    ``deep_budget_s`` / ``think_seconds`` the agent's think budgets (seconds); ``launch_model``
    the simulator's launch model (a :data:`game.launch.MODEL_NAMES` name, None: its default;
    the agent picks its own for the game, as against ``cornershot serve``); ``perturb`` the
    simulator's physics perturbation (0–:data:`simulator.perturb.MAX_SERVED`, drawn from the
    task's seed as ``cornershot serve --perturb P --seed SEED`` draws it for its first level);
    ``task_timeout_s`` wall seconds after which a task is stopped and recorded as failed;
    ``strict``: a bug the agent would survive (a logged fallback) fails the task."""

    attempts: int = PlayConfig.max_attempts
    plan_budget_s: float = PlayConfig.plan_budget_s
    deep_budget_s: float = PlayConfig.deep_budget_s
    think_seconds: float = PlayConfig.think_seconds
    launch_model: str | None = None
    perturb: float = 0.0
    task_timeout_s: float = 600.0
    strict: bool = False

    def __post_init__(self) -> None:
        if self.attempts < 1:
            raise EvalError(f"attempts: expected at least 1, got {self.attempts}")
        if not self.plan_budget_s > 0:
            raise EvalError(f"plan budget: expected seconds > 0, got {self.plan_budget_s}")
        if not self.deep_budget_s >= 0:
            raise EvalError(f"deep budget: expected seconds >= 0, got {self.deep_budget_s}")
        if not (self.think_seconds > 0 and math.isfinite(self.think_seconds)):
            raise EvalError(f"think seconds: expected seconds > 0, got {self.think_seconds}")
        if self.launch_model is not None and self.launch_model not in MODEL_NAMES:
            raise EvalError(f"launch model: expected one of {', '.join(MODEL_NAMES)}, got "
                            f"{self.launch_model!r}")
        if not 0.0 <= self.perturb <= MAX_SERVED:
            raise EvalError(f"perturb: expected 0 to {MAX_SERVED:g}, got {self.perturb}")
        if not (self.task_timeout_s > 0 and math.isfinite(self.task_timeout_s)):
            raise EvalError(f"task timeout: expected seconds > 0, got {self.task_timeout_s}")

    def to_json(self) -> dict[str, Any]:
        return asdict(self)

    @classmethod
    def from_json(cls, data: dict[str, Any]) -> Settings:
        known = {k: data[k] for k in cls.__dataclass_fields__ if k in data}
        return cls(**known)


@dataclass(frozen=True)
class Task:
    """One game to play: ``level`` (its name, see the module docstring) from ``path``, in
    ``group``, with ``strategy`` and ``seed`` under ``settings``. ``sha`` identifies the file's
    bytes; ``parsed`` the level itself (None until :func:`load_tasks`); ``error`` why it cannot
    be played (an unreadable or broken file: the task is recorded as failed, not played)."""

    level: str
    group: str
    strategy: str
    seed: int
    sha: str
    path: str
    settings: Settings
    parsed: Level | None = None
    error: str = ""

    @property
    def key(self) -> tuple[str, str, str, int]:
        return (self.level, self.sha, self.strategy, self.seed)


def level_files(args: Iterable[str | Path]) -> list[Path]:
    """The level files named by ``args``: files as given, folders as their ``*.xml`` sorted by
    name (not recursive), each file once in first-seen order. Raises :class:`EvalError` for a
    path that does not exist or a folder without levels."""
    out: list[Path] = []
    seen: set[Path] = set()
    for arg in args:
        path = Path(arg)
        if path.is_dir():
            files = sorted(path.glob("*.xml"), key=lambda p: p.name)
            if not files:
                raise EvalError(f"{path}: the folder holds no *.xml level files")
        elif path.exists():
            files = [path]
        else:
            raise EvalError(f"{path}: no such level file or folder")
        for f in files:
            real = f.resolve()
            if real not in seen:
                seen.add(real)
                out.append(f)
    if not out:
        raise EvalError("no level files given")
    return out


def level_names(paths: Sequence[Path]) -> list[str]:
    """Each path's shortest tail of at least two parts that no other path shares.

    >>> level_names([Path("/a/x/l.xml"), Path("/b/x/l.xml"), Path("/b/y/m.xml")])
    ['a/x/l.xml', 'b/x/l.xml', 'y/m.xml']
    """
    parts = [p.resolve().parts for p in paths]
    depth = [min(2, len(q)) for q in parts]
    while True:
        names = ["/".join(q[-d:]) for q, d in zip(parts, depth)]
        clash = {n for n in names if names.count(n) > 1}
        if not clash:
            return names
        grown = False
        for i, n in enumerate(names):
            if n in clash and depth[i] < len(parts[i]):
                depth[i] += 1
                grown = True
        if not grown:  # the same file twice: level_files never gives that
            raise EvalError(f"two level files share the path {sorted(clash)[0]!r}")


def group_of(name: str) -> str:
    """The Phy-Q scenario of an ``A_B_C_D.xml`` file, else the folder it lies in.

    >>> group_of("phyq/2_4_1_1.xml"), group_of("levels/lucasnfe_level-1.xml")
    ('2.4', 'levels')
    """
    path = Path(name)
    m = PHYQ_NAME.match(path.stem)
    if m:
        return f"{m.group(1)}.{m.group(2)}"
    return path.parent.name or "."


def file_sha(path: Path) -> tuple[str, str]:
    """``(first 12 hex digits of the SHA-256 of the file, error)``; error "" when readable."""
    try:
        return hashlib.sha256(path.read_bytes()).hexdigest()[:12], ""
    except OSError as exc:
        return "unreadable", f"cannot read {path}: {exc.strerror or exc}"


def make_tasks(args: Iterable[str | Path], strategies: Sequence[str], seeds: Sequence[int],
               settings: Settings) -> list[Task]:
    """Every (level, strategy, seed) of a run, levels in the order given, then strategies,
    then seeds. Levels are not parsed yet (:func:`load_tasks`)."""
    bad = [s for s in strategies if s not in STRATEGIES]
    if bad or not strategies:
        raise EvalError(f"strategies: expected some of {', '.join(STRATEGIES)}, got "
                        f"{','.join(strategies) or 'none'}")
    if not seeds or any(s < 0 for s in seeds):
        raise EvalError(f"seeds: expected one or more seeds >= 0, got {list(seeds)}")
    paths = level_files(args)
    tasks = []
    for path, name in zip(paths, level_names(paths)):
        sha, error = file_sha(path)
        for strategy in dict.fromkeys(strategies):
            for seed in dict.fromkeys(seeds):
                tasks.append(Task(name, group_of(name), strategy, int(seed), sha, str(path),
                                  settings, error=error))
    return tasks


def load_tasks(tasks: Iterable[Task]) -> list[Task]:
    """``tasks`` with their levels parsed, each file once (a broken file sets the ``error`` of
    its tasks: they are recorded as failed, not played)."""
    cache: dict[str, Level | str] = {}
    out = []
    for task in tasks:
        if task.parsed is not None or task.error:
            out.append(task)
            continue
        if task.path not in cache:
            try:
                cache[task.path] = load_level(task.path)
            except LevelError as exc:
                cache[task.path] = f"LevelError: {exc}"
        got = cache[task.path]
        out.append(replace(task, error=got) if isinstance(got, str) else replace(task, parsed=got))
    return out
