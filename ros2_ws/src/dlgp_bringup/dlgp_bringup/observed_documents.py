"""The JSON documents the launcher reads off the graph, checked before it counts them.

``/dlgp/action_status``, ``/dlgp/action`` and ``/dlgp/plan`` carry JSON in ``std_msgs/String``; any
process in the run's ROS domain can publish on them (a client in another terminal, by design). The
launcher's observer checks each against its schema (``dlgp_interfaces/schemas``) and a finite
``stamp`` within 0 .. :data:`MAX_STAMP`; one that fails is not counted as an action done, a plan
or a re-plan, and is counted in the run report instead (``rejected_documents``: per topic, how many
and the first reason), so that a malformed or hostile document neither stops the run nor goes
unnoticed.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from typing import Any

from dlgp_interfaces.documents import DocumentError, check_schema

SCHEMAS: dict[str, str] = {"/dlgp/action_status": "status", "/dlgp/action": "action", "/dlgp/plan": "plan"}
"""The schema (``dlgp_interfaces.documents.schema`` name) of each document topic."""

MAX_REASON = 300
"""Characters of a rejection reason kept in the report."""

MAX_STAMP = 1e9
"""Largest ``stamp`` (s of sim time) taken: the bag writes stamps in integer nanoseconds, and 1e300 s
(a finite number the schema takes) would overflow them."""


def observed_document(topic: str, text: str) -> dict[str, Any]:
    """The document ``text`` of ``topic`` (a key of :data:`SCHEMAS`), decoded and checked;
    :class:`DocumentError` says what is wrong."""
    try:
        doc = json.loads(text)
    except (json.JSONDecodeError, RecursionError) as exc:
        raise DocumentError("", f"malformed JSON: {getattr(exc, 'msg', exc)}") from exc
    check_schema(doc, SCHEMAS[topic])
    stamp = doc.get("stamp")
    if isinstance(stamp, int | float):
        if not math.isfinite(float(stamp)):
            raise DocumentError("stamp", "must be finite")
        if not 0.0 <= float(stamp) <= MAX_STAMP:
            raise DocumentError("stamp", f"{float(stamp):g} s is outside 0 .. {MAX_STAMP:g} s")
    return dict(doc)


@dataclass
class RejectedDocuments:
    """Documents of one topic that failed :func:`observed_document`: how many, and the first reason."""

    count: int = 0
    first: str = ""

    def add(self, error: DocumentError) -> None:
        if self.count == 0:
            self.first = str(error)[:MAX_REASON]
        self.count += 1

    def to_dict(self) -> dict[str, Any]:
        return {"count": self.count, "first": self.first}
