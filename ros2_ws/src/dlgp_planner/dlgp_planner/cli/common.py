"""Shared behaviour of the command-line tools: exit statuses and error reporting."""

from __future__ import annotations

import sys
from collections.abc import Callable

from dlgp_interfaces.documents import DocumentError

EXIT_OK = 0
EXIT_FAILED = 1
"""The planner proved that no plan exists (``infeasible``); for ``dlgp-validate``: the plan is invalid."""
EXIT_BAD_INPUT = 2
EXIT_EXHAUSTED = 3
"""The planner tried every alternative it has, without a plan and without a proof."""
EXIT_TIMEOUT = 4
"""The planner's time limit ran out."""
EXIT_OF_STATUS = {
    "solved": EXIT_OK,
    "infeasible": EXIT_FAILED,
    "exhausted": EXIT_EXHAUSTED,
    "timeout": EXIT_TIMEOUT,
}


def run(main: Callable[[], int]) -> int:
    """Run ``main``; a bad document or argument exits with status 2 and a one-line reason."""
    try:
        return main()
    except DocumentError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except ValueError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
