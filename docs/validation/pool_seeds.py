#!/usr/bin/env python3
"""Markdown table of a gdem-study study.csv with the seeds of each (mu_s, tau/p) pooled.

usage: pool_seeds.py STUDY_CSV
Points are grouped by their name without the seed (e.g. seed1_cell_mass0 -> cell_mass0), so a
study that sweeps another key keeps its values apart.
Completed points of regime flowing only (a study.csv without the regime column: summary.json's
flowing flag). Pooled value: the mean over seeds; error: the larger of the
propagated standard error and half the seed-to-seed spread. At mu_s = 0 and 0.3 the paper's
curves (docs/theory.md §7) at the pooled I are given beside.
"""
import collections
import csv
import math
import re
import sys

PAPER = {0.0: (0.09, 0.530, 0.37, 0.63, 0.272, 0.82), 0.3: (0.33, 0.573, 0.70, 0.59, 0.230, 0.92)}


def pool_values(pairs):
    """(mean, error) of seeds' (value, error) pairs: the mean; the larger of the propagated
    error and half the spread (also used by table1.py and ensembles/from_stress.py)."""
    v = [m for m, _ in pairs]
    prop = math.sqrt(sum(e * e for _, e in pairs)) / len(v)
    return sum(v) / len(v), max(prop, (max(v) - min(v)) / 2)


def pool(rows, key):
    return pool_values([(float(r[key]), float(r[key + "_err"])) for r in rows])


def f(m, e, d):
    return f"{m:.{d}f}({round(e * 10 ** d)})"


def main():
    rows = [r for r in csv.DictReader(open(sys.argv[1]))
            if r["status"] == "completed"
            and (r.get("regime") or ("flowing" if r["flowing"] == "true" else "")) == "flowing"]
    groups = collections.defaultdict(list)
    for r in rows:
        rest = re.sub(r"_?seed\d+_?", "_", r["point"]).strip("_")
        groups[(float(r["mu_s"]), float(r["tau_over_p"]), rest)].append(r)
    print("| point | mu_s | tau/p | seeds | I | phi | mu_1 | paper mu_1(I) | paper phi(I) | N1/tau | N0/tau |")
    print("| --- " * 11 + "|")
    for (mu, t, name), rs in sorted(groups.items()):
        i, di = pool(rs, "I")
        paper = "- | -"
        if mu in PAPER:
            m0, a1, x1, p0, a4, x4 = PAPER[mu]
            paper = f"{m0 + a1 * i ** x1:.3f} | {p0 - a4 * i ** x4:.3f}"
        cells = [f(*pool(rs, "phi"), 4), f(*pool(rs, "mu1"), 4), paper,
                 f(*pool(rs, "N1_over_tau"), 3), f(*pool(rs, "N0_over_tau"), 3)]
        print(f"| {name} | {mu:g} | {t:g} | {len(rs)} | {f(i, di, 4)} | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
