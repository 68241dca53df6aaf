#!/usr/bin/env python3
"""The low-I end of mu_1(I) and phi(I): the pressure_shear_rate points of a low-I study beside the
constant_stress points of docs/validation/paper_n2000, and the fits of mu_1 = mu_1^0 + A1 I^alpha1
and phi = phi_0 - A4 I^alpha4 with and without the low-I points, and of I <= 0.1 alone (docs/validation.md,
"Down to I = 1e-3").

  python3 docs/validation/low_inertia/low_inertia.py LOW_DIR [LOW_DIR ...] CS_ROOT [--md F] [--png F]

LOW_DIR: a low-I study folder (study.csv, points/NAME/run/summary.json or summaries/NAME.json);
several (e.g. one per seed) are taken together.
CS_ROOT: the folder holding mu0/ and mu0.3/ (study folders or their committed copies).
Points of regime flowing (study.csv) enter the fits; gdem-calibrate (GDEM_CALIBRATE, or the
build tree's) fits them, seeds of one state point combined, with the errors of I.
"""
import argparse
import csv
import importlib.machinery
import importlib.util
import os
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.normpath(os.path.join(HERE, "..", "..", ".."))
sys.path.insert(0, os.path.join(HERE, ".."))
from table1 import law, pm  # noqa: E402


def load_study_module():
    path = os.path.join(ROOT, "scripts", "gdem-study")
    loader = importlib.machinery.SourceFileLoader("gdem_study", path)
    spec = importlib.util.spec_from_loader("gdem_study", loader)
    mod = importlib.util.module_from_spec(spec)
    loader.exec_module(mod)
    return mod


GS = load_study_module()
I_MAX = 0.1  # the third fit: the quasi-static end only


def summary_file(d, name):
    for f in (os.path.join(d, "points", name, "run", "summary.json"),
              os.path.join(d, "summaries", name + ".json")):
        if os.path.isfile(f):
            return f
    return None


def rows(d, mu_s):
    """study.csv rows of d at mu_s with regime flowing, each with its summary file."""
    out = []
    with open(os.path.join(d, "study.csv"), newline="") as fh:
        for r in csv.DictReader(fh):
            if r["status"] == "completed" and r["regime"] == "flowing" and \
                    abs(float(r["mu_s"]) - mu_s) < 1e-9:
                r["file"] = summary_file(d, r["point"])
                if r["file"]:
                    out.append(r)
    return out


def calibrate(files):
    cal = os.environ.get("GDEM_CALIBRATE") or os.path.join(
        ROOT, "build", "release", "examples", "gdem-calibrate")
    pr = subprocess.run([cal, "--i-errors"] + files, capture_output=True, text=True, check=True)
    fits = GS.parse_calibrate(pr.stdout)
    return next(iter(fits.values())) if fits else {}


