"""Science Birds level reader: every shared level loads, broken files fail clearly."""

from __future__ import annotations

from pathlib import Path

import pytest

from simulator.levels import (
    Level,
    LevelError,
    bundled_level_paths,
    load_level,
    load_levels,
    parse_level,
)

GOOD = """<?xml version="1.0" encoding="utf-16"?>
<Level width ="2">
<Camera x="0" y="2" minWidth="20" maxWidth="30">
<Score highScore ="52520">
<Birds>
<Bird type="BirdRed"/>
<Bird type="BirdBlue"/>
</Birds>
<Slingshot x="-8" y="-2.5">
<GameObjects>
<Block type="RectFat" material="wood" x="1" y="-3.285" rotation="90" />
<Block type="Circle" material="stone" x="2" y="-3.1" />
<Pig type="BasicSmall" material="" x="1" y="-2.85" rotation="0" />
<TNT type="" x="3" y="-3.17" rotation="0" />
<Platform type="Platform" material="" x="4" y="0.5" scaleX="1.3096" />
</GameObjects>
</Level>
"""


def _broken(tmp_path: Path, old: str, new: str) -> tuple[Path, LevelError]:
    assert old in GOOD
    path = tmp_path / "broken.xml"
    path.write_text(GOOD.replace(old, new, 1))
    with pytest.raises(LevelError) as info:
        load_level(path)
    return path, info.value


def test_all_shared_levels_load(shared_dir: Path) -> None:
    folder = shared_dir / "levels"
    files = sorted(folder.glob("*.xml"))
    assert len(files) >= 15
    levels = load_levels(folder)
    assert [Path(level.source).name for level in levels] == [f.name for f in files]
    for level in levels:
        assert level.birds and level.pigs, level.source
        assert level.camera.min_width <= level.camera.max_width


def test_shared_level_contents(shared_dir: Path) -> None:
    level = load_level(shared_dir / "levels" / "sb038_given_level-00.xml")
    assert (level.width, level.world_width) == (2, 35.0)
    assert level.camera.x == 0 and level.camera.y == 2 and level.camera.max_width == 30
    assert level.birds == ("BirdRed", "BirdYellow", "BirdBlue")
    assert level.slingshot == (-8.0, -2.5)
    assert level.high_score == 52520
    assert (len(level.blocks), len(level.pigs), len(level.tnt), len(level.platforms)) == (
        74, 3, 0, 66)
    assert level.blocks[0].type == "SquareHole" and level.blocks[0].material == "stone"
    assert level.platforms[-1].scale_x == pytest.approx(1.0521)
    # LF files: no width (default 1), no Score, Birds nested in an unclosed Camera.
    lf = load_level(shared_dir / "levels" / "lucasnfe_level-3.xml")
    assert (lf.width, lf.high_score, lf.birds[0]) == (1, None, "BirdWhite")
    assert all(b.rotation == 0.0 for b in lf.blocks)


def test_parse_tolerates_the_real_quirks() -> None:
    level = parse_level(GOOD)
    assert isinstance(level, Level)
    assert level.blocks[0].rotation == 90.0 and level.blocks[1].rotation == 0.0
    assert level.tnt[0].x == 3.0
    assert level.platforms[0].scale_x == pytest.approx(1.3096)
    assert level.platforms[0].scale_y == 1.0
    assert level.blocks[0].line == 11


def test_utf16_with_bom_loads(tmp_path: Path) -> None:
    path = tmp_path / "real_utf16.xml"
    path.write_bytes(GOOD.encode("utf-16"))
    assert load_level(path).birds == ("BirdRed", "BirdBlue")


def test_material_typo_names_file_line_element(tmp_path: Path) -> None:
    path, err = _broken(tmp_path, 'material="stone"', 'material="stnoe"')
    message = str(err)
    assert str(path) in message and ":12:" in message and "<Block>" in message
    assert "stnoe" in message and "wood" in message
    assert (err.line, err.element) == (12, "Block")


def test_bad_number_names_the_attribute(tmp_path: Path) -> None:
    path, err = _broken(tmp_path, 'y="-2.85"', 'y="-2,85"')
    assert err.line == 13 and err.element == "Pig"
    assert "y='-2,85'" in str(err) and "not a number" in str(err)


