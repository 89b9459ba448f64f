"""Paper-style tables and figures from a results CSV.

Tables group the runs by robot set (one table per arm count and robot, as
the paper's Tables I-III): rows planner x eps, columns N. Time, edge
evaluations and path length are means over the problems solved by *every*
row of the table at that N, so all rows are compared on the same problems;
success rate is over all runs. A planner without roadmap (RRT-Connect) is
one row, the same in every N column, averaged over its solved seeds.

A planner run with certified motion checks is labelled ``<planner>+cert``
(e.g. ``cbls+cert``) and sits next to its plain row. When the results
carry dense re-checks (``recheck_contacts``), each group also gets a table
of solved answers and of answers the re-check rejects, per planner label.
"""

from __future__ import annotations

import math
from collections import defaultdict
from dataclasses import dataclass, field
from pathlib import Path

from ..files import write_text_atomic
from ..planners import needs_roadmap
from .runner import ERROR, read_results

METRICS = (("time_s", "time (s)"), ("edge_evaluations", "edge evaluations"),
           ("cost", "path length"), ("success", "success rate"))
# (numerator, denominator, metric, label): the comparisons of Section VI.
RATIOS = (("leastar", "astar", "edge_evaluations", "LEA*/A* edge evaluations"),
          ("leastar", "astar", "time_s", "LEA*/A* time"),
          ("cbls", "cbs", "time_s", "CBLS/CBS time"),
          ("cbls", "rrtconnect", "time_s", "CBLS/RRT-Connect time"),
          ("cbls", "rrtconnect", "cost", "CBLS/RRT-Connect path length"))
Row = tuple[str, float | None]  # (planner label, eps); eps None for planners without roadmap
CERT_SUFFIX = "+cert"


@dataclass
class Table:
    """One robot set's results: ``cells[(row, n)][metric]`` and the common problem counts."""

    title: str
    arms: int
    ns: list[int]
    rows: list[Row]
    cells: dict[tuple[Row, int], dict[str, float]]
    common: dict[int, int]
    problems: int
    # label -> (solved answers, re-checked answers, rejected answers); empty without re-checks
    recheck: dict[str, tuple[int, int, int]] = field(default_factory=dict)


def planner_label(r: dict) -> str:
    """The planner's name, with ``+cert`` when it ran with certified motion checks."""
    return r["planner"] + (CERT_SUFFIX if r.get("certified") == "true" else "")


def _base(label: str) -> str:
    return label.removesuffix(CERT_SUFFIX)


def _row_of(r: dict) -> Row:
    return (planner_label(r), float(r["eps"]) if needs_roadmap(r["planner"]) else None)


def recheck_counts(rs: list[dict]) -> dict[str, tuple[int, int, int]]:
    """Per planner label: (solved, re-checked, rejected by the re-check); {} when none re-checked."""
    if not any(r.get("recheck_contacts") not in (None, "") for r in rs):
        return {}
    out: dict[str, list[int]] = {}
    for r in rs:
        c = out.setdefault(planner_label(r), [0, 0, 0])
        if r["status"] != "solved":
            continue
        c[0] += 1
        if r.get("recheck_contacts") not in (None, ""):
            c[1] += 1
            c[2] += int(r["recheck_contacts"]) > 0
    return {k: tuple(v) for k, v in out.items()}


def _mean(xs: list[float]) -> float:
    return sum(xs) / len(xs) if xs else math.nan


def build_tables(results: list[dict]) -> list[Table]:
    """Aggregate CSV rows (as read by ``read_results``) into one Table per robot set."""
    groups: dict[tuple[int, str], list[dict]] = defaultdict(list)
    for r in results:
        if r["status"] != ERROR:
            groups[(int(r["arms"]), r["robots"])].append(r)
    order = {"astar": 0, "lazysp": 1, "leastar": 2, "cbs": 3, "cbls": 4}
    tables = []
    for (arms, robots), rs in sorted(groups.items()):
        ns = sorted({int(r["n"]) for r in rs if int(r["n"]) > 0}) or [0]
        rows = sorted({_row_of(r) for r in rs},
                      key=lambda x: (x[1] is None, order.get(_base(x[0]), 9), _base(x[0]),
                                     x[1] or 0, x[0]))
        problems = sorted({(r["scene"], r["query"]) for r in rs})
        # runs[(row, n, problem)] -> rows of that cell; planners without roadmap count at every n.
        runs: dict[tuple, list[dict]] = defaultdict(list)
        for r in rs:
            for n in (ns if int(r["n"]) == 0 else [int(r["n"])]):
                runs[(_row_of(r), n, (r["scene"], r["query"]))].append(r)
        cells: dict[tuple[Row, int], dict[str, float]] = {}
        common: dict[int, int] = {}
        for n in ns:
            solved_by_all = [p for p in problems
                             if all(any(x["status"] == "solved" for x in runs[(row, n, p)])
                                    for row in rows)]
            common[n] = len(solved_by_all)
            for row in rows:
                everything = [x for p in problems for x in runs[(row, n, p)]]
                if not everything:
                    continue
                on_common = [x for p in solved_by_all for x in runs[(row, n, p)]
                             if x["status"] == "solved"]
                cell = {m: _mean([float(x[m]) for x in on_common])
                        for m in ("time_s", "edge_evaluations", "cost")}
                cell["success"] = _mean([float(x["status"] == "solved") for x in everything])
                cell["runs"] = len(everything)
                cells[(row, n)] = cell
        label = robots if arms == 1 else f"{arms} x {robots}"
        tables.append(Table(label, arms, ns, rows, cells, common, len(problems),
                            recheck_counts(rs)))
    return tables


