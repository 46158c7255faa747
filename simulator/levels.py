"""Science Birds level files: a tolerant reader and the frozen :class:`Level` it builds.

Frame: world units, origin at the level centre, y up; the ground surface is at y = −3.5.
Rotations are degrees counter-clockwise (Unity Euler z), as in the files.

The files are not well-formed XML (science-birds.md §1.1): they claim ``encoding="utf-16"`` but
are ASCII, leave ``<Camera>``, ``<Score>`` and ``<Slingshot>`` unclosed and write ``width ="2"``.
Like Unity's forward-only reader we scan the tags with a regular expression and ignore closing
tags. Any problem (unknown element, material typo, bad number, missing attribute, truncated
file) raises :class:`LevelError` naming the file, line and element; a half-built level is never
returned.

>>> level = parse_level('''<Level width="2"><Camera x="0" y="2" minWidth="20" maxWidth="30">
... <Birds><Bird type="BirdRed"/></Birds><Slingshot x="-8" y="-2.5"><GameObjects>
... <Block type="RectFat" material="wood" x="1" y="-3.285" rotation="0" />
... <Pig type="BasicSmall" material="" x="1" y="-2.85" />
... </GameObjects></Level>''')
>>> level.birds, level.slingshot, level.world_width
(('BirdRed',), (-8.0, -2.5), 35.0)
>>> level.blocks[0].type, level.blocks[0].material, level.pigs[0].y
('RectFat', 'wood', -2.85)
"""

from __future__ import annotations

import bisect
import math
import re
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path

__all__ = [
    "BIRD_TYPES",
    "BLOCK_TYPES",
    "MATERIALS",
    "PIG_TYPES",
    "SCREEN_WIDTH_UNITS",
    "Block",
    "Camera",
    "Level",
    "LevelError",
    "Pig",
    "Platform",
    "TNT",
    "bundled_level_paths",
    "load_level",
    "load_levels",
    "parse_level",
]

BIRD_TYPES = ("BirdRed", "BirdBlue", "BirdYellow", "BirdBlack", "BirdWhite")
PIG_TYPES = ("BasicSmall", "BasicMedium", "BasicBig")
BLOCK_TYPES = (
    "Circle", "CircleSmall", "RectBig", "RectFat", "RectMedium", "RectSmall", "RectTiny",
    "SquareHole", "SquareSmall", "SquareTiny", "Triangle", "TriangleHole",
)
MATERIALS = ("wood", "ice", "stone")
#: World units covered by one landscape tile; the level is ``width`` tiles wide.
SCREEN_WIDTH_UNITS = 17.5


class LevelError(ValueError):
    """A level file that cannot be read; the message names the file, line and element."""

    def __init__(self, source: str, line: int | None, element: str | None, problem: str):
        self.source, self.line, self.element, self.problem = source, line, element, problem
        where = source if line is None else f"{source}:{line}"
        what = f" <{element}>" if element else ""
        super().__init__(f"{where}:{what} {problem}")


def _check_finite(name: str, value: float) -> None:
    if not math.isfinite(value):
        raise ValueError(f"{name} must be finite, got {value!r}")


def _check_finite_fields(obj: object, *names: str) -> None:
    """Every named attribute of ``obj`` is a finite number (the checks of ``__post_init__``)."""
    for name in names:
        _check_finite(name, getattr(obj, name))


def _check_one_of(what: str, value: str, choices: tuple[str, ...]) -> None:
    if value not in choices:
        raise ValueError(f"{what} must be one of {', '.join(choices)}, got {value!r}")


@dataclass(frozen=True)
class Camera:
    """The level's camera: centre (x, y) and width limits, all world units."""

    x: float
    y: float
    min_width: float
    max_width: float

    def __post_init__(self) -> None:
        _check_finite_fields(self, "x", "y", "min_width", "max_width")
        if not 0 < self.min_width <= self.max_width:
            raise ValueError(
                f"camera widths must satisfy 0 < minWidth <= maxWidth, got "
                f"{self.min_width} and {self.max_width}"
            )


