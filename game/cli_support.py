"""The conventions every ``cornershot`` sub-command follows (``docs/cli.md``).

The lowest layer, so that every area's command module may import it; it imports only the
standard library (tqdm inside :func:`progress`).

- **Errors** are one line on stderr, ``cornershot <cmd>: <what> (<what was expected>)``; a
  handler raises :class:`UsageError` (bad input, exit 2) or :class:`RunFailed` (the run failed,
  exit 1) and the collector (``cornershot/cli.py``) prints the line. argparse's own errors go
  through :class:`Parser`, which prints the same one line (no usage block).
- **Exit codes**: :data:`EXIT_OK` 0, :data:`EXIT_FAILED` 1, :data:`EXIT_USAGE` 2; ``play`` has
  more (``agent.config.EXIT_CODES``), 130 after Ctrl-C.
- **Common flags** on every sub-command: ``-v/--verbose`` (twice: debug), ``-q/--quiet``
  (errors only, no progress bars), ``--log-file FILE`` (:func:`add_common_flags`,
  :func:`configure_logging`).
- **Help** shows every flag's default (:class:`HelpFormatter`).
- **Progress bars** (:func:`progress`) go to stderr, off with ``-q`` or when stderr is not a
  terminal.
- **Old flag spellings** stay as hidden aliases that say they are deprecated
  (:func:`add_alias`).
- **Where the shared data is**: :func:`shared_path` (``$CORNERSHOT_SHARED``, else ``../shared``
  beside the source tree).
"""

from __future__ import annotations

import argparse
import logging
import math
import os
import sys
import tempfile
from collections.abc import Callable, Iterable, Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import IO, Any, NoReturn, TypeVar

#: Exit codes of every command (``docs/cli.md``; ``play`` adds ``agent.config.EXIT_CODES``):
#: done, the run failed, bad input.
EXIT_OK, EXIT_FAILED, EXIT_USAGE = 0, 1, 2
#: The launch models' names, spelled out so that parsers need not import ``game.launch``
#: (numpy; 60–90 ms at start-up); ``tests/test_cli_conventions.py`` checks they agree.
LAUNCH_MODELS = ("aibirds2014", "sciencebirds")
#: The name of the environment variable that points at the shared data folder.
SHARED_ENV = "CORNERSHOT_SHARED"

T = TypeVar("T")

_BARS: list[Any] = []  # the progress bars showing now (log lines go above them)
_QUIET = [False]  # -q: no bars, no show_info
_LOUD: dict[str, int] = {}  # loggers whose INFO stderr shows (show_info) → their old level


class CommandError(Exception):
    """A command ends with one line ``cornershot <cmd>: <what> (<expected>)`` and ``code``.

    >>> str(UsageError("--port: got 99999", "expected a TCP port 0-65535"))
    '--port: got 99999 (expected a TCP port 0-65535)'
    """

    code = EXIT_FAILED

    def __init__(self, what: str, expected: str | None = None) -> None:
        super().__init__(f"{what} ({expected})" if expected else what)


class UsageError(CommandError):
    """Bad input (a flag, an input that is missing, an output that cannot be written): exit 2."""

    code = EXIT_USAGE


class RunFailed(CommandError):
    """The run itself failed, not its input: exit 1."""

    code = EXIT_FAILED


def error_line(prog: str, message: str) -> str:
    """The one error line: ``cornershot <cmd>: message``.

    >>> error_line("cornershot serve", "--port: got 99999 (expected 0-65535)")
    'cornershot serve: --port: got 99999 (expected 0-65535)'
    """
    return f"{prog}: {message}"


def say(prog: str, message: str, stream: IO[str] | None = None) -> None:
    """One status line on stderr (or ``stream``), prefixed like errors; with a progress bar
    running it is written above the bar."""
    line = error_line(prog, message)
    if _BARS:
        from tqdm import tqdm

        tqdm.write(line, file=stream or sys.stderr)
    else:
        print(line, file=stream or sys.stderr, flush=True)


