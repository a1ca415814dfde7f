"""``dlgp-validate PROBLEM PLAN``: check a plan against docs/spec/geometry.md (exit 0 valid, 1 not)."""

from __future__ import annotations

import argparse
import sys

from dlgp_interfaces.plan import load_plan
from dlgp_interfaces.problem import load_problem

from dlgp_planner.cli.common import EXIT_FAILED, EXIT_OK, run
from dlgp_planner.validate import validate_plan


def _main() -> int:
    parser = argparse.ArgumentParser(prog="dlgp-validate", description="Validate a plan file.")
    parser.add_argument("problem")
    parser.add_argument("plan")
    args = parser.parse_args()
    problem = load_problem(args.problem)
    doc, actions = load_plan(args.plan)
    report = validate_plan(problem, actions, doc)
    if doc["status"] != "solved" and report.ok:
        print(f"plan reports {doc['status']}: {doc.get('reason', '')} (nothing to replay)")
        return EXIT_OK
    if not report.ok:
        for error in report.errors:
            print(f"invalid: {error}")
        return EXIT_FAILED
    print(f"valid: {len(actions)} actions, EE displacement {report.ee_displacement:.4f} m")
    return EXIT_OK


def main() -> int:
    return run(_main)


if __name__ == "__main__":
    sys.exit(main())