@dataclass(frozen=True)
class Block:
    """A block: ``type`` in :data:`BLOCK_TYPES`, ``material`` in :data:`MATERIALS`, centre
    (x, y) world units, ``rotation`` degrees CCW; ``line`` is where it stands in the file."""

    type: str
    material: str
    x: float
    y: float
    rotation: float = 0.0
    line: int = 0

    def __post_init__(self) -> None:
        _check_one_of("block type", self.type, BLOCK_TYPES)
        _check_one_of("material", self.material, MATERIALS)
        _check_finite_fields(self, "x", "y", "rotation")


@dataclass(frozen=True)
class Pig:
    """A pig: ``type`` in :data:`PIG_TYPES`, centre (x, y) world units, rotation degrees CCW."""

    type: str
    x: float
    y: float
    rotation: float = 0.0
    line: int = 0

    def __post_init__(self) -> None:
        _check_one_of("pig type", self.type, PIG_TYPES)
        _check_finite_fields(self, "x", "y", "rotation")


@dataclass(frozen=True)
class TNT:
    """A TNT box: centre (x, y) world units, rotation degrees CCW."""

    x: float
    y: float
    rotation: float = 0.0
    line: int = 0

    def __post_init__(self) -> None:
        _check_finite_fields(self, "x", "y", "rotation")


@dataclass(frozen=True)
class Platform:
    """An immovable platform: a 0.64-unit square scaled by (scale_x, scale_y), centre (x, y)
    world units, rotation degrees CCW."""

    x: float
    y: float
    rotation: float = 0.0
    scale_x: float = 1.0
    scale_y: float = 1.0
    line: int = 0

    def __post_init__(self) -> None:
        _check_finite_fields(self, "x", "y", "rotation", "scale_x", "scale_y")
        if self.scale_x <= 0 or self.scale_y <= 0:
            raise ValueError(f"scaleX and scaleY must be > 0, got {self.scale_x}, {self.scale_y}")


@dataclass(frozen=True)
class Level:
    """One Science Birds level (world units, y up; see the module docstring).

    ``width`` is the number of 17.5-unit landscape tiles; ``birds`` the bird types in shooting
    order; ``slingshot`` the sling position (x, y); ``high_score`` the ``<Score highScore>``
    value or None; ``source`` the file it came from.
    """

    width: int
    camera: Camera
    birds: tuple[str, ...]
    slingshot: tuple[float, float]
    blocks: tuple[Block, ...] = ()
    pigs: tuple[Pig, ...] = ()
    tnt: tuple[TNT, ...] = ()
    platforms: tuple[Platform, ...] = ()
    high_score: int | None = None
    source: str = "<string>"

    def __post_init__(self) -> None:
        if self.width < 1:
            raise ValueError(f"level width must be >= 1, got {self.width}")
        if not self.birds:
            raise ValueError("a level needs at least one bird")
        for bird in self.birds:
            _check_one_of("bird type", bird, BIRD_TYPES)
        for v in self.slingshot:
            _check_finite("slingshot", v)

    @property
    def world_width(self) -> float:
        """World width in units (``width`` × 17.5); objects beyond ±half of it are removed."""
        return self.width * SCREEN_WIDTH_UNITS

    @property
    def name(self) -> str:
        """The file's stem (``"<string>"`` for parsed text)."""
        return Path(self.source).stem if self.source != "<string>" else self.source


_TAG = re.compile(r"<\s*(/)?\s*([A-Za-z_?][\w.:-]*)([^<>]*?)(/?)\s*>", re.S)
_ATTR = re.compile(r"""([A-Za-z_][\w.:-]*)\s*=\s*(?:"([^"]*)"|'([^']*)')""")
_COMMENT = re.compile(r"<!--.*?-->", re.S)
_HEADER = {"?xml", "Level", "Camera", "Score", "ScenarioID", "Birds", "Bird", "Slingshot",
           "assetBundle", "GameObjects"}
_OBJECTS = {"Block", "Pig", "TNT", "Platform"}