# ------------------------------------------------------------------------------ the parser
class HelpFormatter(argparse.HelpFormatter):
    """argparse's formatter, adding ``(default: X)`` to every option whose help does not say
    its default already (and that has a default worth saying)."""

    def _get_help_string(self, action: argparse.Action) -> str | None:
        text = action.help or ""
        default = action.default
        if (
            "default" in text.lower()
            or not action.option_strings
            or default is None or default is False or default is argparse.SUPPRESS
            or action.nargs == 0
        ):
            return text
        shown = ",".join(map(str, default)) if isinstance(default, tuple | list) else default
        if text.rstrip().endswith(f"({shown})"):  # "(200)": said already
            return text
        return f"{text} (default: {str(shown).replace('%', '%%')})"


class Parser(argparse.ArgumentParser):
    """An ``ArgumentParser`` whose usage errors are one line on stderr and exit 2, whose help
    shows the defaults, and whose sub-parsers are of the same kind."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        kwargs.setdefault("formatter_class", HelpFormatter)
        super().__init__(*args, **kwargs)

    def error(self, message: str) -> NoReturn:
        message = message.removeprefix("argument ")
        if not message.endswith(")"):  # a message that does not say what was expected
            message += f" (see {self.prog} --help)"
        self.exit(EXIT_USAGE, error_line(self.prog, message) + "\n")


# ------------------------------------------------------------------------------ common flags
def add_common_flags(parser: argparse.ArgumentParser, *, top: bool = False) -> None:
    """``-v/--verbose``, ``-q/--quiet`` and ``--log-file FILE``. On sub-commands they default
    to ``SUPPRESS`` so that ``cornershot -v play`` and ``cornershot play -v`` both work."""
    keep = {} if top else {"default": argparse.SUPPRESS}
    group = parser.add_argument_group("output")
    group.add_argument("-v", "--verbose", action="count", help="more log output (-vv: debug)",
                       **({"default": 0} if top else keep))
    group.add_argument("-q", "--quiet", action="store_true",
                       help="only errors on stderr; no progress bars",
                       **({"default": False} if top else keep))
    group.add_argument("--log-file", metavar="FILE",
                       help="also write the log (INFO and up; -vv: DEBUG) to FILE",
                       **({"default": None} if top else keep))


def configure_logging(verbose: int = 0, quiet: bool = False, log_file: str | None = None,
                      *, prog: str = "cornershot") -> None:
    """The root logger: stderr at WARNING (``-v`` INFO, ``-vv`` DEBUG, ``-q`` ERROR), lines
    ``cornershot <cmd>: warning: …`` (with ``-v``: time and logger name too); ``log_file``
    gets INFO and up (DEBUG with ``-vv``) with times. Raises :class:`UsageError` when the log
    file cannot be opened."""
    reset_logging()
    root = logging.getLogger()
    level = logging.ERROR if quiet else logging.WARNING - 10 * min(verbose, 2)
    stderr = _BarSafeHandler(level)
    stderr.setFormatter(_ShortFormatter(prog) if verbose == 0 else
                        logging.Formatter("%(asctime)s %(levelname)s %(name)s: %(message)s",
                                          "%H:%M:%S"))
    handlers: list[logging.Handler] = [stderr]
    if log_file:
        try:
            fh = logging.FileHandler(log_file, encoding="utf-8")
        except OSError as exc:
            raise UsageError(f"--log-file: cannot open {log_file}: {exc.strerror or exc}",
                             "expected a writable file") from None
        fh.setLevel(logging.DEBUG if verbose >= 2 else logging.INFO)
        fh.setFormatter(logging.Formatter("%(asctime)s %(levelname)s %(name)s: %(message)s"))
        handlers.append(fh)
    for handler in handlers:
        handler._cornershot = True  # type: ignore[attr-defined]  # ours, replaced on the next call
        root.addHandler(handler)
    root.setLevel(min(h.level for h in handlers))
    _QUIET[0] = quiet


def show_info(name: str) -> None:
    """Show logger ``name``'s INFO lines on stderr even without ``-v`` (a server's
    connections, the agent's reconnect attempts); not with ``-q``. Until
    :func:`reset_logging`."""
    if _QUIET[0] or name in _LOUD:
        return
    logger = logging.getLogger(name)
    _LOUD[name] = logger.level
    if logger.getEffectiveLevel() > logging.INFO:
        logger.setLevel(logging.INFO)


def reset_logging() -> None:
    """Undo :func:`configure_logging` and :func:`show_info` (in-process callers, tests)."""
    root = logging.getLogger()
    for handler in list(root.handlers):
        if getattr(handler, "_cornershot", False):
            root.removeHandler(handler)
            handler.close()
    for name, level in _LOUD.items():
        logging.getLogger(name).setLevel(level)
    _LOUD.clear()
    _QUIET[0] = False


def _loud(name: str) -> bool:
    return any(name == n or name.startswith(n + ".") for n in _LOUD)


class _ShortFormatter(logging.Formatter):
    """``cornershot <cmd>: warning: message``: log lines read like the error lines."""

    def __init__(self, prog: str) -> None:
        super().__init__()
        self.prog = prog

    def format(self, record: logging.LogRecord) -> str:
        text = f"{self.prog}: {record.levelname.lower()}: {record.getMessage()}"
        if record.exc_info:
            text += "\n" + self.formatException(record.exc_info)
        return text


class _BarSafeHandler(logging.StreamHandler):
    """stderr at ``threshold`` (INFO for the loggers of :func:`show_info`), written above a
    running progress bar (``tqdm.write``) so the bar stays whole. Looks ``sys.stderr`` up at
    each record (pytest's capsys replaces it)."""

    def __init__(self, threshold: int) -> None:
        super().__init__(sys.stderr)
        self.threshold = threshold

    def filter(self, record: logging.LogRecord) -> bool:
        if record.levelno < self.threshold and not (
                record.levelno >= logging.INFO and _loud(record.name)):
            return False
        return bool(super().filter(record))

    def emit(self, record: logging.LogRecord) -> None:
        self.stream = sys.stderr
        if not _BARS:
            super().emit(record)
            return
        try:
            from tqdm import tqdm

            tqdm.write(self.format(record), file=sys.stderr)
        except Exception:  # a log line must never end the run
            self.handleError(record)


# ------------------------------------------------------------------------------ progress


def bars_enabled(stream: IO[str] | None = None) -> bool:
    """Whether :func:`progress` shows a bar: not ``-q`` and stderr is a terminal."""
    stream = stream or sys.stderr
    return not _QUIET[0] and bool(getattr(stream, "isatty", lambda: False)())


@contextmanager
def progress(total: int | None = None, *, desc: str, unit: str = "it") -> Iterator[Any]:
    """A tqdm bar on stderr (``leave=False``), or a silent stand-in when bars are off
    (:func:`bars_enabled`); either has ``update(n)``, ``set_postfix(**kw)`` and ``n``."""
    if not bars_enabled():
        yield _NoBar()
        return
    # tqdm is imported here (and in say, _Handler.emit), not at the top: 4 ms measured, 5 % of
    # the start-up of every command, most of which never show a bar
    from tqdm import tqdm

    with tqdm(total=total, desc=desc, unit=unit, file=sys.stderr, leave=False,
              dynamic_ncols=True) as bar:
        _BARS.append(bar)
        try:
            yield bar
        finally:
            _BARS.remove(bar)


def track(items: Iterable[T], *, desc: str, total: int | None = None, unit: str = "it"
          ) -> Iterator[T]:
    """``items`` with a progress bar (:func:`progress`); the bar's total from ``len(items)``
    when ``total`` is not given and ``items`` has a length."""
    if total is None and isinstance(items, Sequence):
        total = len(items)
    with progress(total, desc=desc, unit=unit) as bar:
        for item in items:
            yield item
            bar.update(1)


class _NoBar:
    """What :func:`progress` yields when bars are off: counts, shows nothing."""

    n = 0

    def update(self, n: int = 1) -> None:
        self.n += n

    def set_postfix(self, *args: Any, **kwargs: Any) -> None:
        pass

    def set_description(self, *args: Any, **kwargs: Any) -> None:
        pass


# ------------------------------------------------------------------------------ aliases
def add_alias(parser: argparse.ArgumentParser, old: str, new: str, *,
              nargs: int | str | None = None, const: Any = None,
              type: Callable[[str], Any] | None = None, dest: str | None = None) -> None:
    """A hidden old spelling ``old`` of the flag ``new``: it stores into ``new``'s destination
    (``dest``, default from ``new``'s name) and says on stderr that it is deprecated.
    ``nargs=0`` for a switch (stores ``const``)."""
    dest = dest or new.lstrip("-").replace("-", "_")
    kwargs: dict[str, Any] = {"dest": dest, "help": argparse.SUPPRESS, "new": new}
    if nargs == 0:
        kwargs.update(nargs=0, const=True if const is None else const)
    else:
        kwargs.update(nargs=nargs, type=type)
    parser.add_argument(old, action=_Deprecated, default=argparse.SUPPRESS, **kwargs)


class _Deprecated(argparse.Action):
    def __init__(self, option_strings: list[str], dest: str, new: str, const: Any = None,
                 **kwargs: Any) -> None:
        self.new = new
        super().__init__(option_strings, dest, const=const, **kwargs)

    def __call__(self, parser: argparse.ArgumentParser, namespace: argparse.Namespace,
                 values: Any, option_string: str | None = None) -> None:
        print(error_line(parser.prog, f"{option_string} is deprecated; use {self.new}"),
              file=sys.stderr)
        setattr(namespace, self.dest, self.const if self.nargs == 0 else values)


# ------------------------------------------------------------------------------ value types
def number_type(kind: Callable[[str], float], *, lo: float | None = None,
                hi: float | None = None, lo_open: bool = False, what: str = "a number",
                note: str = "") -> Callable[[str], Any]:
    """An argparse ``type`` for a finite number in ``[lo, hi]`` (``(lo, hi]`` with
    ``lo_open``); the error says what came and what was expected (``note`` added to it).

    >>> seconds = number_type(float, lo=0, lo_open=True, what="seconds")
    >>> seconds("2.5")
    2.5
    >>> seconds("0")
    Traceback (most recent call last):
    ...
    argparse.ArgumentTypeError: got 0 (expected seconds > 0)
    >>> number_type(int, lo=0, hi=65535, what="a TCP port", note="0 = any free port")("7e9")
    Traceback (most recent call last):
    ...
    argparse.ArgumentTypeError: got '7e9' (expected a TCP port 0-65535; 0 = any free port)
    """
    if lo is not None and hi is not None and not lo_open:
        bounds = f" {lo:g}-{hi:g}"
    else:
        parts = ([f"> {lo:g}" if lo_open else f">= {lo:g}"] if lo is not None else []) + (
            [f"<= {hi:g}"] if hi is not None else [])
        bounds = f" {' and '.join(parts)}" if parts else ""
    expected = f"expected {what}{bounds}" + (f"; {note}" if note else "")

    def parse(text: str) -> Any:
        try:
            value = kind(text)
        except (ValueError, OverflowError):
            raise argparse.ArgumentTypeError(f"got {text!r} ({expected})") from None
        bad = (not math.isfinite(value) or (lo is not None and (value <= lo if lo_open
                                                                 else value < lo))
               or (hi is not None and value > hi))
        if bad:
            raise argparse.ArgumentTypeError(f"got {text} ({expected})")
        return value

    parse.__name__ = what  # argparse names the type in some messages
    return parse


#: Common value types.
seconds = number_type(float, lo=0, lo_open=True, what="seconds")
seconds_or_zero = number_type(float, lo=0, what="seconds")
count = number_type(int, lo=1, what="a whole number")
count_or_zero = number_type(int, lo=0, what="a whole number")
port = number_type(int, lo=0, hi=65535, what="a TCP port", note="0 = any free port")
seed = number_type(int, lo=0, hi=2**32 - 1, what="a seed")


#: The screenshot sides the simulator renders (the games use 840×480 and 640×480).
MIN_SIDE, MAX_SIDE = 16, 4096


def screen_size(text: str) -> tuple[int, int]:
    """``--size``: ``"640x480"`` (or ``640×480``) → ``(640, 480)``, sides 16–4096 px.

    >>> screen_size("640x480"), screen_size("840×480")
    ((640, 480), (840, 480))
    >>> screen_size("640by480")
    Traceback (most recent call last):
    ...
    argparse.ArgumentTypeError: got '640by480' (expected WxH such as 840x480 or 640x480)
    """
    parts = text.lower().replace("×", "x").split("x")
    try:
        w, h = (int(v) for v in parts)
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"got {text!r} (expected WxH such as 840x480 or 640x480)") from None
    if not (MIN_SIDE <= w <= MAX_SIDE and MIN_SIDE <= h <= MAX_SIDE):
        raise argparse.ArgumentTypeError(
            f"got {w}x{h} (expected sides {MIN_SIDE}-{MAX_SIDE} px)")
    return w, h


