"""Science Birds level files: a tolerant reader and the frozen :class:`Level` it builds.

Frame: world units, origin at the level centre, y up; the ground surface is at y = −3.5.
Rotations are degrees counter-clockwise (Unity Euler z), as in the files; ``scaleX`` /
``scaleY`` scale an object in its own frame before the rotation, a negative one mirroring it
(Unity's transform).

The files are not well-formed XML (science-birds.md §1.1): they claim ``encoding="utf-16"`` but
are ASCII, leave ``<Camera>``, ``<Score>`` and ``<Slingshot>`` unclosed and write ``width ="2"``.
Like Unity's forward-only reader we scan the tags with a regular expression and ignore closing
tags. The scan takes linear time on any input (possessive quantifiers, comments found with
``str.find``) and files above :data:`MAX_LEVEL_BYTES` are refused.

Any problem (unknown element, material typo, bad or absurd number, missing attribute, truncated
file) raises :class:`LevelError` naming the file, line and element; a half-built level is never
returned. What a real level may hold that the simulator does not model (SAIL-ON novelty
elements such as ``<ExternalAgent>``, attributes it does not use) is kept in
:attr:`Level.ignored` and reported by :func:`load_level` in one log line.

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
import logging
import math
import re
from collections.abc import Iterable
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path

__all__ = [
    "BIRD_TYPES",
    "BLOCK_TYPES",
    "MATERIALS",
    "MAX_LEVEL_BYTES",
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

log = logging.getLogger(__name__)

BIRD_TYPES = ("BirdRed", "BirdBlue", "BirdYellow", "BirdBlack", "BirdWhite")
PIG_TYPES = ("BasicSmall", "BasicMedium", "BasicBig")
BLOCK_TYPES = (
    "Circle", "CircleSmall", "RectBig", "RectFat", "RectMedium", "RectSmall", "RectTiny",
    "SquareHole", "SquareSmall", "SquareTiny", "Triangle", "TriangleHole",
)
MATERIALS = ("wood", "ice", "stone")
#: World units covered by one landscape tile; the level is ``width`` tiles wide.
SCREEN_WIDTH_UNITS = 17.5
#: The largest level file read (bytes); real levels are a few kB to 60 kB.
MAX_LEVEL_BYTES = 2 * 1024 * 1024
#: Sane bounds (world units): positions within this of the origin, level width in tiles,
#: camera widths, and the magnitude of a scale factor.
COORD_LIMIT = 1000.0
MAX_WIDTH_TILES = 100
CAMERA_WIDTH_RANGE = (1.0, 1000.0)
SCALE_RANGE = (1e-3, 100.0)
MAX_ROTATION_DEG = 1e6


class LevelError(ValueError):
    """A level file that cannot be read; the message names the file, line and element."""

    def __init__(self, source: str, line: int | None, element: str | None, problem: str):
        self.source, self.line, self.element, self.problem = source, line, element, problem
        where = source if line is None else f"{source}:{line}"
        what = f" <{element}>" if element else ""
        super().__init__(f"{where}:{what} {problem}")


def _check_finite(name: str, value: float, limit: float = COORD_LIMIT) -> None:
    if not math.isfinite(value):
        raise ValueError(f"{name} must be finite, got {value!r}")
    if abs(value) > limit:
        raise ValueError(f"{name} must be within ±{limit:g}, got {value!r}")


def _check_finite_fields(obj: object, *names: str) -> None:
    """Every named attribute of ``obj`` is a finite number within :data:`COORD_LIMIT`."""
    for name in names:
        _check_finite(name, getattr(obj, name))


def _check_rotation(value: float) -> None:
    _check_finite("rotation", value, MAX_ROTATION_DEG)


def _check_scales(sx: float, sy: float) -> None:
    lo, hi = SCALE_RANGE
    for name, v in (("scaleX", sx), ("scaleY", sy)):
        if not (math.isfinite(v) and lo <= abs(v) <= hi):
            raise ValueError(f"{name} must be ±{lo:g} to ±{hi:g} (negative mirrors), got {v!r}")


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
        lo, hi = CAMERA_WIDTH_RANGE
        if not lo <= self.min_width <= self.max_width <= hi:
            raise ValueError(
                f"camera widths must satisfy {lo:g} <= minWidth <= maxWidth <= {hi:g} units, "
                f"got {self.min_width!r} and {self.max_width!r}"
            )


@dataclass(frozen=True)
class Block:
    """A block: ``type`` in :data:`BLOCK_TYPES`, ``material`` in :data:`MATERIALS`, centre
    (x, y) world units, ``rotation`` degrees CCW, ``scale_x``/``scale_y`` (negative mirrors);
    ``line`` is where it stands in the file."""

    type: str
    material: str
    x: float
    y: float
    rotation: float = 0.0
    line: int = 0
    scale_x: float = 1.0
    scale_y: float = 1.0

    def __post_init__(self) -> None:
        _check_one_of("block type", self.type, BLOCK_TYPES)
        _check_one_of("material", self.material, MATERIALS)
        _check_finite_fields(self, "x", "y")
        _check_rotation(self.rotation)
        _check_scales(self.scale_x, self.scale_y)


@dataclass(frozen=True)
class Pig:
    """A pig: ``type`` in :data:`PIG_TYPES`, centre (x, y) world units, rotation degrees CCW,
    scales as :class:`Block`."""

    type: str
    x: float
    y: float
    rotation: float = 0.0
    line: int = 0
    scale_x: float = 1.0
    scale_y: float = 1.0

    def __post_init__(self) -> None:
        _check_one_of("pig type", self.type, PIG_TYPES)
        _check_finite_fields(self, "x", "y")
        _check_rotation(self.rotation)
        _check_scales(self.scale_x, self.scale_y)


@dataclass(frozen=True)
class TNT:
    """A TNT box: centre (x, y) world units, rotation degrees CCW, scales as :class:`Block`."""

    x: float
    y: float
    rotation: float = 0.0
    line: int = 0
    scale_x: float = 1.0
    scale_y: float = 1.0

    def __post_init__(self) -> None:
        _check_finite_fields(self, "x", "y")
        _check_rotation(self.rotation)
        _check_scales(self.scale_x, self.scale_y)


@dataclass(frozen=True)
class Platform:
    """An immovable platform: a 0.64-unit square scaled by (scale_x, scale_y) (negative
    mirrors), centre (x, y) world units, rotation degrees CCW."""

    x: float
    y: float
    rotation: float = 0.0
    scale_x: float = 1.0
    scale_y: float = 1.0
    line: int = 0

    def __post_init__(self) -> None:
        _check_finite_fields(self, "x", "y")
        _check_rotation(self.rotation)
        _check_scales(self.scale_x, self.scale_y)


@dataclass(frozen=True)
class Level:
    """One Science Birds level (world units, y up; see the module docstring).

    ``width`` is the number of 17.5-unit landscape tiles; ``birds`` the bird types in shooting
    order; ``slingshot`` the sling position (x, y); ``high_score`` the ``<Score highScore>``
    value or None; ``source`` the file it came from; ``ignored`` one note per element or
    attribute of the file that the simulator does not model.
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
    ignored: tuple[str, ...] = field(default=(), compare=False)

    def __post_init__(self) -> None:
        if not 1 <= self.width <= MAX_WIDTH_TILES:
            raise ValueError(f"level width must be 1 to {MAX_WIDTH_TILES}, got {self.width}")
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