def _fmt(v: float, metric: str) -> str:
    if math.isnan(v):
        return "-"
    if metric == "success":
        return f"{v:.0%}"
    if metric == "time_s":
        return f"{v:.4f}"
    if metric == "edge_evaluations":
        return f"{v:.1f}"
    return f"{v:.2f}"


def _row_label(row: Row) -> tuple[str, str]:
    return row[0], "-" if row[1] is None else f"{row[1]:g}"


def ratios(table: Table) -> list[tuple[str, str, dict[int, float]]]:
    """(label, eps, {n: ratio}) for every RATIOS pair present in the table, among the
    plain rows and among the certified ones, then certified/plain time per planner."""
    out = []
    eps_values = sorted({e for _, e in table.rows if e is not None})
    pairs = [(num + sfx, den + sfx, metric, label + (" (certified)" if sfx else ""))
             for sfx in ("", CERT_SUFFIX) for num, den, metric, label in RATIOS]
    planners = dict.fromkeys(_base(p) for p, _ in table.rows)
    pairs += [(p + CERT_SUFFIX, p, "time_s", f"{p}+cert/{p} time") for p in planners]
    for num, den, metric, label in pairs:
        for e in eps_values if needs_roadmap(_base(num)) else [None]:
            a = (num, e)
            b = (den, None) if not needs_roadmap(_base(den)) else (den, e)
            if a not in table.rows or b not in table.rows:
                continue
            vals = {}
            for n in table.ns:
                x = table.cells.get((a, n), {}).get(metric, math.nan)
                y = table.cells.get((b, n), {}).get(metric, math.nan)
                vals[n] = x / y if y and not math.isnan(x + y) else math.nan
            out.append((label, "-" if e is None else f"{e:g}", vals))
    return out


def markdown(tables: list[Table], title: str = "Benchmark results") -> str:
    """The tables and ratios as one markdown document."""
    note = ("Time, edge evaluations and path length: means over the problems solved by every "
            "row of the table at that N (count below each table); success rate: over all runs. "
            "Rows without eps have no roadmap: the same runs in every N column.")
    lines = [f"# {title}", "", note, ""]
    for t in tables:
        lines += [f"## {t.title} ({t.problems} problems)", ""]
        ncol = [f"N={n}" if n else "-" for n in t.ns]
        head = ["planner", "eps"] + [f"{label} {c}" for _, label in METRICS for c in ncol]
        lines += ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
        for row in t.rows:
            cells = [_fmt(t.cells.get((row, n), {}).get(m, math.nan), m)
                     for m, _ in METRICS for n in t.ns]
            lines.append("| " + " | ".join([*_row_label(row), *cells]) + " |")
        lines += ["", "Solved by all rows: " + ", ".join(
            f"{c}: {t.common[n]}/{t.problems}" for c, n in zip(ncol, t.ns)), ""]
        rs = ratios(t)
        if rs:
            lines += ["| ratio | eps | " + " | ".join(ncol) + " |",
                      "|" + "---|" * (len(ncol) + 2)]
            lines += [f"| {label} | {e} | " + " | ".join(
                "-" if math.isnan(v[n]) else f"{v[n]:.3f}" for n in t.ns) + " |"
                for label, e, v in rs]
            lines.append("")
        if t.recheck:
            lines += ["Dense re-check (lazymapf.validate: URDF collision meshes at a quarter of "
                      "the planner's resolution): solved answers and those it rejects (any "
                      "contact).", "",
                      "| planner | solved | re-checked | rejected |", "|---|---|---|---|"]
            labels = sorted(t.recheck, key=lambda x: (order_of(x), x))
            lines += [f"| {x} | {t.recheck[x][0]} | {t.recheck[x][1]} | {t.recheck[x][2]} |"
                      for x in labels]
            lines.append("")
    return "\n".join(lines)


