"""Vision on the simulator's renders: its palette is in the colour table and the sling, pigs,
TNT and the bird on the sling are found with the simulator's exact truth."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from benchmarks.vision import iou, match_pigs
from vision.colours import SIMULATOR_PALETTE, Colour, build_lut, code

render = pytest.importorskip("simulator.render")
backend_mod = pytest.importorskip("simulator.backend")
groundtruth = pytest.importorskip("simulator.groundtruth")

#: simulator colour names and the class vision must give them
EXPECTED = {"sky_high": Colour.SKY, "sky_low": Colour.BACKGROUND, "ground": Colour.GROUND,
            "hill": Colour.HILL, "wood": Colour.WOOD, "ice": Colour.ICE, "stone": Colour.STONE,
            "tnt": Colour.TNT, "pig": Colour.PIG, "red": Colour.RED, "yellow": Colour.YELLOW,
            "blue": Colour.BLUE, "black": Colour.BLACK, "white": Colour.WHITE,
            "sling": Colour.SLING}


def test_simulator_palette_is_in_the_colour_table():
    lut = build_lut()
    for name, cls in EXPECTED.items():
        rgb = tuple(render.PALETTE[name])
        assert SIMULATOR_PALETTE.get(rgb) == cls, f"{name} {rgb} missing or changed"
        assert lut[code(*rgb)] == cls, name


def _truth(backend) -> dict:
    features = json.loads(groundtruth.ground_truth_json(backend.view()))[0]["features"]
    out = {"pigs": [], "tnt": 0, "bird": None}
    for f in features:
        p = f.get("properties", {})
        ring = (f.get("geometry") or {}).get("coordinates", [[]])[0][:-1]
        if p.get("label") == "Slingshot":
            xs, ys = [v[0] for v in ring], [v[1] for v in ring]
            out["sling"] = (min(xs), min(ys), max(xs) - min(xs), max(ys) - min(ys))
        elif p.get("type") == "pig":
            out["pigs"].append((sum(v[0] for v in ring) / len(ring),
                                sum(v[1] for v in ring) / len(ring)))
        elif p.get("type") == "tnt":
            out["tnt"] += 1
        elif p.get("type") == "bird" and p.get("onSling"):
            out["bird"] = p["name"].replace("Bird", "").lower()
    return out


def _levels(shared: Path) -> list[Path]:
    repo = Path(__file__).resolve().parent.parent
    paths = sorted((repo / "fixtures" / "levels").glob("*.xml"))
    paths += sorted((shared / "levels").glob("sb038_given_level-0[48].xml"))
    return paths[:4]


@pytest.mark.parametrize("size", [(840, 480), (640, 480)])
def test_vision_on_simulator_renders(shared_dir: Path, size: tuple[int, int]):
    from vision.pipeline import analyse

    levels = _levels(shared_dir)
    if not levels:
        pytest.skip("no level files")
    for path in levels:
        b = backend_mod.SimulatorBackend([path], width=size[0], height=size[1])
        truth = _truth(b)
        scene = analyse(b.screenshot())
        assert scene.sling is not None, (path.name, scene.reason)
        assert iou(scene.sling.box, truth["sling"]) >= 0.8, (path.name, scene.sling.box)
        found = [(p.x, p.y) for p in scene.pigs]
        assert match_pigs(found, truth["pigs"]) == len(truth["pigs"]) == len(found), path.name
        assert len(scene.tnt) == truth["tnt"], path.name
        assert scene.bird_on_sling == truth["bird"], path.name
