"""A whole evaluation: the tasks not yet in ``DIR``, run on an executor, rows streamed to
``DIR/results.csv``, then the tables, the chart and ``run.json``.

Resuming is the default: a task whose key already has a row in ``results.csv`` is not run
again (with ``retry_failed``, a failed one is). So a run killed at any point — Ctrl-C, kill -9,
a power cut — is finished by running the same command again; the tables always cover every
task of the command, old rows and new.

Outputs in ``DIR``: ``results.csv`` (+ ``results.parquet`` with pyarrow), ``run.json``,
``report.md`` (the tables), ``passrate.png`` (with matplotlib).
"""

from __future__ import annotations

import signal
import sys
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO

from tqdm import tqdm

from cornershot.eval.chart_draw import draw_pass_rates
from cornershot.eval.executors import Executor
from cornershot.eval.report import (
    GroupStat,
    Published,
    format_comparison,
    format_table,
    summarise,
)
from cornershot.eval.results import (
    RUN_JSON,
    ResultStore,
    Row,
    latest,
    now_iso,
    run_record,
    start_session,
    write_json,
)
from cornershot.eval.tasks import EvalError, Settings, Task, load_tasks

REPORT_MD = "report.md"
CHART_PNG = "passrate.png"


@dataclass
class EvalOutcome:
    """What a run gave: ``rows`` the latest row of every task of the command (task order),
    ``ran`` tasks run now, ``skipped`` tasks finished before, ``stats`` and ``table`` the
    summary, ``interrupted`` the signal that stopped the run (SIGINT: Ctrl-C) or 0,
    ``files`` what was written."""

    rows: list[Row]
    ran: int
    skipped: int
    stats: list[GroupStat]
    table: str
    interrupted: int = 0
    files: dict[str, Path] = field(default_factory=dict)


def run_eval(tasks: Sequence[Task], out: str | Path, make_executor: Callable[[], Executor], *,
             settings: Settings, strategies: Sequence[str], seeds: Sequence[int],
             command: Sequence[str] = (), published: Published | None = None,
             retry_failed: bool = False, progress: bool = True,
             stream: IO[str] | None = None) -> EvalOutcome:
    """Run what is missing of ``tasks`` in ``out`` and summarise (module docstring). Raises
    :class:`EvalError` for a folder holding another run or results that cannot be written."""
    out = Path(out)
    stream = stream or sys.stdout
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise EvalError(f"--out {out}: cannot create ({exc.strerror or exc})") from None
    store = ResultStore(out)
    try:
        before = latest(store.read())
    except OSError as exc:
        raise EvalError(f"cannot read {store.path} ({exc.strerror or exc})") from None
    done = {k for k, r in before.items() if not (retry_failed and r.failed)}
    todo = [t for t in tasks if t.key not in done]
    record = run_record(settings, tasks, strategies, seeds)
    session = {"started": now_iso(), "command": list(command), "tasks": len(tasks),
               "to_run": len(todo)}
    sessions = start_session(out, record, session)
    ran, interrupted = 0, 0
    if todo:
        ran, interrupted = _run(load_tasks(todo), store, make_executor, session, progress)
    rows_now = latest(store.read())  # the file was readable above
    rows = [rows_now[t.key] for t in tasks if t.key in rows_now]
    stats = summarise(rows, strategies)
    table = format_table(stats)
    try:
        files = _write_outputs(out, store, rows, stats, table, published)
    except OSError as exc:
        raise EvalError(f"cannot write the report into {out} ({exc.strerror or exc}); "
                        f"{store.path} holds every row") from None
    session.update(finished=now_iso(), ran=ran, interrupted=bool(interrupted),
                   failed=sum(r.failed for r in rows))
    write_json(out / RUN_JSON, {**record, "sessions": sessions})
    outcome = EvalOutcome(rows, ran, len(tasks) - len(todo), stats, table, interrupted, files)
    _print_summary(outcome, len(tasks), published, stream)
    return outcome


def _run(todo: Sequence[Task], store: ResultStore, make_executor: Callable[[], Executor],
         session: dict, progress: bool) -> tuple[int, int]:
    """Run ``todo``, appending each row as it comes; (rows written, the signal that
    interrupted it or 0)."""
    ran = won = failed = 0
    try:
        store.open()
    except OSError as exc:
        raise EvalError(f"cannot write {store.path} ({exc.strerror or exc})") from None
    try:
        executor = make_executor()
    except BaseException:
        store.close()
        raise
    session["executor"] = executor.description
    bar = tqdm(total=len(todo), unit="task", desc="eval", disable=not progress,
               file=sys.stderr, dynamic_ncols=True)
    try:
        for row in executor.run(todo):
            try:
                store.append(row)
            except OSError as exc:
                raise EvalError(f"cannot write {store.path} ({exc.strerror or exc}); the "
                                f"{ran} rows written are kept: free the space and run the "
                                "same command again") from None
            ran += 1
            won += row.won
            failed += row.failed
            if row.failed:
                tqdm.write(f"failed: {row.level} {row.strategy} seed {row.seed}: {row.error}",
                           file=sys.stderr)
            bar.set_postfix(won=won, failed=failed, refresh=False)
            bar.update(1)
    except KeyboardInterrupt as exc:  # Ctrl-C, or SIGTERM under agent.session.stop_on_signals
        return ran, int(getattr(exc, "signum", signal.SIGINT))
    finally:
        bar.close()
        store.close()
        executor.close()
    return ran, 0


def _write_outputs(out: Path, store: ResultStore, rows: Sequence[Row],
                   stats: Sequence[GroupStat], table: str,
                   published: Published | None) -> dict[str, Path]:
    files = {"results": store.path}
    text = ["# cornershot eval", "", table]
    if published is not None:
        text += ["", "## Pass rate next to the published figures", "",
                 format_comparison(stats, published)]
    report = out / REPORT_MD
    report.write_text("\n".join(text) + "\n", encoding="utf-8")
    files["report"] = report
    parquet = store.write_parquet(rows)
    if parquet is not None:
        files["parquet"] = parquet
    chart = draw_pass_rates(stats, out / CHART_PNG, published) if stats else None
    if chart is not None:
        files["chart"] = chart
    return files


def _print_summary(outcome: EvalOutcome, n_tasks: int, published: Published | None,
                   stream: IO[str]) -> None:
    print(outcome.table, file=stream)
    if published is not None:
        print("", file=stream)
        print(format_comparison(outcome.stats, published), file=stream)
    left = n_tasks - len(outcome.rows)
    note = (f"{outcome.ran} task(s) run, {outcome.skipped} finished before; "
            f"{sum(r.failed for r in outcome.rows)} failed")
    print(f"cornershot eval: {note}; files: "
          + ", ".join(str(p) for p in outcome.files.values()), file=stream)
    if "chart" not in outcome.files and outcome.stats:
        print("cornershot eval: no chart (matplotlib is not installed: pip install "
              "'cornershot[eval]')", file=stream)
    if outcome.interrupted or left:
        print(f"cornershot eval: interrupted with {left} task(s) left; run the same command "
              "again to finish them", file=stream)