def order_of(label: str) -> tuple[int, str]:
    """Table order of a planner label: the paper's planners first, plain before certified."""
    order = {"astar": 0, "lazysp": 1, "leastar": 2, "cbs": 3, "cbls": 4}
    return order.get(_base(label), 9), _base(label)


def _slug(s: str) -> str:
    return "".join(c if c.isalnum() else "_" for c in s).strip("_")


def plot(tables: list[Table], results: list[dict], out_dir: Path) -> list[Path]:
    """Figures 4-6 as PNGs: metrics vs N and vs eps per table, success rate vs arms."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    written: list[Path] = []

    def save(fig, name: str) -> None:
        path = out_dir / name
        fig.tight_layout()
        fig.savefig(path, dpi=120)
        plt.close(fig)
        written.append(path)

    for t in tables:
        roadmap_rows = [r for r in t.rows if r[1] is not None]
        if not roadmap_rows or t.ns == [0]:
            continue
        fig, axes = plt.subplots(1, len(METRICS), figsize=(4 * len(METRICS), 3.4))
        for ax, (m, label) in zip(axes, METRICS):
            for row in t.rows:
                ys = [t.cells.get((row, n), {}).get(m, math.nan) for n in t.ns]
                style = "--" if row[1] is None else "-o"
                ax.plot(t.ns, ys, style, label=f"{row[0]}" + ("" if row[1] is None
                                                             else f" eps={row[1]:g}"))
            ax.set_xlabel("N")
            ax.set_title(label)
        axes[0].legend(fontsize=7)
        fig.suptitle(t.title)
        save(fig, f"{_slug(t.title)}_vs_n.png")
        eps_values = sorted({e for _, e in roadmap_rows})
        if len(eps_values) > 1:
            fig, axes = plt.subplots(1, 3, figsize=(12, 3.4))
            for ax, (m, label) in zip(axes, METRICS[:3]):
                for planner in dict.fromkeys(p for p, _ in roadmap_rows):
                    for n in t.ns:
                        ys = [t.cells.get(((planner, e), n), {}).get(m, math.nan)
                              for e in eps_values]
                        ax.plot(eps_values, ys, "-o", label=f"{planner} N={n}")
                ax.set_xlabel("eps")
                ax.set_title(label)
            axes[0].legend(fontsize=7)
            fig.suptitle(t.title)
            save(fig, f"{_slug(t.title)}_vs_eps.png")

    # Figure 6: success rate against the number of arms, one line per planner and N.
    by: dict[tuple[str, str], dict[int, list[float]]] = defaultdict(lambda: defaultdict(list))
    eps_all = sorted({float(r["eps"]) for r in results if needs_roadmap(r["planner"])})
    for r in results:
        if r["status"] == ERROR:
            continue
        if needs_roadmap(r["planner"]):
            label = (f"{planner_label(r)} N={r['n']}", f"{float(r['eps']):g}")
            by[label][int(r["arms"])].append(float(r["status"] == "solved"))
        else:
            for e in eps_all or [1.0]:
                by[(planner_label(r), f"{e:g}")][int(r["arms"])].append(
                    float(r["status"] == "solved"))
    if by:
        eps_labels = sorted({e for _, e in by}, key=float)
        fig, axes = plt.subplots(1, len(eps_labels), figsize=(5 * len(eps_labels), 3.6),
                                 squeeze=False)
        for ax, e in zip(axes[0], eps_labels):
            for (label, le), per_arms in sorted(by.items()):
                if le != e:
                    continue
                xs = sorted(per_arms)
                ax.plot(xs, [_mean(per_arms[x]) for x in xs], "-o", label=label)
            ax.set_xlabel("number of arms")
            ax.set_ylabel("success rate")
            ax.set_ylim(-0.05, 1.05)
            ax.set_title(f"eps={e}")
            ax.legend(fontsize=7)
        save(fig, "success_vs_arms.png")
    return written


def write_report(csv_path: str | Path, out_dir: str | Path | None = None,
                 title: str = "Benchmark results") -> list[Path]:
    """Write ``tables.md`` and the PNG figures for a results CSV; returns the written paths."""
    csv_path = Path(csv_path)
    out_dir = Path(out_dir) if out_dir is not None else csv_path.parent
    out_dir.mkdir(parents=True, exist_ok=True)
    results = read_results(csv_path)
    tables = build_tables(results)
    md = out_dir / "tables.md"
    write_text_atomic(md, markdown(tables, title) + "\n")
    return [md, *plot(tables, results, out_dir)]
