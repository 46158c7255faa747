"""``cornershot.eval.tasks``: which tasks a command makes, their names, groups and keys."""

from __future__ import annotations

from pathlib import Path

import pytest

from cornershot.eval.tasks import (
    EvalError,
    Settings,
    group_of,
    level_files,
    level_names,
    load_tasks,
    make_tasks,
)
from simulator.levels import bundled_level_paths

LEVEL = bundled_level_paths()[0]


def _copy(src: Path, dst: Path) -> Path:
    dst.parent.mkdir(parents=True, exist_ok=True)
    dst.write_bytes(src.read_bytes())
    return dst


def test_one_task_per_level_strategy_and_seed_in_order(tmp_path: Path) -> None:
    a = _copy(LEVEL, tmp_path / "set" / "a.xml")
    b = _copy(LEVEL, tmp_path / "set" / "2_4_1_1.xml")
    tasks = make_tasks([tmp_path / "set"], ["full", "naive"], [0, 1], Settings())
    assert [(t.level, t.strategy, t.seed) for t in tasks][:4] == [
        ("set/2_4_1_1.xml", "full", 0), ("set/2_4_1_1.xml", "full", 1),
        ("set/2_4_1_1.xml", "naive", 0), ("set/2_4_1_1.xml", "naive", 1)]
    assert len(tasks) == 8 and len({t.key for t in tasks}) == 8
    assert {t.group for t in tasks} == {"2.4", "set"}
    # the same bytes give the same SHA prefix; the key tells an edited file from the old one
    assert len({t.sha for t in tasks}) == 1
    b.write_text(b.read_text() + "\n<!-- edited -->\n")
    again = make_tasks([a, b], ["naive"], [0], Settings())
    assert again[0].sha != again[1].sha


def test_names_do_not_depend_on_the_working_directory(tmp_path: Path,
                                                      monkeypatch: pytest.MonkeyPatch) -> None:
    f = _copy(LEVEL, tmp_path / "x" / "levels" / "l.xml")
    monkeypatch.chdir(tmp_path)
    here = level_names([Path("x/levels/l.xml")])
    monkeypatch.chdir(tmp_path / "x")
    assert level_names([Path("levels/l.xml")]) == here == level_names([f]) == ["levels/l.xml"]


def test_clashing_names_grow_until_unique(tmp_path: Path) -> None:
    a = _copy(LEVEL, tmp_path / "one" / "lv" / "l.xml")
    b = _copy(LEVEL, tmp_path / "two" / "lv" / "l.xml")
    assert level_names([a, b]) == ["one/lv/l.xml", "two/lv/l.xml"]


def test_phyq_names_group_by_scenario() -> None:
    assert group_of("phyq/3_10_2_7.xml") == "3.10"
    assert group_of("phyq/level-3.xml") == "phyq"


def test_bad_arguments_say_what_was_expected(tmp_path: Path) -> None:
    with pytest.raises(EvalError, match="no such level file"):
        level_files([tmp_path / "missing.xml"])
    (tmp_path / "empty").mkdir()
    with pytest.raises(EvalError, match="holds no"):
        level_files([tmp_path / "empty"])
    with pytest.raises(EvalError, match="strategies: expected some of full, naive"):
        make_tasks([LEVEL], ["clever"], [0], Settings())
    with pytest.raises(EvalError, match="attempts"):
        Settings(attempts=0)
    with pytest.raises(EvalError, match="launch model"):
        Settings(launch_model="newton")
    with pytest.raises(EvalError, match="perturb: expected 0 to 0.5"):
        Settings(perturb=0.6)
    with pytest.raises(EvalError, match="task timeout"):
        Settings(task_timeout_s=float("inf"))


def test_a_broken_level_becomes_a_task_error_not_an_exception(tmp_path: Path) -> None:
    broken = tmp_path / "b" / "broken.xml"
    broken.parent.mkdir()
    broken.write_text(LEVEL.read_text()[:300])
    good = _copy(LEVEL, tmp_path / "b" / "good.xml")
    tasks = load_tasks(make_tasks([broken, good], ["naive"], [0], Settings()))
    assert tasks[0].parsed is None and tasks[0].error.startswith("LevelError: ")
    assert "broken.xml" in tasks[0].error
    assert tasks[1].parsed is not None and tasks[1].error == ""
