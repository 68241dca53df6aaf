#!/usr/bin/env python3
"""The constant_volume study at the state points a constant_stress study reached, and the
comparison of the two (docs/validation.md, "Ensemble equivalence").

  python3 docs/validation/ensembles/from_stress.py write DIR TAU [TAU ...] [--mu_s M] [--seeds S,...]
  python3 docs/validation/ensembles/from_stress.py compare DIR CV_DIR [--mu_s M]

write: for each tau/p, the seeds of DIR's points are pooled: phi and the imposed
dv_x/dy = 2 gamma_dot (gamma_dot = |D|, summary.json's, so that |D| matches) become one
constant_volume point with DIR's friction, N and sample interval, run until its stress is
certified steady (until_steady watches p and sigma_xy under constant_volume).
compare: each constant_volume point beside the constant_stress tau/p it came from: p / p_ext,
mu_1 and I with their errors and z = difference / combined error; the seeds of one (phi,
dv_x/dy) also pooled in a row of their own.
DIR may be a study folder (points/NAME/run/summary.json) or a folder of committed summaries
(summaries/NAME.json); --mu_s keeps its points of that friction only (for a folder of several).
"""
import configparser
import csv
import json
import math
import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
from pool_seeds import pool_values  # noqa: E402


def summaries(d):
    """{point name: summary.json} of a study folder or of a summaries/ folder."""
    out = {}
    pts = os.path.join(d, "points")
    if os.path.isdir(pts):
        for n in sorted(os.listdir(pts)):
            f = os.path.join(pts, n, "run", "summary.json")
            if os.path.isfile(f):
                out[n] = json.load(open(f))
    sm = os.path.join(d, "summaries")
    if os.path.isdir(sm):
        for f in sorted(os.listdir(sm)):
            if f.endswith(".json"):
                out.setdefault(f[:-5], json.load(open(os.path.join(sm, f))))
    return out


def value(s, key):
    v = (s.get("steady") or {}).get(key) or {}
    m, e = v.get("mean"), v.get("stderr")
    return (m, e if isinstance(e, (int, float)) else 0.0) if isinstance(m, (int, float)) else None


def by_tau(d, mu_s=None):
    """{tau/p: [summary, ...]} of the flowing points of a constant_stress folder."""
    out = {}
    for s in summaries(d).values():
        prm = s.get("parameters") or {}
        if mu_s is not None and float(prm.get("contact.friction", "nan")) != mu_s:
            continue
        if s.get("flowing") and prm.get("ensemble.type", "constant_stress") == "constant_stress":
            out.setdefault(float(prm["ensemble.shear_stress_ratio"]), []).append(s)
    return out


def certified(s):
    return "yes" if s.get("steady_state_found") and s.get("plateau_found") else "no"


def cv_groups(cv, mu_s=None):
    """{(phi, dv_x/dy): [summary, ...]} of the constant_volume points of a folder (its seeds)."""
    out = {}
    for s in summaries(cv).values():
        prm = s.get("parameters") or {}
        if "ensemble.volume_fraction" not in prm or s.get("flowing") is None:
            continue
        if mu_s is not None and float(prm.get("contact.friction", "nan")) != mu_s:
            continue
        at = (float(prm["ensemble.volume_fraction"]), float(prm["ensemble.shear_rate"]))
        out.setdefault(at, []).append(s)
    return out


def nearest_tau(pts, phi):
    """(tau/p, summaries) of the constant_stress point of by_tau() whose pooled phi is nearest."""
    return min(pts.items(), key=lambda kv: abs(pool_values([value(x, "phi") for x in kv[1]])[0] - phi))


