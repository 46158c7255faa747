"""``cornershot vision``: the JSON line per image, overlays and representation files."""

from __future__ import annotations

import json

from test_vision_synthetic import make_scene

from cornershot.cli import main
from vision.image_io import read_rgb, write_rgb

KEYS = ["file", "width", "height", "sling", "reference_point", "scale", "reason", "pigs",
        "birds", "blocks", "tnt", "hills", "ground_y", "trail"]


def test_json_lines_overlay_and_representation(tmp_path, capsys):
    img, truth = make_scene()
    good = tmp_path / "good.png"
    write_rgb(good, img)
    black = tmp_path / "black.png"
    write_rgb(black, img * 0)
    out = tmp_path / "ov"
    reps = tmp_path / "rep"
    code = main(["vision", str(good), str(black), "--json", "--overlay", str(out), "--grid", "8",
                 "--representation", str(reps)])
    lines = [json.loads(line) for line in capsys.readouterr().out.splitlines()]
    assert code == 1  # one image had no sling
    assert [list(r) for r in lines] == [KEYS, KEYS]
    first, second = lines
    assert first["file"] == str(good) and first["reason"] == ""
    assert set(first["sling"]) == {"x", "y", "w", "h"}
    assert first["scale"] == first["sling"]["w"] + first["sling"]["h"]
    assert len(first["pigs"]) == 1 and set(first["pigs"][0]) == {"x", "y", "r"}
    assert first["birds"][0]["on_sling"] is True
    assert {"material", "bbox", "polygon"} <= set(first["blocks"][0])
    assert second["sling"] is None and second["reason"] == "black screenshot"
    overlay, error = read_rgb(out / "good.overlay.png")
    assert error is None and overlay.shape == img.shape
    rep, error = read_rgb(reps / "good.rep.png")
    assert error is None and rep[truth["ground"] + 3, 100, 0] == 1  # type channel survives PNG


def test_unreadable_file_is_reported(tmp_path, capsys):
    bad = tmp_path / "x.png"
    bad.write_bytes(b"not a png")
    assert main(["vision", str(bad), "--json"]) == 1
    record = json.loads(capsys.readouterr().out)
    assert record["file"] == str(bad) and "not a readable image" in record["error"]