class _Reader:
    """Attribute access for one tag that raises LevelError with file, line and element."""

    def __init__(self, source: str, line: int, element: str, attrs: dict[str, str]):
        self.source, self.line, self.element, self.attrs = source, line, element, attrs

    def error(self, problem: str) -> LevelError:
        return LevelError(self.source, self.line, self.element, problem)

    def text(self, key: str, default: str | None = None) -> str:
        if key in self.attrs:
            return self.attrs[key]
        if default is None:
            raise self.error(f"missing attribute {key!r}")
        return default

    def number(self, key: str, default: float | None = None) -> float:
        raw = self.attrs.get(key)
        if raw is None or (raw.strip() == "" and default is not None):
            if default is None:
                raise self.error(f"missing attribute {key!r} (a number)")
            return default
        try:
            value = float(raw.strip())
        except ValueError:
            raise self.error(f"attribute {key}={raw!r} is not a number") from None
        if not math.isfinite(value):
            raise self.error(f"attribute {key}={raw!r} is not a finite number")
        return value

    def integer(self, key: str, default: int | None = None) -> int:
        value = self.number(key, None if default is None else float(default))
        if value != int(value):
            raise self.error(f"attribute {key}={self.attrs[key]!r} is not an integer")
        return int(value)


def _decode(data: bytes, source: str) -> str:
    if data.startswith((b"\xff\xfe", b"\xfe\xff")):
        try:
            return data.decode("utf-16")
        except UnicodeDecodeError as exc:
            raise LevelError(source, None, None, f"not valid UTF-16 text: {exc}") from None
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise LevelError(source, None, None, f"not ASCII/UTF-8 text: {exc}") from None


def parse_level(text: str, source: str = "<string>") -> Level:
    """Parse level XML text into a :class:`Level`; ``source`` names it in error messages."""
    text = _COMMENT.sub(lambda m: re.sub(r"[^\n]", " ", m.group()), text)
    newlines = [i for i, ch in enumerate(text) if ch == "\n"]

    def line_of(pos: int) -> int:
        return bisect.bisect_right(newlines, pos - 1) + 1

    state = {"width": None, "camera": None, "sling": None, "high": None}
    birds: list[str] = []
    blocks: list[Block] = []
    pigs: list[Pig] = []
    tnts: list[TNT] = []
    platforms: list[Platform] = []
    seen_level = in_objects = objects_closed = level_closed = False
    pos = 0
    for m in _TAG.finditer(text):
        gap = text[pos:m.start()]
        if "<" in gap or ">" in gap:
            bad = pos + max(gap.find("<"), gap.find(">"))
            raise LevelError(source, line_of(bad), None, f"malformed tag near {gap.strip()[:40]!r}")
        pos = m.end()
        closing, name, body, _ = m.groups()
        line = line_of(m.start())
        if closing:
            if name == "GameObjects":
                in_objects, objects_closed = False, True
            elif name == "Level":
                level_closed = True
            continue
        if name.startswith("?"):
            continue
        attrs: dict[str, str] = {}
        rest = _ATTR.sub(" ", body).strip()
        if rest.endswith("?"):
            rest = rest[:-1].strip()
        if rest:
            raise LevelError(source, line, name, f"malformed attributes near {rest[:40]!r}")
        for key, v1, v2 in _ATTR.findall(body):
            attrs[key] = v1 if v1 or not v2 else v2
        r = _Reader(source, line, name, attrs)
        if level_closed:
            raise r.error("element after </Level>")
        if name == "Level":
            seen_level = True
            state["width"] = r.integer("width", 1)
            if state["width"] < 1:
                raise r.error(f"width must be >= 1, got {state['width']}")
        elif not seen_level:
            raise r.error("element before <Level>")
        elif in_objects:
            if name not in _OBJECTS:
                raise r.error(
                    f"unknown game object (expected one of {', '.join(sorted(_OBJECTS))})"
                )
            try:
                if name == "Block":
                    blocks.append(_block(r))
                elif name == "Pig":
                    pigs.append(Pig(r.text("type"), r.number("x"), r.number("y"),
                                    r.number("rotation", 0.0), line))
                elif name == "TNT":
                    tnts.append(TNT(r.number("x"), r.number("y"), r.number("rotation", 0.0), line))
                else:
                    platforms.append(Platform(r.number("x"), r.number("y"),
                                              r.number("rotation", 0.0), r.number("scaleX", 1.0),
                                              r.number("scaleY", 1.0), line))
            except ValueError as exc:
                if isinstance(exc, LevelError):
                    raise
                raise r.error(str(exc)) from None
        elif name == "Camera":
            try:
                state["camera"] = Camera(r.number("x"), r.number("y"), r.number("minWidth"),
                                         r.number("maxWidth"))
            except LevelError:
                raise
            except ValueError as exc:
                raise r.error(str(exc)) from None
        elif name == "Score":
            state["high"] = r.integer("highScore", 0)
        elif name == "Bird":
            bird = r.text("type")
            if bird not in BIRD_TYPES:
                raise r.error(
                    f"unknown bird type {bird!r} (expected one of {', '.join(BIRD_TYPES)})"
                )
            birds.append(bird)
        elif name == "Slingshot":
            state["sling"] = (r.number("x"), r.number("y"))
        elif name == "GameObjects":
            if objects_closed:
                raise r.error("a second <GameObjects> section")
            in_objects = True
        elif name in _HEADER:
            continue
        else:
            raise r.error("unknown element")
    tail = text[pos:]
    if "<" in tail:
        raise LevelError(source, line_of(pos + tail.find("<")), None,
                         f"truncated file: unterminated tag {tail.strip()[:40]!r}")
    if not seen_level:
        raise LevelError(source, None, "Level", "no <Level> element (not a level file?)")
    if not level_closed:
        last = line_of(len(text))
        raise LevelError(source, last, "Level", "truncated file: no closing </Level>")
    if not objects_closed:
        raise LevelError(source, line_of(len(text)), "GameObjects", "missing or unclosed section")
    for key, element in (("camera", "Camera"), ("sling", "Slingshot")):
        if state[key] is None:
            raise LevelError(source, None, element, "missing element")
    if not birds:
        raise LevelError(source, None, "Birds", "no <Bird> in the level")
    return Level(
        width=state["width"], camera=state["camera"], birds=tuple(birds),
        slingshot=state["sling"], blocks=tuple(blocks), pigs=tuple(pigs), tnt=tuple(tnts),
        platforms=tuple(platforms), high_score=state["high"], source=source,
    )