def add_seed(parser: argparse.ArgumentParser, what: str, default: int = 0) -> None:
    """``--seed N``: the seed of ``what`` (the outputs record it)."""
    parser.add_argument("--seed", type=seed, default=default, metavar="N",
                        help=f"seed of {what}; recorded in the outputs (default %(default)s)")


# ------------------------------------------------------------------------------ files
def input_file(path: str | Path, flag: str) -> Path:
    """``path`` when it is a readable file, else :class:`UsageError` naming ``flag``."""
    p = Path(path)
    if not p.is_file():
        why = "is a folder" if p.is_dir() else "does not exist"
        raise UsageError(f"{flag}: {p} {why}", "expected a file")
    if not os.access(p, os.R_OK):
        raise UsageError(f"{flag}: {p} cannot be read", "expected a readable file")
    return p


def input_dir(path: str | Path, flag: str) -> Path:
    """``path`` when it is a folder, else :class:`UsageError` naming ``flag``."""
    p = Path(path)
    if not p.is_dir():
        why = "is a file" if p.exists() else "does not exist"
        raise UsageError(f"{flag}: {p} {why}", "expected a folder")
    return p


def output_file(path: str | Path, flag: str) -> Path:
    """``path`` as a file the command may write: its folder is created and the file opened
    for appending once (a new one removed again), so that an unwritable place is bad input
    before any work is done; :class:`UsageError` naming ``flag`` otherwise."""
    p = Path(path)
    if p.is_dir():
        raise UsageError(f"{flag}: {p} is a folder", "expected a file name")
    _make_dir(p.parent, flag, f"the folder of {p}")
    existed = p.exists()
    try:
        with p.open("ab"):
            pass
    except OSError as exc:
        raise UsageError(f"{flag}: cannot write {p}: {exc.strerror or exc}",
                         "expected a writable file") from None
    if not existed:
        p.unlink(missing_ok=True)
    return p


