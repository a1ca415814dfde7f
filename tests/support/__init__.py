"""Helpers that only the tests use: example problems, node subprocesses, synthetic images."""
