#!/usr/bin/env python3
"""The paper's study at a small size: mu_1(I) and phi(I) under controlled pressure and shear stress.

Runs gdem-run at several shear stress ratios tau/p (constant_stress, mu_s, p = 1e-4), then prints
a table of the steady I, phi, mu_1 (with standard errors) beside the paper's fits
(Srivastava et al. 2020, docs/theory.md §7), writes results.csv and a plot results.svg, and runs
gdem-calibrate on the summaries when it is built.

usage: study.py [--gdem-run PATH] [--particles N] [--steps S] [--ratios 0.2,0.4,...]
                [--friction MU] [--out DIR] [--seed K]
"""
import argparse
import csv
import json
import math
import os
import subprocess
import sys

PAPER = {  # mu_s: (mu1_0, A1, alpha1, phi0, A4, alpha4) read off the paper (docs/theory.md §7)
    0.3: (0.33, 0.573, 0.70, 0.59, 0.230, 0.92),
    0.0: (0.09, 0.530, 0.37, 0.63, 0.272, 0.82),
}


def fits(mu_s, i):
    p = PAPER.get(round(mu_s, 6))
    if p is None or i is None or i <= 0:
        return float("nan"), float("nan")
    return p[0] + p[1] * i ** p[2], p[3] - p[4] * i ** p[5]


def svg_plot(rows, mu_s, path):
    """mu_1(I) and phi(I): measured points with error bars and the paper's fit curves."""
    w, h, m = 860, 360, 55
    pw = (w - 3 * m) / 2
    flowing = [r for r in rows if r["flowing"] and r["I"] > 0]
    imin = min([r["I"] for r in flowing] + [0.01]) / 2
    imax = max([r["I"] for r in flowing] + [0.3]) * 2
    lx = lambda i, x0: x0 + (math.log10(i) - math.log10(imin)) / (math.log10(imax) - math.log10(imin)) * pw
    out = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" font-family="sans-serif" font-size="12">',
           '<rect width="100%" height="100%" fill="white"/>']
    panels = [("mu_1", "mu1", 0.2, 0.8, 0), ("phi", "phi", 0.45, 0.62, 1)]
    for title, key, ylo, yhi, k in panels:
        x0 = m + k * (pw + m)
        ly = lambda y: h - m - (y - ylo) / (yhi - ylo) * (h - 2 * m)
        out.append(f'<rect x="{x0}" y="{m}" width="{pw}" height="{h-2*m}" fill="none" stroke="black"/>')
        out.append(f'<text x="{x0 + pw/2}" y="{m-10}" text-anchor="middle">{title} vs I (mu_s = {mu_s})</text>')
        out.append(f'<text x="{x0 + pw/2}" y="{h-15}" text-anchor="middle">I (log scale)</text>')
        for t in [ylo + j * (yhi - ylo) / 4 for j in range(5)]:
            out.append(f'<text x="{x0-5}" y="{ly(t)+4}" text-anchor="end">{t:.2f}</text>')
        e = math.floor(math.log10(imin))
        while 10 ** e <= imax:
            if 10 ** e >= imin:
                out.append(f'<text x="{lx(10**e, x0)}" y="{h-m+15}" text-anchor="middle">1e{e}</text>')
            e += 1
        pts = []
        for j in range(101):
            i = 10 ** (math.log10(imin) + j / 100 * (math.log10(imax) - math.log10(imin)))
            y = fits(mu_s, i)[k]
            if not math.isnan(y) and ylo <= y <= yhi:
                pts.append(f"{lx(i, x0):.1f},{ly(y):.1f}")
        if pts:
            out.append(f'<polyline points="{" ".join(pts)}" fill="none" stroke="gray" stroke-dasharray="4,3"/>')
        for r in flowing:
            x, y, ey = lx(r["I"], x0), ly(r[key]), r[key + "_err"]
            out.append(f'<line x1="{x}" x2="{x}" y1="{ly(r[key]-ey)}" y2="{ly(r[key]+ey)}" stroke="crimson"/>')
            out.append(f'<circle cx="{x}" cy="{y}" r="4" fill="crimson"/>')
    out.append(f'<text x="{w-m}" y="{h-30}" text-anchor="end" fill="gray">dashed: paper fit; dots: gdem</text>')
    out.append("</svg>")
    with open(path, "w") as f:
        f.write("\n".join(out))