def output_dir(path: str | Path, flag: str) -> Path:
    """``path`` as a folder the command may write into (created, and a scratch file written
    and removed in it); :class:`UsageError` naming ``flag`` when it cannot be."""
    p = Path(path)
    if p.exists() and not p.is_dir():
        raise UsageError(f"{flag}: {p} is a file", "expected a folder")
    _make_dir(p, flag, str(p))
    return p


def _make_dir(folder: Path, flag: str, what: str) -> None:
    try:
        folder.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryFile(dir=folder):
            pass  # root passes every permission check: only a write tells
    except OSError as exc:
        raise UsageError(f"{flag}: cannot write into {what}: {exc.strerror or exc}",
                         "expected a writable folder") from None


def existing_path(text: str) -> Path:
    """An argparse ``type`` for an input file or folder that exists.

    >>> existing_path("/no/such/level.xml")
    Traceback (most recent call last):
    ...
    argparse.ArgumentTypeError: got '/no/such/level.xml' (expected an existing file or folder)
    """
    p = Path(text)
    if not p.exists():
        raise argparse.ArgumentTypeError(f"got {text!r} (expected an existing file or folder)")
    return p


def output_dir_type(text: str) -> Path:
    """An argparse ``type`` for a folder to write into: :func:`output_dir` at parse time."""
    try:
        return output_dir(text, "folder")
    except UsageError as exc:
        raise argparse.ArgumentTypeError(str(exc).removeprefix("folder: ")) from None


def inside(path: str | Path, folder: str | Path) -> bool:
    """Whether ``path`` lies in ``folder`` (both resolved).

    >>> inside("/data/shots/a.jsonl", "/data/shots"), inside("/data/a.jsonl", "/data/shots")
    (True, False)
    """
    return Path(path).resolve().is_relative_to(Path(folder).resolve())


def shared_path() -> Path:
    """Where the shared data is: ``$CORNERSHOT_SHARED``, else ``shared`` beside the source
    tree (``../shared`` seen from the repository; ``docs/data.md`` says what it holds)."""
    env = os.environ.get(SHARED_ENV)
    return Path(env) if env else Path(__file__).resolve().parents[2] / "shared"
