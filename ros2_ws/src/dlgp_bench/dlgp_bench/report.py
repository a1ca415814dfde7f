"""Benchmark reports: each bench rewrites only its own marked section of ``docs/benchmarks.md``."""

from __future__ import annotations

import os
import shlex
import tempfile
from collections.abc import Sequence
from pathlib import Path

#: What a recorded command says instead of a directory outside the one it was run in.
OUTSIDE = "$SCRATCH"

BENCHMARKS_HEADER = (
    "# Benchmarks\n\nEvery figure here was measured on the machine stated, with the command beside it.\n"
)


def replace_marked_section(path: str | os.PathLike[str], begin: str, end: str, body: str) -> None:
    """Put ``body`` between the markers ``begin`` and ``end`` of a Markdown file, atomically.

    The rest of the file is kept as it is (several benchmarks share ``docs/benchmarks.md``, each in its
    own marked section); a missing section is appended, a missing file created.
    """
    target = Path(path)
    text = target.read_text() if target.exists() else BENCHMARKS_HEADER
    block = f"{begin}\n{body.strip(chr(10))}\n{end}"
    if begin in text and end in text:
        head, rest = text.split(begin, 1)
        text = head + block + rest.split(end, 1)[1]
    else:
        text = f"{text.rstrip(chr(10))}\n\n{block}\n"
    target.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", dir=target.parent)
    try:
        with os.fdopen(fd, "w") as handle:
            handle.write(text)
        os.replace(tmp, target)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def recorded_command(program: str, argv: Sequence[str], cwd: str | os.PathLike[str] | None = None) -> str:
    """The command line ``program argv...`` as a bench records it in a report or a CSV.

    A committed report must not name the machine it was measured on: every absolute path among the
    arguments (``/x/y`` or ``--opt=/x/y``) becomes relative to ``cwd`` (the directory the command ran
    in, by default the current one) when it lies under it, else :data:`OUTSIDE` followed by its last
    component (``--out $SCRATCH/benchmarks.md``). Relative arguments are kept as given. Each argument
    is shell-quoted; the placeholder is left unquoted so that the line still runs with ``SCRATCH`` set.
    """
    base = Path(cwd if cwd is not None else Path.cwd()).resolve()
    words = [program]
    for arg in argv:
        option, sep, value = arg.partition("=") if arg.startswith("-") else ("", "", arg)
        if not Path(value).is_absolute():
            words.append(shlex.quote(arg))
            continue
        path = Path(value).resolve()
        prefix = shlex.quote(option + sep) if sep else ""
        if path.is_relative_to(base):
            words.append(prefix + shlex.quote(path.relative_to(base).as_posix()))
        else:
            words.append(prefix + f"{OUTSIDE}/" + shlex.quote(path.name))
    return " ".join(words)