def main():
    here = os.path.dirname(os.path.abspath(__file__))
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--gdem-run", default=os.path.join(here, "..", "build", "release", "examples", "gdem-run"))
    ap.add_argument("--particles", type=int, default=500)
    ap.add_argument("--steps", type=int, default=100000)
    ap.add_argument("--ratios", default="0.2,0.4,0.45,0.5,0.55,0.6")
    ap.add_argument("--friction", type=float, default=0.3)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--out", default="out/study")
    a = ap.parse_args()
    ratios = [float(x) for x in a.ratios.split(",")]
    os.makedirs(a.out, exist_ok=True)
    rows = []
    for k, ratio in enumerate(ratios):
        folder = os.path.join(a.out, f"tau_over_p_{ratio:g}")
        print(f"=== state point {k+1}/{len(ratios)}: mu_s = {a.friction}, tau/p = {ratio}, "
              f"N = {a.particles}, {a.steps} steps -> {folder}", file=sys.stderr, flush=True)
        cmd = [a.gdem_run, f"--system.particles={a.particles}", f"--system.seed={a.seed}",
               f"--contact.friction={a.friction}", "--ensemble.type=constant_stress",
               "--ensemble.pressure=1e-4", f"--ensemble.shear_stress_ratio={ratio}",
               f"--run.steps={a.steps}", f"--run.output={folder}", "--run.overwrite=true"]
        rc = subprocess.call(cmd, stdout=subprocess.DEVNULL)
        run = json.load(open(os.path.join(folder, "run.json")))
        row = {"tau_over_p": ratio, "status": run["status"], "flowing": False,
               "phi": float("nan"), "phi_err": 0.0, "I": float("nan"), "I_err": 0.0,
               "mu1": float("nan"), "mu1_err": 0.0, "diagnosis": run.get("diagnosis", "")}
        if rc == 0:
            s = json.load(open(os.path.join(folder, "summary.json")))
            st = s["steady"]
            num = lambda x: float("nan") if x is None else float(x)  # JSON null: not flowing
            row.update(flowing=bool(s["flowing"]), phi=num(st["phi"]["mean"]),
                       phi_err=num(st["phi"]["stderr"]), I=num(st["I"]["mean"]),
                       I_err=num(st["I"]["stderr"]), mu1=num(st["mu1"]["mean"]),
                       mu1_err=num(st["mu1"]["stderr"]))
            if not row["flowing"]:  # arrested: report the stress-based ratio |sigma_xy|/p
                row["mu1"] = num(st["stress_shear_ratio"]["mean"])
                row["mu1_err"] = num(st["stress_shear_ratio"]["stderr"])
        rows.append(row)

    print()
    print(f"Steady states, constant_stress, mu_s = {a.friction}, p a/kn = 1e-4, N = {a.particles}"
          f" (paper: Srivastava et al. 2020 fits, docs/theory.md §7)")
    hdr = f"{'tau/p':>6} {'status':>10} {'flowing':>8} {'I':>18} {'phi':>18} {'mu_1':>18} {'mu_1 fit(I)':>11} {'phi fit(I)':>10}"
    print(hdr)
    print("-" * len(hdr))
    # mu_1 of an arrested run is the stress ratio |sigma_xy|/p (the rate-based one is 0/0).
    for r in rows:
        mf, pf = fits(a.friction, r["I"]) if r["flowing"] else (float("nan"), float("nan"))
        pm = lambda k: (f"{r[k]:.4f} ± {r[k+'_err']:.4f}" if not math.isnan(r[k]) else "-")
        print(f"{r['tau_over_p']:>6.2f} {r['status']:>10} {str(r['flowing']):>8} {pm('I'):>18} "
              f"{pm('phi'):>18} {pm('mu1'):>18} {mf:>11.4f} {pf:>10.4f}")
        if r["diagnosis"]:
            print(f"       diagnosis: {r['diagnosis']}")
    with open(os.path.join(a.out, "results.csv"), "w", newline="") as f:
        wr = csv.DictWriter(f, fieldnames=list(rows[0].keys()))
        wr.writeheader()
        wr.writerows(rows)
    svg_plot(rows, a.friction, os.path.join(a.out, "results.svg"))
    print(f"\nwrote {a.out}/results.csv and {a.out}/results.svg")
    cal = os.path.join(os.path.dirname(a.gdem_run), "gdem-calibrate")
    if os.path.exists(cal):
        summaries = [os.path.join(a.out, f"tau_over_p_{r['tau_over_p']:g}", "summary.json")
                     for r in rows if r["flowing"]]
        if len(summaries) >= 3:
            print("\ngdem-calibrate on the flowing state points:")
            sys.stdout.flush()
            subprocess.call([cal] + summaries)


if __name__ == "__main__":
    main()
