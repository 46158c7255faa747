"""Vision on the simulator's renders: the flat look's palette is in the colour table, the game
look's colours fall in the classes of the real game's colour rules, and the sling, pigs, TNT
and the bird on the sling are found with the simulator's exact truth."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from benchmarks.vision import iou, match_pigs
from simulator import backend as backend_mod
from simulator import groundtruth, render
from simulator.levels import bundled_level_paths
from simulator.render_sprites import GAME
from vision.colours import SIMULATOR_PALETTE, Colour, build_lut, code
from vision.pipeline import analyse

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


#: the game look's colours and the class the real game's rules give them (no palette helps)
GAME_CLASSES = {
    Colour.WOOD: ("wood", "wood_dark", "wood_light", "wood_edge"),
    Colour.ICE: ("ice", "ice_dark", "ice_light", "ice_edge"),
    Colour.STONE: ("stone", "stone_dark", "stone_light", "stone_edge"),
    Colour.HILL: ("hill", "hill_edge", "hill_speck", "sling_outline", "sling_band", "tnt_label"),
    Colour.PIG: ("pig", "pig_shade", "pig_snout", "pig_snout_rim"),
    Colour.SLING: ("sling", "sling_light", "sling_shade", "sling_back", "tnt", "tnt_frame"),
    Colour.GROUND: ("ground", "ground_deep", "ground_speck"),
    Colour.GRASS: ("grass_dark", "grass", "grass_light"),
    Colour.RED: ("red", "tnt_red"), Colour.YELLOW: ("yellow",), Colour.BLUE: ("blue",),
    Colour.BLACK: ("black", "pupil"), Colour.WHITE: ("white", "egg", "eye", "tnt_white"),
}


def test_game_look_colours_fall_in_the_real_games_classes():
    lut = build_lut()
    for cls, names in GAME_CLASSES.items():
        for name in names:
            assert lut[code(*GAME[name])] == cls, (name, GAME[name], Colour(lut[code(*GAME[name])]))
    sky = [GAME[f"sky_{k}"] for k in range(8)] + [GAME["far_hills"]]
    assert all(lut[code(*c)] in (Colour.SKY, Colour.BACKGROUND) for c in sky)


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
    paths = bundled_level_paths()
    paths += sorted((shared / "levels").glob("sb038_given_level-0[48].xml"))
    paths += sorted((shared / "levels").glob("lucasnfe_level-1.xml"))  # a big TNT crate
    return paths[:4] + paths[-3:]


@pytest.mark.parametrize("size", [(840, 480), (640, 480)])
def test_vision_on_simulator_renders(shared_dir: Path, size: tuple[int, int]):
    for path in _levels(shared_dir):
        b = backend_mod.SimulatorBackend([path], width=size[0], height=size[1])
        truth = _truth(b)
        scene = analyse(b.screenshot())
        assert scene.sling is not None, (path.name, scene.reason)
        # the launch model's box, to the pixel where the renderer can draw it exactly
        assert all(abs(a - b) <= 2 for a, b in zip(scene.sling.box, truth["sling"])), (
            path.name, scene.sling.box, truth["sling"])
        assert iou(scene.sling.box, truth["sling"]) >= 0.8, (path.name, scene.sling.box)
        found = [(p.x, p.y) for p in scene.pigs]
        assert match_pigs(found, truth["pigs"]) == len(truth["pigs"]) == len(found), path.name
        assert len(scene.tnt) == truth["tnt"], path.name
        assert scene.bird_on_sling == truth["bird"], path.name