def write(d, taus, mu_s=None, seeds=None):
    pts = by_tau(d, mu_s)
    rows = []
    for t in taus:
        ss = pts.get(t)
        if not ss:
            sys.exit(f"{d}: no flowing constant_stress point at tau/p = {t:g}")
        phi = pool_values([value(s, "phi") for s in ss])
        rate = pool_values([value(s, "gamma_dot") for s in ss])
        rows.append((t, phi[0], 2 * rate[0], len(ss)))
    prm = next(iter(pts.values()))[0]["parameters"]
    print(f"# constant_volume at the (phi, dv_x/dy = 2 |D|) that constant_stress reached in {d}")
    print("# (seeds pooled): " + "; ".join(f"tau/p {t:g} -> phi {p:.5f}, dv_x/dy {r:.6g} "
                                           f"({n} seeds)" for t, p, r, n in rows))
    print(f"#   python3 docs/validation/ensembles/from_stress.py write {d} "
          + " ".join(f"{t:g}" for t in taus) + ("" if mu_s is None else f" --mu_s {mu_s:g}")
          + ("" if seeds is None else f" --seeds {','.join(seeds)}"))
    print("\n[study]")
    n = int(prm["system.particles"])
    print(f"name = ensembles_mu{float(prm['contact.friction']):g}" + ("" if n == 2000 else f"_N{n}")
          + ("" if seeds is None else "_seeds" + "_".join(seeds)))
    print(f"mu_s = {prm['contact.friction']}")
    print(f"N = {prm['system.particles']}")
    print("seeds = " + ("1" if seeds is None else ", ".join(seeds)))
    print("target_strain = 40\nmin_steps = 400000\nmax_steps = 6000000\nuntil_steady = true")
    print("\n[ensemble]\ntype = constant_volume")
    print("volume_fraction = " + ", ".join(f"{p:.5f}" for _, p, _, _ in rows))
    print(f"shear_rate = {rows[0][2]:.6g}")
    print(f"\n[run]\nsample_every = {prm.get('run.sample_every', 100)}")
    for _, p, r, _ in rows[1:]:
        print(f"\n[study ensemble.volume_fraction={p:.5f}]\nensemble.shear_rate = {r:.6g}")


def compare(d, cv, mu_s=None):
    pts = by_tau(d, mu_s)
    print("| mu_s | tau/p | phi | dv_x/dy | p / p_ext CS / CV (z) | mu_1 CS / CV (z) | I CS / CV (z) "
          "| CV certified | CV seed |")
    print("| --- " * 9 + "|")
    for (phi, rate), cvs in cv_groups(cv).items():
        t, ss = nearest_tau(pts, phi)
        pext = float(ss[0]["parameters"]["ensemble.pressure"])
        rows = [(c, [c]) for c in cvs] + ([(None, cvs)] if len(cvs) > 1 else [])
        for one, group in rows:
            cells = [f"{float(group[0]['parameters']['contact.friction']):g}", f"{t:g}", f"{phi:.5f}",
                     f"{rate:.4g}"]
            for key, scale in (("p", 1 / pext), ("mu1", 1), ("I", 1)):
                a = pool_values([value(x, key) for x in ss])
                b = pool_values([value(x, key) for x in group])
                a = (a[0] * scale, a[1] * scale)
                b = (b[0] * scale, b[1] * scale)
                err = math.hypot(a[1], b[1])
                z = (b[0] - a[0]) / err if err > 0 else float("nan")
                cells.append(f"{a[0]:.4f}({a[1]:.4f}) / {b[0]:.4f}({b[1]:.4f}) ({z:+.1f})")
            cells.append("/".join(certified(x) for x in group))
            cells.append(str(one["parameters"].get("system.seed", "1")) if one is not None
                         else f"{len(group)} pooled")
            print("| " + " | ".join(cells) + " |")


if __name__ == "__main__":
    args, mu, seeds = sys.argv[1:], None, None
    if "--mu_s" in args:
        i = args.index("--mu_s")
        if i + 1 >= len(args):
            sys.exit("--mu_s needs a friction coefficient")
        mu = float(args[i + 1])
        del args[i:i + 2]
    if "--seeds" in args:
        i = args.index("--seeds")
        seeds = args[i + 1].split(",") if i + 1 < len(args) else []
        if not seeds or not all(x.strip().isdigit() for x in seeds):
            sys.exit("--seeds needs a comma-separated list of whole numbers, e.g. 1,2,3")
        seeds = [x.strip() for x in seeds]
        del args[i:i + 2]
    if len(args) >= 3 and args[0] == "write":
        write(args[1], [float(x) for x in args[2:]], mu, seeds)
    elif len(args) == 3 and args[0] == "compare":
        compare(args[1], args[2], mu)
    else:
        sys.exit(__doc__)
