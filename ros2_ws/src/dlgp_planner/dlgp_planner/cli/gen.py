"""``dlgp-gen FAMILY X --seed S [--adversarial] -o FILE``: write a generated benchmark problem."""

from __future__ import annotations

import argparse
import sys

from dlgp_interfaces.problem import save_problem

from dlgp_planner.cli.common import EXIT_FAILED, EXIT_OK, run
from dlgp_planner.generators import FAMILIES, GenerationError, generate, generate_adversarial


def _main() -> int:
    parser = argparse.ArgumentParser(prog="dlgp-gen", description="Generate a seeded benchmark problem.")
    parser.add_argument("family", choices=FAMILIES)
    parser.add_argument("x", type=int, help="number of blocks")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument(
        "--adversarial",
        action="store_true",
        help="an adversarial layout of the family (the pattern follows the seed: base taken, reversed "
        "stacks, obstruction chains, ...; see dlgp_planner.generators.adversarial)",
    )
    parser.add_argument("-o", "--output", required=True, help="problem file to write (JSON)")
    args = parser.parse_args()
    try:
        draw = generate_adversarial if args.adversarial else generate
        problem = draw(args.family, args.x, args.seed)
    except GenerationError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_FAILED
    save_problem(problem, args.output)
    print(f"wrote {args.output}: {problem.name} ({len(problem.blocks)} blocks)")
    return EXIT_OK


def main() -> int:
    return run(_main)


if __name__ == "__main__":
    sys.exit(main())
