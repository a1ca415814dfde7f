"""Figures of the benchmark tables: time against problem size (log axis) and success rate per method.

Only measured runs are drawn: a method/row without a successful run has no time marker (and 0 % in the
success panel), a row that was not run is absent. The paper's figures, when given, are drawn beside
ours as hollow diamonds (mean time) and black ticks (success).
"""

from __future__ import annotations

import statistics
from collections.abc import Mapping, Sequence
from pathlib import Path

#: One measured run for a figure: (row label, method, time in s, success).
FigureRun = tuple[str, str, float, bool]
#: The paper's figures of one (row, method): mean time of its successful runs (s; None: not given)
#: and success (%; None: not given).
PaperCell = tuple[float | None, float | None]


def paper_cells(
    table: dict[tuple[str, str, str], dict[str, str]], name: str
) -> dict[tuple[str, str], PaperCell]:
    """(row, method) -> :data:`PaperCell` of the paper's table ``name`` ("I", "II", "III") from
    :func:`dlgp_bench.tables.planner_runs.paper_table`; Table III's "FullOpt" is our "full optimisation"."""
    out: dict[tuple[str, str], PaperCell] = {}
    for (t, row, method), r in table.items():
        if t != name:
            continue
        time = float(r["time_mean_s"]) if r["time_mean_s"] else None
        succ = float(r["success_pct"]) if r["success_pct"] else None
        out[(row, "full optimisation" if method == "FullOpt" else method)] = (time, succ)
    return out


def _family(row: str) -> str:
    return row.rsplit("-", 1)[0]


def plot_table(
    path: Path,
    title: str,
    runs: Sequence[FigureRun],
    note: str = "",
    paper: Mapping[tuple[str, str], PaperCell] | None = None,
) -> None:
    """Mean time of the successful runs (log y, bars = min..max) and success rate, per row and method,
    with the paper's mean time and success beside them when ``paper`` is given."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = list(dict.fromkeys(r[0] for r in runs))
    methods = list(dict.fromkeys(r[1] for r in runs))
    fig, (ax_t, ax_s) = plt.subplots(2, 1, figsize=(max(7.0, 0.8 * len(rows) + 3), 7.5), sharex=True)
    width = 0.8 / max(1, len(methods))
    for j, m in enumerate(methods):
        xs, med, lo, hi, succ = [], [], [], [], []
        for i, row in enumerate(rows):
            rr = [r for r in runs if r[0] == row and r[1] == m]
            if not rr:
                continue
            ok = [r[2] for r in rr if r[3]]
            succ.append((i, 100.0 * len(ok) / len(rr)))
            if ok:
                xs.append(i)
                med.append(statistics.fmean(ok))
                lo.append(statistics.fmean(ok) - min(ok))
                hi.append(max(ok) - statistics.fmean(ok))
        offset = (j - (len(methods) - 1) / 2) * width
        colour = f"C{j}"
        ax_t.errorbar([x + offset for x in xs], med, yerr=[lo, hi], fmt="o", capsize=3, color=colour, label=m)
        if paper:
            cells = [(i, paper.get((row, m), (None, None))) for i, row in enumerate(rows)]
            pt = [(i + offset, c[0]) for i, c in cells if c[0] is not None]
            if pt:
                ax_t.plot(
                    [a for a, _ in pt],
                    [t for _, t in pt],
                    "D",
                    mfc="none",
                    color=colour,
                    ms=7,
                    label=f"{m} (paper)",
                )
            ps = [(i + offset, c[1]) for i, c in cells if c[1] is not None]
            ax_s.plot([a for a, _ in ps], [v for _, v in ps], "_", color="black", ms=14, mew=2.5)
        # lines join the sizes of one family only (OP-50 and Tower-4 are not neighbours)
        for fam in dict.fromkeys(_family(rows[x]) for x in xs):
            seg = [(x + offset, t) for x, t in zip(xs, med, strict=True) if _family(rows[x]) == fam]
            ax_t.plot([a for a, _ in seg], [t for _, t in seg], "-", color=colour, alpha=0.6)
        ax_s.bar([i + offset for i, _ in succ], [s for _, s in succ], width=width, color=colour, label=m)
    ax_t.set_yscale("log")
    ax_t.set_ylabel("time of successful runs (s)\nmean, min..max")
    ax_t.grid(True, which="both", alpha=0.3)
    # outside the axes, on the right: inside it hid markers of the first rows
    ax_t.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0)
    ax_t.set_title(title)
    ax_s.set_ylabel("success (%)" + ("\nbars: ours; black ticks: the paper's" if paper else ""))
    ax_s.set_ylim(0, 105)
    ax_s.set_xticks(range(len(rows)))
    ax_s.set_xticklabels(rows, rotation=30, ha="right")
    ax_s.grid(True, axis="y", alpha=0.3)
    if note:
        fig.text(0.01, 0.005, note, fontsize=7)
    fig.tight_layout(rect=(0, 0.03, 1, 1))
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
