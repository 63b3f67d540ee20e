"""RESULTS.md's search-and-capture blocks: the recipe's two tables and what they show, computed from
the runs under ``docs/search_and_capture/`` (``main``: E1, cluster, drift; ``e2``; ``e3``)."""

from __future__ import annotations

import statistics
from pathlib import Path

from pipeline.common import ROOT, _rows

PROV = ("search_and_capture", "provenance.yaml")
PAPER_RUNS = ROOT / "asvrl" / "integration" / "data" / "paper_integration_runs.csv"


def _tables(path: Path) -> list[list[str]]:
    """Every Markdown table of ``path``, in order."""
    out: list[list[str]] = []
    prev = False
    for line in path.read_text().splitlines():
        row = line.startswith("|")
        if row and not prev:
            out.append([])
        if row:
            out[-1].append(line)
        prev = row
    return out


def _nth_table(n: int):
    def fn(docs: Path) -> tuple[list[str], Path]:
        tables = _tables(docs / "search_and_capture" / "table.md")
        if len(tables) <= n:
            raise ValueError(f"{docs / 'search_and_capture' / 'table.md'} holds {len(tables)} tables, not {n + 1}")
        return tables[n], docs.joinpath(*PROV)

    fn.__name__ = f"table {n + 1} of docs/search_and_capture/table.md"
    return fn


def runs(docs: Path) -> list[dict]:
    """Every mission run of the section: one row per (experiment, arbiter, policy, mission seed)."""
    out = []
    for part in ("main", "e2", "e3"):
        for r in _rows(docs / "search_and_capture" / part / "runs.csv"):
            out.append({k: (v if k in ("group", "type", "perception", "arbiter", "end", "policy", "seed") else
                            float(v) if v != "" else None) for k, v in r.items()})  # fmt: skip
    return out


def paired(rows: list[dict], group: str, a: str, b: str) -> list[tuple[dict, dict]]:
    """The runs of arbiters ``a`` and ``b`` on the same policy and mission seed in ``group``."""
    by = {(r["arbiter"], r["policy"], r["seed"]): r for r in rows if r["group"] == group}
    return [(by[a, p, s], by[b, p, s]) for (arb, p, s) in by if arb == a and (b, p, s) in by]


def _mean(rows: list[dict], group: str, arbiter: str, key: str) -> float:
    return statistics.fmean(r[key] for r in rows if r["group"] == group and r["arbiter"] == arbiter)


def _ratio(pairs: list[tuple[dict, dict]], key: str = "time_autonomous_s") -> float:
    """The mean over the pairs of a / b."""
    return statistics.fmean(x[key] / y[key] for x, y in pairs)


def _pct(ours: float, paper: float) -> str:
    return f"{100 * (ours / paper - 1):+.0f} %".replace("-", "−")


def sac_findings(docs: Path) -> tuple[list[str], Path]:
    rows = runs(docs)
    gz = {(r["group"].split("-")[0], r["grid"]): r for r in _rows(PAPER_RUNS) if r["type"] == "Gazebo"}
    groups = list(dict.fromkeys(r["group"] for r in rows))
    m = lambda g, a, k="time_autonomous_s": _mean(rows, g, a, k)  # noqa: E731
    lines = [f"- **The tracker against μ.** In E1 (100 random bottles in Large, calm; the tour repeats until every "
             f"bottle is caught) the tracker needs {100 * (1 - m('E1', 'tracking') / m('E1', 'paper')):.0f} % less time "
             f"than μ ({m('E1', 'tracking'):.0f} s against {m('E1', 'paper'):.0f} s; the paper's Gazebo run took "
             f"{float(gz['E1', 'Large']['time_autonomous_s']):.0f} s)."]  # fmt: skip
    if "drift" in groups:
        d = {a: m("drift", a, "captured_autonomous") for a in ("tracking", "paper")}
        lines[-1] += (f" In the drift scenario it catches {d['tracking']:.1f} of {m('drift', 'paper', 'bottles'):.0f} "
                      f"drifting bottles (μ catches {d['paper']:.1f}).")  # fmt: skip
    e2 = []
    for area in ("Small", "Large"):
        g, ref = f"E2-{area.lower()}", gz["E2", area]
        t, dist = m(g, "paper"), m(g, "paper", "total_distance_m")
        e2.append(f"{area} {t:.0f} s / {dist:.0f} m against the paper's Gazebo {float(ref['time_autonomous_s']):.0f} s / "
                  f"{float(ref['total_distance_m']):.0f} m ({_pct(t, float(ref['time_autonomous_s']))} / "
                  f"{_pct(dist, float(ref['total_distance_m']))})")  # fmt: skip
    lines.append("- **E2** (five programmed bottles, two laps of the tour, as the authors' waypoint publisher wraps "
                 "around) with μ: " + "; ".join(e2) + ".")
    lines.append(_tour_bullet(rows, groups))
    lines += ["- **Why ordering buys so little** is measured in the next section: the planned tour with every "
              "bottle known from the start bounds what any order can gain, before an online arbiter pays for "
              "finding the bottles one by one."]  # fmt: skip
    tour = [g for g in groups if any(r["group"] == g and r["arbiter"] == "tour" and r["replans"] for r in rows)]
    if tour:
        e1 = [r for r in rows if r["group"] == "E1" and r["arbiter"] == "tour"]
        lines += ["", f"The planner's time per re-plan is measured in the runs above: "
                  f"{statistics.fmean(r['replan_ms_mean'] for r in e1):.2f} ms on average in E1 (above 8 tracks the "
                  f"planner is insertion and 2-opt; the largest re-plan of any run took {max(r['replan_ms_max'] for r in e1):.0f} ms)"
                  + (f" and {m('cluster', 'tour', 'replan_ms_mean'):.2f} ms in the clusters." if "cluster" in tour else ".")]  # fmt: skip
    return lines, docs.joinpath(*PROV)