# Possessive quantifiers (Python 3.11) keep every scan linear: nothing is retried.
_TAG = re.compile(r"<\s*+(/)?\s*+([A-Za-z_?][\w.:-]*+)([^<>]*+)>")
_ATTR = re.compile(r"""(?<![\w.:-])([A-Za-z_][\w.:-]*+)\s*+=\s*+(?:"([^"]*+)"|'([^']*+)')""")
_HEADER = {"?xml", "Level", "Camera", "Score", "ScenarioID", "Birds", "Bird", "Slingshot",
           "assetBundle", "GameObjects"}
_OBJECTS = {"Block", "Pig", "TNT", "Platform"}
#: Game objects of the SAIL-ON novelty builds that the simulator does not model.
_NOT_SIMULATED = {"ExternalAgent", "Novelty"}
#: The attributes each element may carry (anything else is noted as ignored).
_KNOWN_ATTRS: dict[str, set[str]] = {
    "Level": {"width"}, "Camera": {"x", "y", "minWidth", "maxWidth"},
    "Score": {"highScore"}, "ScenarioID": {"scenarioID"}, "Birds": set(), "Bird": {"type"},
    "Slingshot": {"x", "y"}, "assetBundle": {"path"}, "GameObjects": set(),
    **{k: {"type", "material", "x", "y", "rotation", "scaleX", "scaleY"} for k in _OBJECTS},
}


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
            raise self.error(f"attribute {key}={raw[:40]!r} is not a number") from None
        if not math.isfinite(value):
            raise self.error(f"attribute {key}={raw[:40]!r} is not a finite number")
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


def _blank_comments(text: str, source: str, line_of) -> str:
    """``text`` with every ``<!-- … -->`` replaced by spaces (newlines kept), in linear time."""
    out: list[str] = []
    pos = 0
    while True:
        start = text.find("<!--", pos)
        if start < 0:
            out.append(text[pos:])
            return "".join(out)
        end = text.find("-->", start + 4)
        if end < 0:
            raise LevelError(source, line_of(start), None, "truncated file: unclosed <!-- comment")
        out.append(text[pos:start])
        out.append(re.sub(r"[^\n]", " ", text[start:end + 3]))
        pos = end + 3


