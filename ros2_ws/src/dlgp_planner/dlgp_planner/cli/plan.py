"""``dlgp-plan PROBLEM -o PLAN``: plan with D-LGP.

Exit status: 0 solved, 1 infeasible (proved; the proof is the plan's reason), 2 bad input (nothing
written), 3 exhausted (every alternative tried, no proof), 4 timeout.
"""

from __future__ import annotations

import argparse
import sys

from dlgp_interfaces.plan import save_plan
from dlgp_interfaces.problem import load_problem

from dlgp_planner.cli.common import EXIT_BAD_INPUT, EXIT_OF_STATUS, run
from dlgp_planner.dts import dynamic_tree_search
from dlgp_planner.mip_backends import MipSolverError
from dlgp_planner.miqp_solver import SolverUnavailableError


def _main() -> int:
    parser = argparse.ArgumentParser(prog="dlgp-plan", description="Plan a problem with D-LGP.")
    parser.add_argument("problem", help="problem file (dlgp-problem/1)")
    parser.add_argument("-o", "--output", required=True, help="plan file to write (dlgp-plan/1)")
    parser.add_argument("--full-opt", action="store_true", help="run the full optimisation after DTS")
    parser.add_argument(
        "--solver", choices=("scip", "gurobi"), default="scip", help="MIQP solver of --placement miqp"
    )
    parser.add_argument(
        "--full-opt-solver",
        choices=("highs", "scip", "gurobi"),
        default="highs",
        help="MILP solver of the full optimisation (HiGHS by default: the fastest here on these MILPs)",
    )
    parser.add_argument(
        "--planner",
        choices=("dts", "mbts0", "mbts1", "mbts2"),
        default="dts",
        help="task planner: Dynamic Tree Search (default) or the MBTS baselines (greedy, medium, lazy)",
    )
    parser.add_argument(
        "--search",
        choices=("tree", "greedy"),
        default="tree",
        help="DTS's search: a limited discrepancy search over the TaskGraph's alternatives (default) or the paper's greedy chain",
    )
    parser.add_argument(
        "--rules",
        choices=("panda", "spec"),
        default="panda",
        help="feasibility: the spec's rules and the Panda's hand and reach (default: plans the robot carries "
        "out), or the spec's rules alone (the paper's abstract domain)",
    )
    parser.add_argument(
        "--placement",
        choices=("planar", "miqp", "ipopt", "slsqp"),
        default="planar",
        help="placement solver: exact planar enumeration (default), the big-M MIQP with --solver, or the "
        "NLP baselines IPOPT (casadi) and SLSQP (SciPy)",
    )
    parser.add_argument("--seed", type=int, default=0, help="random seed of MBTS (action order, rollouts)")
    parser.add_argument("--timeout", type=float, default=100.0, help="time limit of the task planner (s)")
    parser.add_argument(
        "--full-opt-timeout", type=float, default=30.0, help="time limit of full optimisation (s)"
    )
    parser.add_argument("--plot", help="draw the plan as a strip of top views (PNG)")
    args = parser.parse_args()
    if args.timeout <= 0 or args.full_opt_timeout <= 0:
        raise ValueError("time limits must be positive")
    problem = load_problem(args.problem)
    try:
        if args.planner == "dts":
            result = dynamic_tree_search(
                problem,
                placement=args.placement,
                solver=args.solver,
                timeout=args.timeout,
                search=args.search,
                rules=args.rules,
            )
        else:
            from dlgp_planner.mbts import multi_bound_tree_search

            result = multi_bound_tree_search(
                problem,
                args.planner,
                placement=args.placement,
                solver=args.solver,
                timeout=args.timeout,
                seed=args.seed,
                rules=args.rules,
            )
        if result.solved and args.full_opt:
            from dlgp_planner.full_optimization import full_optimization

            full = full_optimization(
                problem,
                result.actions,
                solver=args.full_opt_solver,
                time_limit=args.full_opt_timeout,
                rules=args.rules,
            )
            result.extra[args.planner] = {
                "time_s": round(result.time_s, 6),
                "ee_displacement": round(result.ee_displacement or 0.0, 6),
            }
            result.extra["full_optimization"] = full.summary()
            result.actions = full.actions
            result.ee_displacement = full.ee_displacement
            result.time_s += full.time_s
            result.planner = "d-lgp" if args.planner == "dts" else f"{result.planner}+full-opt"
    except (SolverUnavailableError, MipSolverError) as exc:
        print(f"error: solver: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    save_plan(result, problem.name, args.output)
    line = f"{result.status}: {result.makespan} actions, {result.nodes} nodes, {result.time_s:.3f} s"
    if result.ee_displacement is not None:
        line += f", EE displacement {result.ee_displacement:.4f} m"
    if result.reason:
        line += f" ({result.reason})"
    print(line)
    if "full_optimization" in result.extra:
        f = result.extra["full_optimization"]
        print(
            f"full optimisation: {f['status']}, gap {f['gap']}, {f['time_s']:.3f} s, "
            f"EE {f['dts_ee_displacement']:.4f} -> {f['ee_displacement']:.4f} m"
        )
    if args.plot:
        from dlgp_planner.plot import plot_plan

        plot_plan(problem, result.actions if result.solved else [], args.plot, title=line)
        print(f"picture: {args.plot}")
    return EXIT_OF_STATUS[result.status]


def main() -> int:
    return run(_main)


if __name__ == "__main__":
    sys.exit(main())
