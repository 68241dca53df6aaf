#!/usr/bin/env python3
"""System size: each point of a larger-N study (or of another variant, whose tangential parameters
are named where they are not the paper's) beside the N = 2000 points of the same (mu_s, tau/p) in
docs/validation/paper_n2000 (docs/validation.md, "System size").

  python3 docs/validation/size/compare.py BIG_DIR SMALL_ROOT

BIG_DIR: a study folder (points/NAME/run/summary.json) or a folder of summaries/NAME.json.
SMALL_ROOT: the folder holding mu0/, mu0.1/, mu0.3/, each a study folder or one with summaries/.
The seeds of either system are pooled (pool_seeds.pool_values); z = (big - small) / combined
error. Flowing points only.
"""
import math
import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "ensembles"))
from pool_seeds import pool_values  # noqa: E402
from from_stress import certified, summaries, value  # noqa: E402

KEYS = (("I", "I", 4), ("phi", "phi", 4), ("mu1", "mu_1", 4), ("Z", "Z", 3),
        ("N1_over_tau", "N1/tau", 3), ("N0_over_tau", "N0/tau", 3))


# Tangential contact parameters named in a row when they differ from the paper's.
TANGENTIAL = (("contact.kt_over_kn", "kt/kn", 1.0),
              ("contact.gamma_t_over_gamma_n", "gamma_t/gamma_n", 0.5))


def key(s):
    """(mu_s, tau/p, the tangential parameters): variants of one point are not pooled."""
    prm = s["parameters"]
    return (float(prm["contact.friction"]), float(prm["ensemble.shear_stress_ratio"]),
            *(float(prm.get(k, paper)) for k, _, paper in TANGENTIAL))


def label(xs):
    """N, the number of seeds pooled and the tangential parameters that are not the paper's."""
    prm = xs[0]["parameters"]
    other = [f", {name} = {float(prm[k]):.4g}" for k, name, paper in TANGENTIAL
             if k in prm and float(prm[k]) != paper]
    seeds = "" if len(xs) == 1 else f" ({len(xs)} seeds)"
    return f"{prm['system.particles']}{seeds}" + "".join(other)


def main(big, small_root):
    small = {}
    for d in sorted(os.listdir(small_root)):
        if d.startswith("mu") and os.path.isdir(os.path.join(small_root, d)):
            for s in summaries(os.path.join(small_root, d)).values():
                if s.get("flowing"):
                    small.setdefault(key(s)[:2], []).append(s)
    head = ["mu_s", "tau/p", "N"] + [name for _, name, _ in KEYS] + ["certified"]
    print("| " + " | ".join(head) + " |")
    print("| --- " * len(head) + "|")
    bigs = {}
    for s in summaries(big).values():
        if s.get("flowing"):
            bigs.setdefault(key(s), []).append(s)
    for k in sorted(bigs):
        if k[:2] not in small:
            continue
        ss, bs = small[k[:2]], bigs[k]
        rows = [[f"{k[0]:g}", f"{k[1]:g}", label(ss)], [f"{k[0]:g}", f"{k[1]:g}", label(bs)]]
        for q, _, d in KEYS:
            a = pool_values([value(x, q) for x in ss])
            b = pool_values([value(x, q) for x in bs])
            rows[0].append(f"{a[0]:.{d}f}({round(a[1] * 10 ** d)})")
            err = math.hypot(a[1], b[1])
            z = (b[0] - a[0]) / err if err > 0 else float("nan")
            rows[1].append(f"{b[0]:.{d}f}({round(b[1] * 10 ** d)}) z {z:+.1f}")
        rows[0].append("/".join(certified(x) for x in ss))
        rows[1].append("/".join(certified(x) for x in bs))
        for r in rows:
            print("| " + " | ".join(r) + " |")


if __name__ == "__main__":
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    main(sys.argv[1], sys.argv[2])