@dataclass
class _State:
    """What the scan has read so far (internal)."""

    width: int | None = None
    camera: Camera | None = None
    sling: tuple[float, float] | None = None
    high: int | None = None
    birds: list[str] = field(default_factory=list)
    blocks: list[Block] = field(default_factory=list)
    pigs: list[Pig] = field(default_factory=list)
    tnts: list[TNT] = field(default_factory=list)
    platforms: list[Platform] = field(default_factory=list)
    ignored: list[str] = field(default_factory=list)
    seen_level: bool = False
    in_objects: bool = False
    objects_closed: bool = False
    level_closed: bool = False


def _attributes(body: str, source: str, line: int, name: str) -> dict[str, str]:
    body = body.strip()
    if body.endswith("/"):
        body = body[:-1]
    rest = _ATTR.sub(" ", body).strip()
    if rest.endswith("?"):
        rest = rest[:-1].strip()
    if rest:
        raise LevelError(source, line, name, f"malformed attributes near {rest[:40]!r}")
    return {key: (v1 if v1 or not v2 else v2) for key, v1, v2 in _ATTR.findall(body)}


def _game_object(st: _State, r: _Reader) -> None:
    name = r.element
    if name in _NOT_SIMULATED:
        st.ignored.append(f"line {r.line}: <{name}> (a novelty object) is not simulated")
        return
    if name not in _OBJECTS:
        raise r.error(f"unknown game object (expected one of {', '.join(sorted(_OBJECTS))})")
    scales = (r.number("scaleX", 1.0), r.number("scaleY", 1.0))
    rot = r.number("rotation", 0.0)
    try:
        if name == "Block":
            st.blocks.append(_block(r, rot, scales))
        elif name == "Pig":
            st.pigs.append(Pig(r.text("type"), r.number("x"), r.number("y"), rot, r.line,
                               *scales))
        elif name == "TNT":
            st.tnts.append(TNT(r.number("x"), r.number("y"), rot, r.line, *scales))
        else:
            st.platforms.append(Platform(r.number("x"), r.number("y"), rot, *scales, r.line))
    except LevelError:
        raise
    except ValueError as exc:
        raise r.error(str(exc)) from None


def _header(st: _State, r: _Reader) -> None:
    name = r.element
    if name == "Camera":
        try:
            st.camera = Camera(r.number("x"), r.number("y"), r.number("minWidth"),
                               r.number("maxWidth"))
        except LevelError:
            raise
        except ValueError as exc:
            raise r.error(str(exc)) from None
    elif name == "Score":
        st.high = r.integer("highScore", 0)
    elif name == "Bird":
        bird = r.text("type")
        if bird not in BIRD_TYPES:
            raise r.error(f"unknown bird type {bird!r} (expected one of {', '.join(BIRD_TYPES)})")
        st.birds.append(bird)
    elif name == "Slingshot":
        try:
            sling = (r.number("x"), r.number("y"))
            for v in sling:
                _check_finite("Slingshot x/y", v)
        except LevelError:
            raise
        except ValueError as exc:
            raise r.error(str(exc)) from None
        st.sling = sling
    elif name == "GameObjects":
        if st.objects_closed:
            raise r.error("a second <GameObjects> section")
        st.in_objects = True
    elif name not in _HEADER:
        raise r.error("unknown element")


def _element(st: _State, r: _Reader) -> None:
    """One opening tag (name and attributes read) of the scan."""
    if st.level_closed:
        raise r.error("element after </Level>")
    unknown = sorted(set(r.attrs) - _KNOWN_ATTRS.get(r.element, set(r.attrs)))
    if unknown and r.element not in _NOT_SIMULATED:
        st.ignored.append(f"line {r.line}: <{r.element}> attribute(s) {', '.join(unknown)} "
                          "not simulated")
    if r.element == "Level":
        st.seen_level = True
        st.width = r.integer("width", 1)
        if not 1 <= st.width <= MAX_WIDTH_TILES:
            raise r.error(f"width must be 1 to {MAX_WIDTH_TILES} tiles, got {st.width}")
    elif not st.seen_level:
        raise r.error("element before <Level>")
    elif st.in_objects:
        _game_object(st, r)
    else:
        _header(st, r)