def _tour_bullet(rows: list[dict], groups: list[str]) -> str:
    """The tour arbiter against the greedy tracker, paired on the same policy and mission seed."""
    parts = []
    for g, where in (("E1", "the greedy tracker's in E1"), ("cluster", "in the dense clusters")):
        p = paired(rows, g, "tour", "tracking")
        if p:
            faster = sum(x["time_autonomous_s"] < y["time_autonomous_s"] for x, y in p)
            parts.append(f"{_ratio(p):.2f} × {where} (faster in {faster} of {len(p)} runs)")
    all_caught = all(x["captured_autonomous"] == x["bottles"] and y["captured_autonomous"] == y["bottles"]
                     for g in ("E1", "cluster") for x, y in paired(rows, g, "tour", "tracking"))  # fmt: skip
    text = ("- **The tour against the greedy tracker.** Paired on the same policy and mission (a ratio per run, "
            "then the mean), the tour's time is ")
    text += " and ".join(parts) + ". " + ("Both arbiters catch every bottle in both scenarios. " if all_caught else "")
    p = paired(rows, "drift", "tour", "tracking")
    if p:
        same = sum(x["captured_autonomous"] == y["captured_autonomous"] for x, y in p)
        more = sum(x["captured_autonomous"] > y["captured_autonomous"] for x, y in p)
        text += (f"In the drift scenario the tour catches as many as the greedy tracker in {same} of {len(p)} runs "
                 f"(more in {more}), at {_ratio(p):.2f} × its time. ")  # fmt: skip
    e3 = [(g.split("-")[1].capitalize(), paired(rows, g, "tour", "tracking")) for g in groups if g.startswith("E3")]
    if e3:
        text += ("With rendered frames, E3: " + " and ".join(f"{_ratio(p):.2f} × ({a})" for a, p in e3)
                 + f", over {len(e3[0][1])} runs each. ")  # fmt: skip
    nm = [(g, _mean(rows, g, "tour", "near_misses"), _mean(rows, g, "tracking", "near_misses")) for g in ("cluster", "E1")]
    text += "Near misses per run, tour against tracker: " + "; ".join(f"{g} {a:.1f} against {b:.1f}" for g, a, b in nm) + "."
    return text


def sac_perception(docs: Path) -> tuple[list[str], Path]:
    """The detector in the E3 loop, per range (``e3/perception.csv``, over every rendered run)."""
    stats = _rows(docs / "search_and_capture" / "e3" / "perception.csv")
    n = len(_rows(docs / "search_and_capture" / "e3" / "runs.csv"))
    f = lambda v, d: "–" if v in ("", "nan") else f"{float(v):.{d}f}"  # noqa: E731
    lines = [f"Perception measured in the E3 loop (all {n} rendered runs, `docs/search_and_capture/e3/perception.csv`). "
             "The detection rate counts the images that had the bottle inside them. The error is that of the world "
             "position the pipeline produced:", "",
             "| range [m] | images with the target in view | detection rate | detections | median error [m] | 90th percentile [m] |",
             "|---|---|---|---|---|---|"]  # fmt: skip
    lines += [f"| {r['range_m']} | {r['frames']} | {f(r['detection_rate'], 2)} | {r['detections']} | "
              f"{f(r['error_median_m'], 2)} | {f(r['error_p90_m'], 2)} |" for r in stats]  # fmt: skip
    return lines, docs.joinpath(*PROV)


SAC_SECTIONS = {"search-and-capture": _nth_table(0), "sac-speed": _nth_table(1), "sac-findings": sac_findings,
                "sac-perception": sac_perception}