def _block(r: _Reader) -> Block:
    kind = r.text("type")
    if kind not in BLOCK_TYPES:
        raise r.error(f"unknown block type {kind!r} (expected one of {', '.join(BLOCK_TYPES)})")
    material = r.text("material").strip().lower()
    if material not in MATERIALS:
        raise r.error(
            f"unknown material {r.attrs['material']!r} (expected one of {', '.join(MATERIALS)})"
        )
    return Block(kind, material, r.number("x"), r.number("y"), r.number("rotation", 0.0), r.line)


def load_level(path: str | Path) -> Level:
    """Read one level file; raises :class:`LevelError` (also for an unreadable file)."""
    path = Path(path)
    try:
        data = path.read_bytes()
    except OSError as exc:
        raise LevelError(str(path), None, None, f"cannot read: {exc.strerror or exc}") from None
    return parse_level(_decode(data, str(path)), source=str(path))


def load_levels(paths: Iterable[str | Path] | str | Path) -> list[Level]:
    """Read level files and folders (a folder gives its ``*.xml`` sorted by name), in order."""
    if isinstance(paths, str | Path):
        paths = [paths]
    levels: list[Level] = []
    for item in paths:
        item = Path(item)
        if item.is_dir():
            files = sorted(item.glob("*.xml"), key=lambda p: p.name)
            if not files:
                raise LevelError(str(item), None, None, "folder holds no *.xml level files")
            levels.extend(load_level(f) for f in files)
        else:
            levels.append(load_level(item))
    return levels


def bundled_level_paths() -> list[Path]:
    """The project's own levels: ``fixtures/levels/*.xml`` of the repository, sorted by name."""
    folder = Path(__file__).resolve().parents[1] / "fixtures" / "levels"
    return sorted(folder.glob("*.xml"), key=lambda p: p.name)
