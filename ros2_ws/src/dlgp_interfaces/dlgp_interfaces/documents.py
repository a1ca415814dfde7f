"""JSON documents of the project: schema validation with field paths, and atomic writes.

Every document (problem, plan, action, status) carries a ``"format"`` field and has a JSON Schema in
``dlgp_interfaces/schemas``. Errors name the offending field as a path such as ``blocks[1].on``.
"""

from __future__ import annotations

import json
import os
import tempfile
from functools import cache
from importlib import resources
from pathlib import Path
from typing import Any

import jsonschema


class DocumentError(ValueError):
    """A document that cannot be accepted: ``field`` is where, ``reason`` is why."""

    def __init__(self, field: str, reason: str, source: str | None = None) -> None:
        self.field = field
        self.reason = reason
        self.source = source
        where = f"{source}: " if source else ""
        super().__init__(f"{where}{field or '<document>'}: {reason}")


def field_path(path: Any) -> str:
    """Render a jsonschema absolute path (deque of keys and indices) as ``a.b[2].c``."""
    out = ""
    for part in path:
        if isinstance(part, int):
            out += f"[{part}]"
        else:
            out += f".{part}" if out else str(part)
    return out


@cache
def schema(name: str) -> dict[str, Any]:
    """The JSON Schema ``schemas/<name>.schema.json`` shipped with the package."""
    text = resources.files("dlgp_interfaces").joinpath("schemas", f"{name}.schema.json").read_text()
    loaded: dict[str, Any] = json.loads(text)
    return loaded


def check_schema(document: Any, name: str, source: str | None = None) -> None:
    """Raise :class:`DocumentError` for the most relevant schema violation of ``document``."""
    validator = jsonschema.Draft202012Validator(schema(name))
    error = jsonschema.exceptions.best_match(validator.iter_errors(document))
    if error is not None:
        raise DocumentError(field_path(error.absolute_path), error.message, source)


def read_json(path: str | os.PathLike[str]) -> Any:
    """Parse a JSON file; unreadable or malformed files raise :class:`DocumentError`."""
    source = str(path)
    try:
        text = Path(path).read_text()
    except OSError as exc:
        raise DocumentError("", f"cannot read file: {exc.strerror}", source) from exc
    try:
        return json.loads(text)
    except json.JSONDecodeError as exc:
        raise DocumentError(
            "", f"malformed JSON at line {exc.lineno} column {exc.colno}: {exc.msg}", source
        ) from exc


def write_json_atomic(path: str | os.PathLike[str], document: Any) -> None:
    """Write ``document`` as JSON so that ``path`` is either the old file or the complete new one."""
    target = Path(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", dir=target.parent)
    try:
        with os.fdopen(fd, "w") as handle:
            json.dump(document, handle, indent=2)
            handle.write("\n")
        os.replace(tmp, target)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