def test_unknown_game_object(tmp_path: Path) -> None:
    _, err = _broken(tmp_path, '<TNT type=""', '<Dragon type=""')
    assert err.line == 14 and err.element == "Dragon" and "unknown game object" in str(err)


def test_novelty_objects_and_unknown_attributes_are_reported_not_refused(tmp_path: Path,
                                                                        caplog) -> None:
    path = tmp_path / "novel.xml"
    path.write_text(GOOD.replace('<TNT type=""', '<Novelty type="" forceMagnitude="3"')
                    .replace('rotation="90" />', 'rotation="90" glow="1" />'))
    level = load_level(path)
    assert not level.tnt and len(level.blocks) == 2
    assert level.ignored == ("line 11: <Block> attribute(s) glow not simulated",
                             "line 14: <Novelty> (a novelty object) is not simulated")
    assert f"{path}: not simulated: line 11" in caplog.text
    assert len([r for r in caplog.records if r.levelname == "WARNING"]) == 1


def test_unknown_block_and_bird_types(tmp_path: Path) -> None:
    _, err = _broken(tmp_path, 'type="RectFat"', 'type="RectFatt"')
    assert err.element == "Block" and "RectFatt" in str(err)
    _, err = _broken(tmp_path, 'type="BirdBlue"', 'type="BirdGreen"')
    assert err.element == "Bird" and err.line == 7 and "BirdGreen" in str(err)


def test_missing_attribute(tmp_path: Path) -> None:
    _, err = _broken(tmp_path, ' x="2" y="-3.1"', ' y="-3.1"')
    assert err.element == "Block" and err.line == 12 and "missing attribute 'x'" in str(err)


@pytest.mark.parametrize("cut", [0.35, 0.6, 0.95])
def test_truncated_file_fails(tmp_path: Path, cut: float) -> None:
    path = tmp_path / "truncated.xml"
    path.write_text(GOOD[: int(len(GOOD) * cut)])
    with pytest.raises(LevelError) as info:
        load_level(path)
    message = str(info.value)
    assert str(path) in message and "truncated" in message
    assert info.value.line is not None


def test_missing_sling_and_not_a_level(tmp_path: Path) -> None:
    with pytest.raises(LevelError, match="Slingshot"):
        parse_level(GOOD.replace('<Slingshot x="-8" y="-2.5">', ""))
    with pytest.raises(LevelError, match="no <Level>"):
        parse_level("hello world")
    with pytest.raises(LevelError, match="cannot read"):
        load_level(tmp_path / "absent.xml")


def test_level_error_is_a_value_error() -> None:
    assert issubclass(LevelError, ValueError)


def test_load_levels_files_and_folders(tmp_path: Path) -> None:
    for name in ("b.xml", "a.xml", "c.txt"):
        (tmp_path / name).write_text(GOOD)
    levels = load_levels([tmp_path, tmp_path / "b.xml"])
    assert [Path(lv.source).name for lv in levels] == ["a.xml", "b.xml", "b.xml"]
    (tmp_path / "empty").mkdir()
    with pytest.raises(LevelError, match="no \\*.xml"):
        load_levels(tmp_path / "empty")


def test_bundled_level_paths_are_the_package_data(repo_dir: Path) -> None:
    paths = bundled_level_paths()
    assert paths == sorted((repo_dir / "simulator" / "data" / "levels").glob("*.xml"))
    for level in load_levels(paths):
        assert level.pigs


def test_bundled_levels_each_carry_the_note_of_what_solves_them() -> None:
    paths = bundled_level_paths()
    btc = [p for p in paths if p.stem.startswith("btc_")]
    assert len(btc) >= 8 and len(paths) > len(btc)  # behind-the-corner and ordinary ones
    for path in paths:
        text = path.read_text()
        notes = " ".join(text[i + 4:text.index("-->", i)] for i in
                         [k for k in range(len(text)) if text.startswith("<!--", k)])
        if path in btc:
            assert "solved by: rebound" in notes, path.name
            assert "no direct shot" in notes, path.name
        else:
            assert "won by launch" in notes, path.name
        assert f"cornershot sim simulator/data/levels/{path.name} --sweep" in notes, path.name
        assert "sciencebirds" in notes and "aibirds2014" in notes, path.name
