"""Seeded generators of the paper's benchmark problems (Obstructed Pick, Tower, Tower-Tool)."""

from dlgp_planner.generators.families import FAMILIES, GenerationError, generate

__all__ = ["FAMILIES", "GenerationError", "generate"]
