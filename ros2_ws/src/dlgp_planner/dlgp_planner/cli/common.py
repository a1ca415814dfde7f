"""Shared behaviour of the command-line tools: exit statuses and error reporting."""

from __future__ import annotations

import sys
from collections.abc import Callable

from dlgp_interfaces.documents import DocumentError

EXIT_OK = 0
EXIT_FAILED = 1
EXIT_BAD_INPUT = 2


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