def _finish(st: _State, source: str, last_line: int) -> Level:
    if not st.seen_level:
        raise LevelError(source, None, "Level", "no <Level> element (not a level file?)")
    if not st.level_closed:
        raise LevelError(source, last_line, "Level", "truncated file: no closing </Level>")
    if not st.objects_closed:
        raise LevelError(source, last_line, "GameObjects", "missing or unclosed section")
    if st.camera is None:
        raise LevelError(source, None, "Camera", "missing element")
    if st.sling is None:
        raise LevelError(source, None, "Slingshot", "missing element")
    if not st.birds:
        raise LevelError(source, None, "Birds", "no <Bird> in the level")
    return Level(
        width=st.width or 1, camera=st.camera, birds=tuple(st.birds), slingshot=st.sling,
        blocks=tuple(st.blocks), pigs=tuple(st.pigs), tnt=tuple(st.tnts),
        platforms=tuple(st.platforms), high_score=st.high, source=source,
        ignored=tuple(st.ignored),
    )


def parse_level(text: str, source: str = "<string>") -> Level:
    """Parse level XML text into a :class:`Level`; ``source`` names it in error messages."""
    if len(text) > MAX_LEVEL_BYTES:
        raise LevelError(source, None, None, f"{len(text)} characters: more than a level may "
                         f"hold ({MAX_LEVEL_BYTES} bytes)")
    newlines = [i for i, ch in enumerate(text) if ch == "\n"]

    def line_of(pos: int) -> int:
        return bisect.bisect_right(newlines, pos - 1) + 1

    text = _blank_comments(text, source, line_of)
    st = _State()
    pos = 0
    for m in _TAG.finditer(text):
        gap = text[pos:m.start()]
        if "<" in gap or ">" in gap:
            bad = pos + max(gap.find("<"), gap.find(">"))
            raise LevelError(source, line_of(bad), None, f"malformed tag near {gap.strip()[:40]!r}")
        pos = m.end()
        closing, name, body = m.groups()
        if closing:
            if name == "GameObjects":
                st.in_objects, st.objects_closed = False, True
            elif name == "Level":
                st.level_closed = True
            continue
        if name.startswith("?"):
            continue
        line = line_of(m.start())
        _element(st, _Reader(source, line, name, _attributes(body, source, line, name)))
    tail = text[pos:]
    if "<" in tail or ">" in tail:
        bad = pos + max(tail.find("<"), tail.find(">"))
        raise LevelError(source, line_of(bad), None,
                         f"truncated file: unterminated tag {tail.strip()[:40]!r}")
    return _finish(st, source, line_of(len(text)))


def _block(r: _Reader, rotation: float, scales: tuple[float, float]) -> Block:
    kind = r.text("type")
    if kind not in BLOCK_TYPES:
        raise r.error(f"unknown block type {kind!r} (expected one of {', '.join(BLOCK_TYPES)})")
    material = r.text("material").strip().lower()
    if material not in MATERIALS:
        raise r.error(
            f"unknown material {r.attrs['material']!r} (expected one of {', '.join(MATERIALS)})"
        )
    return Block(kind, material, r.number("x"), r.number("y"), rotation, r.line, *scales)


def load_level(path: str | Path) -> Level:
    """Read one level file; raises :class:`LevelError` (also for an unreadable or oversized
    file). What the file holds that is not simulated is logged in one warning line."""
    path = Path(path)
    try:
        size = path.stat().st_size
        if size > MAX_LEVEL_BYTES:
            raise LevelError(str(path), None, None, f"{size} bytes: more than a level may hold "
                             f"({MAX_LEVEL_BYTES} bytes)")
        data = path.read_bytes()
    except OSError as exc:
        raise LevelError(str(path), None, None, f"cannot read: {exc.strerror or exc}") from None
    level = parse_level(_decode(data, str(path)), source=str(path))
    if level.ignored:
        log.warning("%s: not simulated: %s", path, "; ".join(level.ignored[:5])
                    + (f"; … {len(level.ignored) - 5} more" if len(level.ignored) > 5 else ""))
    return level


def load_levels(paths: Iterable[str | Path] | str | Path) -> list[Level]:
    """Read level files and folders (a folder gives its ``*.xml`` sorted by name), in order."""
    items = [paths] if isinstance(paths, str | Path) else list(paths)
    levels: list[Level] = []
    for entry in items:
        item = Path(entry)
        if item.is_dir():
            files = sorted(item.glob("*.xml"), key=lambda p: p.name)
            if not files:
                raise LevelError(str(item), None, None, "folder holds no *.xml level files")
            levels.extend(load_level(f) for f in files)
        else:
            levels.append(load_level(item))
    return levels


#: Where the bundled levels live inside the package.
BUNDLED_LEVELS = ("simulator", "data", "levels")


def bundled_level_paths() -> list[Path]:
    """The project's own levels (package data ``simulator/data/levels/*.xml``, found through
    the package, also in a non-editable install), sorted by name."""
    folder = resources.files(BUNDLED_LEVELS[0]).joinpath(*BUNDLED_LEVELS[1:])
    return sorted((Path(str(p)) for p in folder.iterdir() if p.name.endswith(".xml")),
                  key=lambda p: p.name)
