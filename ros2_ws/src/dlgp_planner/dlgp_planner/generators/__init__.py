"""Seeded generators of the paper's benchmark problems (Obstructed Pick, Tower, Tower-Tool), and of
adversarial layouts of the same families (:mod:`.adversarial`)."""

from dlgp_planner.generators.adversarial import PATTERNS, generate_adversarial
from dlgp_planner.generators.families import FAMILIES, GenerationError, generate

__all__ = ["FAMILIES", "PATTERNS", "GenerationError", "generate", "generate_adversarial"]