def cell(f, key):
    v, e = f.get(key), f.get(key + "_err")
    if v is not None and e == 0:  # gdem-calibrate prints three decimals: below 0.0005
        return f"{v:.3f} (< 0.0005)"
    return pm(v, e)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("low", nargs="+")
    ap.add_argument("cs_root")
    ap.add_argument("--md")
    ap.add_argument("--png")
    a = ap.parse_args()
    lines = ["| mu_s | points | mu_1^0 | A1 | alpha1 | chi2/dof | phi_0 | A4 | alpha4 | chi2/dof |",
             "| --- " * 10 + "|"]
    data = {}
    for mu_s in (0.0, 0.3):
        cs = rows(os.path.join(a.cs_root, f"mu{mu_s:g}"), mu_s)
        low = [r for d in a.low for r in rows(d, mu_s)]
        low.sort(key=lambda r: (float(r["I"]), int(r["seed"])))
        data[mu_s] = (cs, low)
        paper = GS.paper_curve(mu_s)
        below = [r for r in cs + low if float(r["I"]) <= I_MAX]
        for label, sel in (("constant_stress", cs), ("constant_stress + low I", cs + low),
                           (f"constant_stress + low I, I <= {I_MAX:g}", below)):
            if not sel:
                continue
            f = calibrate([r["file"] for r in sel])
            m, p = f.get("mu1", {}), f.get("phi", {})
            data.setdefault(("fit", mu_s, label), (m, p))
            lines.append(f"| {mu_s:g} | {label} ({len(sel)} runs) | {cell(m, 'offset')} | "
                         f"{cell(m, 'amplitude')} | {cell(m, 'exponent')} | "
                         f"{m.get('reduced_chi2', float('nan')):.3g} | {cell(p, 'offset')} | "
                         f"{cell(p, 'amplitude')} | {cell(p, 'exponent')} | "
                         f"{p.get('reduced_chi2', float('nan')):.3g} |")
        if paper:
            (m0, a1, x1), (p0, a4, x4) = paper["mu1"], paper["phi"]
            lines.append(f"| {mu_s:g} | paper | {m0:g} | {a1:g} | {x1:g} | - | {p0:g} | {a4:g} | "
                         f"{x4:g} | - |")
    lines += ["", "| mu_s | point | seed | ensemble | steps | strain | certified | I | mu_1 | "
              "paper mu_1(I) | phi | paper phi(I) |", "| --- " * 12 + "|"]
    for mu_s in (0.0, 0.3):
        paper = GS.paper_curve(mu_s)
        for r in data[mu_s][1]:
            i = float(r["I"])
            cert = "yes" if r["steady_state_found"] == "true" and r["plateau_found"] == "true" \
                else "no"
            lines.append(
                f"| {mu_s:g} | {r['point']} | {r['seed']} | {r['ensemble']} | {r['steps']} | "
                f"{float(r['strain_in_window']):.2f} | {cert} | "
                f"{pm(i, float(r['I_err']))} | {pm(float(r['mu1']), float(r['mu1_err']))} | "
                f"{law('mu1', paper['mu1'], i):.4f} | "
                f"{pm(float(r['phi']), float(r['phi_err']))} | {law('phi', paper['phi'], i):.4f} |")
    text = "\n".join(lines) + "\n"
    if a.md:
        open(a.md, "w").write(text)
    print(text, end="")
    if a.png:
        plot(data, a.png)


def plot(data, png):
    plt = GS.import_pyplot()
    import numpy as np
    fig, ax = plt.subplots(1, 2, figsize=(10, 4.2))
    colours = {0.0: "tab:blue", 0.3: "tab:red"}
    grid = np.logspace(-3.3, -0.3, 200)
    for mu_s, c in colours.items():
        cs, low = data[mu_s]
        paper = GS.paper_curve(mu_s)
        for k, (key, name) in enumerate((("mu1", "mu_1"), ("phi", "phi"))):
            for sel, marker, lab in ((cs, "o", "constant_stress"), (low, "s", "pressure_shear_rate")):
                if not sel:
                    continue
                x = [float(r["I"]) for r in sel]
                y = [float(r[key]) for r in sel]
                ex = [float(r["I_err"]) for r in sel]
                ey = [float(r[key + "_err"]) for r in sel]
                filled = [r["steady_state_found"] == "true" and r["plateau_found"] == "true"
                          for r in sel]
                for xi, yi, exi, eyi, fi in zip(x, y, ex, ey, filled):
                    ax[k].errorbar(xi, yi, xerr=exi, yerr=eyi, fmt=marker, color=c, ms=5,
                                   mfc=c if fi else "white", capsize=2)
                ax[k].plot([], [], marker, color=c, label=f"mu_s = {mu_s:g}, {lab}")
            ax[k].plot(grid, [law(key, paper[key], i) for i in grid], "--", color=c, lw=1,
                       label=f"paper, mu_s = {mu_s:g}")
            for fit, style, lab, top in (("constant_stress + low I", "-", "fit with low I", 0.6),
                                         (f"constant_stress + low I, I <= {I_MAX:g}", ":",
                                          f"fit of I <= {I_MAX:g}", I_MAX)):
                f = data.get(("fit", mu_s, fit), ({}, {}))[k]
                if all(q in f for q in ("offset", "amplitude", "exponent")):
                    g = [i for i in grid if i <= top]
                    ax[k].plot(g, [law(key, (f["offset"], f["amplitude"], f["exponent"]), i)
                                   for i in g], style, color=c, lw=1.2,
                               label=f"{lab}, mu_s = {mu_s:g}")
            ax[k].set_xscale("log")
            ax[k].set_xlabel("I (|D| a / sqrt(p/rho))")
            ax[k].set_ylabel(name)
    ax[0].legend(fontsize=7, loc="upper left")
    fig.suptitle("N = 2000, p a/kn = 1e-4; open symbols: not certified steady (errors are lower "
                 "bounds)", fontsize=9)
    fig.tight_layout()
    fig.savefig(png, dpi=130)


if __name__ == "__main__":
    main()
