"""The generated blocks of ``benchmarks/RESULTS.md``: find them, render them, rewrite only them.

A block is the text between ``<!-- BEGIN name:generated -->`` and ``<!-- END name:generated -->``
(each on a line of its own) inside an area's section; everything outside the blocks is
hand-written analysis and is never touched. :func:`replace_blocks` is idempotent: rewriting a
file with the blocks it already holds gives the same bytes.

>>> text = "intro\\n<!-- BEGIN sim:generated -->\\nold\\n<!-- END sim:generated -->\\nafter\\n"
>>> print(replace_blocks(text, {"sim": "new\\n"}), end="")
intro
<!-- BEGIN sim:generated -->
new
<!-- END sim:generated -->
after
>>> sorted(generated_blocks(text))
['sim']
"""

from __future__ import annotations

import re
from collections.abc import Mapping

_MARK = re.compile(r"^<!-- (BEGIN|END) ([A-Za-z0-9_.-]+):generated -->$", re.M)


class ResultsError(ValueError):
    """A results file whose generated blocks are not well formed, or lack one asked for."""


def _spans(text: str) -> dict[str, tuple[int, int]]:
    """Block name → (start, end) of its body (after the BEGIN line, up to the END line)."""
    spans: dict[str, tuple[int, int]] = {}
    open_name: str | None = None
    body_start = 0
    for m in _MARK.finditer(text):
        kind, name = m.group(1), m.group(2)
        if kind == "BEGIN":
            if open_name is not None:
                raise ResultsError(f"block {open_name!r} is not closed before {name!r} begins "
                                   f"(expected <!-- END {open_name}:generated -->)")
            if name in spans:
                raise ResultsError(f"block {name!r} appears twice (expected one per name)")
            open_name, body_start = name, m.end() + 1
        else:
            if name != open_name:
                raise ResultsError(f"END of {name!r} without its BEGIN (expected "
                                   f"<!-- BEGIN {name}:generated --> above it)")
            spans[name] = (body_start, m.start())
            open_name = None
    if open_name is not None:
        raise ResultsError(f"block {open_name!r} is never closed (expected "
                           f"<!-- END {open_name}:generated -->)")
    return spans


def generated_blocks(text: str) -> dict[str, str]:
    """Every generated block's name and body."""
    return {name: text[a:b] for name, (a, b) in _spans(text).items()}


def replace_blocks(text: str, bodies: Mapping[str, str]) -> str:
    """``text`` with the bodies of the named blocks replaced (each ending in a newline);
    :class:`ResultsError` if one of ``bodies`` has no block in ``text``."""
    spans = _spans(text)
    missing = sorted(set(bodies) - set(spans))
    if missing:
        raise ResultsError(f"no generated block for {', '.join(missing)} (expected "
                           f"<!-- BEGIN name:generated --> … <!-- END name:generated --> "
                           f"in the section)")
    out, pos = [], 0
    for name, (a, b) in sorted(spans.items(), key=lambda kv: kv[1][0]):
        out.append(text[pos:a])
        body = bodies.get(name, text[a:b])
        out.append(body if body.endswith("\n") or not body else body + "\n")
        pos = b
    out.append(text[pos:])
    return "".join(out)


def outside_blocks(text: str) -> str:
    """The hand-written part: ``text`` with every block's body removed (tests compare it)."""
    return replace_blocks(text, dict.fromkeys(_spans(text), ""))


def as_markdown(output: str) -> str:
    """A benchmark's standard output as Markdown: kept as it is when it holds Markdown tables
    (other lines become paragraphs), else in a ``text`` fence.

    >>> print(as_markdown("a: 1\\nb: 2"))
    ```text
    a: 1
    b: 2
    ```
    >>> print(as_markdown("title\\n| x |\\n|---|\\n| 1 |\\nend"))
    title
    <BLANKLINE>
    | x |
    |---|
    | 1 |
    <BLANKLINE>
    end
    """
    lines = [line.rstrip() for line in output.strip("\n").splitlines()]
    if not any(a.startswith("|") and b.startswith("|---") for a, b in zip(lines, lines[1:])):
        return "```text\n" + "\n".join(lines) + "\n```"
    out: list[str] = []
    for line in lines:
        table = line.startswith("|")
        prev_table = bool(out) and out[-1].startswith("|")
        if out and out[-1] and (table != prev_table or not table):
            out.append("")  # a paragraph per line, tables kept whole
        out.append(line)
    while out and not out[-1]:
        out.pop()
    return "\n".join(line for i, line in enumerate(out) if line or (i and out[i - 1]))
