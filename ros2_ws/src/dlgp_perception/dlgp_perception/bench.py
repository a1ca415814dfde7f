"""Placeholder, replaced by the bench."""


def main() -> None:
    raise SystemExit("not yet")
