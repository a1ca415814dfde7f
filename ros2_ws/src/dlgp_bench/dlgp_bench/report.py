"""Benchmark reports: each bench rewrites only its own marked section of ``docs/benchmarks.md``."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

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
