"""Benchmark rows: which generator draws a row's problems, and the row's name.

A row is written ``family-X`` (the tables' generator, ``dlgp-gen``), ``adv:family-X`` (its adversarial
option, ``dlgp-gen --adversarial``: layouts the tables' generator does not make) or ``out:family-X``
(the outside generator, ``dlgp-outside-gen``: :mod:`dlgp_bench.outside_generator`, written from the
documented format alone). Every draw is returned whatever a planner makes of it; a generator that finds
no layout of its pattern for a seed raises one of :data:`NO_DRAW` (no problem, counted apart).
"""

from __future__ import annotations

from dataclasses import dataclass

from dlgp_interfaces.problem import Problem, parse_problem
from dlgp_planner.generators import GenerationError, generate, generate_adversarial

from dlgp_bench.outside_generator import NoLayoutError, outside_problem
from dlgp_bench.tables.planner_runs import LABEL, row_label

SOURCES = ("", "adv", "out")
"""The generators of a row: the tables' (``""``), the adversarial option, the outside generator."""

NO_DRAW = (GenerationError, NoLayoutError)
"""What a generator raises for a seed without a layout of its pattern."""


@dataclass(frozen=True)
class Row:
    """A row: its generator (one of :data:`SOURCES`), family and number of blocks."""

    source: str
    family: str
    blocks: int

    @classmethod
    def parse(cls, text: str) -> Row:
        """``family-X``, ``adv:family-X`` or ``out:family-X``; ValueError for anything else."""
        source, _, rest = text.strip().rpartition(":")
        family, _, x = rest.rpartition("-")
        if source not in SOURCES or family not in LABEL or not x.isdigit():
            raise ValueError(f"row {text!r}: expected family-X, adv:family-X or out:family-X")
        return cls(source, family, int(x))

    @property
    def title(self) -> str:
        """The row's name in reports: ``OP-6``, ``adv OP-6``, ``out OP-6``."""
        name = row_label(self.family, self.blocks)
        return f"{self.source} {name}" if self.source else name

    @property
    def key(self) -> str:
        """The row as written on the command line: ``op-6``, ``adv:op-6``, ``out:op-6``."""
        name = f"{self.family}-{self.blocks}"
        return f"{self.source}:{name}" if self.source else name

    def problem(self, seed: int) -> Problem:
        """The row's draw for ``seed`` (raises one of :data:`NO_DRAW` when there is none)."""
        if self.source == "out":
            doc = outside_problem(self.family, self.blocks, seed)
            return parse_problem(doc, f"dlgp-outside-gen {self.family} {self.blocks} --seed {seed}")
        draw = generate_adversarial if self.source == "adv" else generate
        return draw(self.family, self.blocks, seed)


__all__ = ["NO_DRAW", "SOURCES", "Row"]
