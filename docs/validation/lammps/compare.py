#!/usr/bin/env python3
"""Steady means and blocking errors of constant-volume shear runs by LAMMPS and gdem.

usage: compare.py [--discard STRAIN] [--csv FILE] [--erate R] RUN...
  RUN is LABEL=PATH: PATH is a LAMMPS OUT.ts written by benchmarks/lammps/shear_const_volume.in
  or a gdem-run output folder (its thermo.csv, production rows). Runs with the same LABEL are
  realisations of one state point and are pooled.

Both codes' stresses are compressive positive with shear along x and gradient along y, so
tau = -sigma_xy, mu_1 = tau/p, N1/p = (s_yy - s_xx)/p and N2/p = (s_zz - s_yy)/p. The strain is
dv_x/dy times the time (LAMMPS erate t, gdem F_xy); rows below --discard are dropped.
Z_touch = 2 (touching pairs)/N in both codes. Errors: Flyvbjerg-Petersen blocking of each series
(the largest estimate over the levels with at least 16 blocks); a ratio's series is linearised,
(tau_i - mu p_i)/p. Pooled over seeds: the mean of the seeds' means, with the larger of the
propagated in-run error and half the seed-to-seed spread (|a - b|/2 for two seeds).
"""
import argparse
import csv
import math
import os
import sys

KEYS = ("p", "mu1", "Z_touch", "N1_p", "N2_p")


def read_lammps(path):
    rows = []
    for line in open(path):
        if line.startswith("#") or not line.strip():
            continue
        step, strain, sxx, syy, szz, sxy, _sxz, _syz, zt, phi = map(float, line.split()[:10])
        rows.append(dict(strain=strain, sxx=sxx, syy=syy, szz=szz, sxy=sxy, zt=zt, phi=phi))
    return rows


def read_gdem(folder):
    rows = []
    with open(os.path.join(folder, "thermo.csv")) as f:
        for r in csv.DictReader(f):
            if int(float(r["phase"])) != 1:
                continue
            rows.append(dict(strain=float(r["F_xy"]), sxx=float(r["sigma_xx"]),
                             syy=float(r["sigma_yy"]), szz=float(r["sigma_zz"]),
                             sxy=float(r["sigma_xy"]), touching=float(r["touching"]),
                             Z=float(r["Z"]), contacts=float(r["contacts"]), phi=float(r["phi"])))
    for r in rows:  # Z = 2 contacts/N, so N = 2 contacts/Z
        r["zt"] = r["touching"] * r["Z"] / r["contacts"] if r["contacts"] > 0 else float("nan")
    return rows


def blocking_error(x):
    """Largest Flyvbjerg-Petersen estimate over levels with at least 16 blocks."""
    best, n = 0.0, len(x)
    while n >= 16:
        m = sum(x) / n
        c0 = sum((v - m) ** 2 for v in x) / n
        best = max(best, math.sqrt(c0 / (n - 1)))
        x = [(x[2 * i] + x[2 * i + 1]) / 2 for i in range(n // 2)]
        n = len(x)
    return best


def run_stats(rows):
    mean = lambda key: sum(r[key] for r in rows) / len(rows)
    p_i = [(r["sxx"] + r["syy"] + r["szz"]) / 3 for r in rows]
    p = sum(p_i) / len(p_i)
    series = {
        "mu1": ([-r["sxy"] for r in rows], "tau"),
        "N1_p": ([r["syy"] - r["sxx"] for r in rows], "n1"),
        "N2_p": ([r["szz"] - r["syy"] for r in rows], "n2"),
    }
    out = {"p": (p, blocking_error(p_i))}
    for key, (num, _) in series.items():
        ratio = (sum(num) / len(num)) / p
        lin = [(a - ratio * b) / p for a, b in zip(num, p_i)]
        out[key] = (ratio, blocking_error(lin))
    zt = [r["zt"] for r in rows]
    out["Z_touch"] = (sum(zt) / len(zt), blocking_error(zt))
    out["phi"] = (mean("phi"), 0.0)
    out["strain"] = (rows[-1]["strain"] - rows[0]["strain"], 0.0)
    return out


def pool(stats):
    out = {}
    for key in stats[0]:
        vals = [s[key][0] for s in stats]
        errs = [s[key][1] for s in stats]
        n = len(vals)
        m = sum(vals) / n
        prop = math.sqrt(sum(e * e for e in errs)) / n
        spread = (max(vals) - min(vals)) / 2 if n > 1 else 0.0
        out[key] = (m, max(prop, spread))
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("runs", nargs="+")
    ap.add_argument("--discard", type=float, default=1.0)
    ap.add_argument("--csv")
    ap.add_argument("--erate", type=float, help="dv_x/dy, to print the paper's I = (erate/2) sqrt(rho/p)")
    a = ap.parse_args()
    groups = {}
    for spec in a.runs:
        label, path = spec.split("=", 1)
        rows = read_gdem(path) if os.path.isdir(path) else read_lammps(path)
        kept = [r for r in rows if r["strain"] >= a.discard]
        if len(kept) < 32:
            sys.exit(f"compare.py: {path}: {len(kept)} rows past strain {a.discard}, need 32")
        groups.setdefault(label, []).append(run_stats(kept))
    writer = csv.writer(open(a.csv, "w", newline="")) if a.csv else None
    if writer:
        keys = KEYS + (("I",) if a.erate else ())
        writer.writerow(["label", "runs", "phi"] + [f"{k}{s}" for k in keys for s in ("", "_err")])
    for label, stats in groups.items():
        s = pool(stats)
        if a.erate:
            p, dp = s["p"]
            s["I"] = (a.erate / 2 * math.sqrt(6 / math.pi / p), a.erate / 4 * math.sqrt(6 / math.pi / p) * dp / p)
        print(f"{label:8s} n={len(stats)} phi={s['phi'][0]:.4f} strain={s['strain'][0]:.2f} " +
              " ".join(f"{k}={s[k][0]:.5g}({s[k][1]:.2g})" for k in KEYS + ("I",) if k in s))
        if writer:
            writer.writerow([label, len(stats), f"{s['phi'][0]:.5f}"] +
                            [f"{s[k][i]:.6g}" for k in keys for i in (0, 1)])


if __name__ == "__main__":
    main()
