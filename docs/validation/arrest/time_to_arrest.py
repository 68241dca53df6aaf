#!/usr/bin/env python3
"""Time to arrest of constant_stress runs below the yield stress ratio (docs/validation.md).

  python3 docs/validation/arrest/time_to_arrest.py STUDY_DIR [STUDY_DIR ...] [--md FILE]
          [--csv FILE] [--png FILE]

Each STUDY_DIR is a gdem-study output folder (points/NAME/point.ini and points/NAME/run/thermo.csv).
From the production rows (phase = 1) of each point's thermo.csv:

- g(t): the shear strain accumulated in the current frame, g_0 = 0 at the start of production
  (its first row, where gdem-run resets F to I), g_{i+1} = g_i + (F_{i+1} F_i^-1)_xy: its slope
  is dv_x/dy, the shear rate gdem-run watches under imposed stress (docs/theory.md §6).
- I_W(t) = (g(t + W) - g(t)) / (2 W) * a sqrt(rho/p_ext): the inertial number of the mean rate
  over the window [t, t + W] (I is built on |D|, half of dv_x/dy in simple shear), W = 500
  sqrt(m/kn) (5 sqrt(m/(p a)) at p a/kn = 1e-4; 112 samples of 100 steps at dt = 0.02 tc).
- time to arrest t_a: the first production time after which |I_W| stays below I_c = 1e-5 (the
  shear rate 1e-5 of the flowing rate at I ~ 1, and gdem's own threshold of a flowing window in
  summary.json) for every window that fits in the run; a point is arrested when that quiet tail
  lasts at least 5 W to the end of the run, else it flows. t_a is given in sqrt(m/kn) (time
  since the shear stress was switched on) and as the strain g(t_a); t_a at I_c = 1e-4 is given
  beside it, to show how much the value depends on the threshold (the rate decays gradually).
- a point that does not arrest is creeping when summary.json does not call it flowing (its
  averaging window strains by less than 0.1, or I < 1e-5), flowing otherwise; both are reported
  with their mean I over the second half of production (the slope of g there, scaled as I_W),
  summary.json's I and the strain g reached at the end.

Per tau/p (and mu_s): the mean over the seeds +- half their difference (the standard error of
the mean of two). Writes a markdown table (--md, also printed), a CSV of the points (--csv) and
a figure (--png): time to arrest, strain, and the flowing points' I against tau/p, with the
paper's mu_1^0 marked (0.33 at mu_s = 0.3, 0.09 at mu_s = 0; docs/theory.md §7); with a single
tau/p, the strain traces alone with each t_a written on.
"""
import argparse
import configparser
import csv
import json
import math
import os
import sys

import numpy as np

W = 500.0  # window [sqrt(m/kn)]
I_C = 1e-5  # arrest threshold on |I_W|
I_C2 = 1e-4  # the looser threshold, for the sensitivity column
TAIL = 5  # a quiet tail of at least TAIL windows to the end of the run
MU10 = {0.3: 0.33, 0.0: 0.09}  # the paper's mu_1^0


def point_params(folder):
    c = configparser.ConfigParser(inline_comment_prefixes=("#",))
    c.read(os.path.join(folder, "point.ini"))
    g = lambda s, k, d: c.get(s, k, fallback=d)
    return {
        "tau_over_p": float(g("ensemble", "shear_stress_ratio", "0.5")),
        "mu_s": float(g("contact", "friction", "0.3")),
        "seed": int(g("system", "seed", "1")),
        "p": float(g("ensemble", "pressure", "1e-4")),
        "density": float(g("system", "density", str(6 / math.pi))),
        "N": int(g("system", "particles", "1000")),
    }


def read_thermo(path):
    with open(path) as f:
        rows = list(csv.DictReader(f))
    phase = np.array([int(r["phase"]) for r in rows])
    rows = rows[int(np.argmax(phase == 1)):]  # production: F = I at its first row
    t = np.array([float(r["time"]) for r in rows])
    F = np.array([[[float(r[f"F_{a}{b}"]) for b in "xyz"] for a in "xyz"] for r in rows])
    dg = [(F[i + 1] @ np.linalg.inv(F[i]))[0, 1] for i in range(len(F) - 1)]
    g = np.concatenate([[0.0], np.cumsum(dg)])
    return t - t[0], g, int(rows[-1]["step"]) - int(rows[0]["step"])


def first_quiet(t, iw, ic, tail):
    """Index of the first window start after which every |I_W| < ic, or None (tail too short)."""
    loud = np.nonzero(np.abs(iw) >= ic)[0]
    k = 0 if len(loud) == 0 else loud[-1] + 1
    if k >= len(iw) or t[-1] - t[k] < tail:
        return None
    return k


def analyse(folder):
    par = point_params(folder)
    t, g, steps = read_thermo(os.path.join(folder, "run", "thermo.csv"))
    scale = math.sqrt(par["density"] / par["p"]) / 2  # I per unit dv_x/dy (a = 1)
    n = int(np.searchsorted(t, W))  # samples in a window
    iw = (g[n:] - g[:-n]) / (t[n:] - t[:-n]) * scale
    k = first_quiet(t, iw, I_C, TAIL * W)
    k2 = first_quiet(t, iw, I_C2, TAIL * W)
    with open(os.path.join(folder, "run", "summary.json")) as f:
        summ = json.load(f)
    si = summ["steady"]["I"]
    out = dict(par, name=os.path.basename(folder), steps=steps, t_end=t[-1], strain_end=g[-1],
               I_summary=si["mean"] if si["mean"] is not None else math.nan,
               I_summary_err=si["stderr"] if si["stderr"] is not None else math.nan,
               trace=(t[::10], g[::10]))
    out["t_a2"] = t[k2] if k2 is not None else math.nan
    if k is not None:
        out.update(state="arrested", t_a=t[k], strain_a=g[k], I=math.nan)
    else:
        h = len(t) // 2
        out.update(state="flowing" if summ["flowing"] else "creeping", t_a=math.nan,
                   strain_a=math.nan, I=(g[-1] - g[h]) / (t[-1] - t[h]) * scale)
    return out


def mean_spread(v):
    v = [x for x in v if not math.isnan(x)]
    if not v:
        return math.nan, math.nan
    return float(np.mean(v)), (max(v) - min(v)) / 2 if len(v) > 1 else math.nan


def fmt(m, s, f="{:.0f}"):
    if math.isnan(m):
        return "-"
    return f.format(m) + ("" if math.isnan(s) else " ± " + f.format(s))


def tables(pts):
    lines = ["| mu_s | tau/p | seed | state | t_a [sqrt(m/kn)] | strain at t_a | t_a at I_c = 1e-4 "
             "| mean I (2nd half) | I of summary.json | strain reached | steps |",
             "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    for p in pts:
        lines.append(
            f"| {p['mu_s']:g} | {p['tau_over_p']:.2f} | {p['seed']} | {p['state']} | "
            f"{fmt(p['t_a'], math.nan)} | {fmt(p['strain_a'], math.nan, '{:.4f}')} | "
            f"{fmt(p['t_a2'], math.nan)} | {fmt(p['I'], math.nan, '{:.2e}')} | "
            f"{fmt(p['I_summary'], p['I_summary_err'], '{:.4f}')} | "
            f"{p['strain_end']:.3f} | {p['steps']} |")
    lines += ["", "| mu_s | tau/p | seeds: state | t_a [sqrt(m/kn)] | strain at t_a | "
              "t_a at I_c = 1e-4 | mean I of flowing seeds | strain reached |",
              "| --- | --- | --- | --- | --- | --- | --- | --- |"]
    keys = {(p["mu_s"], p["tau_over_p"]) for p in pts}
    for key in sorted(keys, key=lambda k: (-k[0], k[1])):
        grp = [p for p in pts if (p["mu_s"], p["tau_over_p"]) == key]
        arr = [p for p in grp if p["state"] == "arrested"]
        states = ", ".join(f"{sum(p['state'] == x for p in grp)} {x}"
                           for x in ("arrested", "creeping", "flowing")
                           if any(p["state"] == x for p in grp))
        lines.append(
            f"| {key[0]:g} | {key[1]:.2f} | {states} | "
            f"{fmt(*mean_spread([p['t_a'] for p in arr]))} | "
            f"{fmt(*mean_spread([p['strain_a'] for p in arr]), f='{:.4f}')} | "
            f"{fmt(*mean_spread([p['t_a2'] for p in grp]))} | "
            f"{fmt(*mean_spread([p['I'] for p in grp if p['state'] == 'flowing']), f='{:.2e}')} | "
            f"{fmt(*mean_spread([p['strain_end'] for p in grp]), f='{:.4f}')} |")
    return "\n".join(lines) + "\n"


def figure(pts, path, since):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    if len({p["tau_over_p"] for p in pts}) == 1:  # one tau/p: the traces alone, t_a written on
        fig, a0 = plt.subplots(figsize=(7.5, 5.5))
        ax = [a0]
    else:
        fig, axs = plt.subplots(2, 2, figsize=(11, 8.5))
        ax = [axs[0, 0], axs[0, 1], axs[1, 0], axs[1, 1]]
    colours = {0.3: "C0", 0.0: "C3", 0.1: "C2"}
    mus = sorted({p["mu_s"] for p in pts}, reverse=True)
    # (a) the strain traces, a colour per tau/p, a line style per mu_s
    cmap = plt.get_cmap("viridis")
    for j, mu in enumerate(mus):
        mine = [p for p in pts if p["mu_s"] == mu]
        taus = sorted({p["tau_over_p"] for p in mine})
        for p in mine:
            c = cmap(taus.index(p["tau_over_p"]) / max(len(taus) - 1, 1))
            t, g = p["trace"]
            ax[0].plot(t, g, color=c, lw=1, ls=("-", ":", "-.")[j % 3],
                       label=f"mu_s = {mu:g}, tau/p = {p['tau_over_p']:.2f}"
                       if p["seed"] == min(q["seed"] for q in mine) else None)
            if p["state"] == "arrested":
                ax[0].plot(p["t_a"], p["strain_a"], "kv", ms=5)
                if len(ax) == 1:
                    alt = "" if math.isnan(p["t_a2"]) else f" (I_c = 1e-4: {p['t_a2']:.4g})"
                    ax[0].annotate(f"seed {p['seed']}: t_a = {p['t_a']:.4g} sqrt(m/kn){alt}, "
                                   f"g = {p['strain_a']:.3g}", (p["t_a"], p["strain_a"]),
                                   xytext=(-12, -28), textcoords="offset points", ha="right", fontsize=8)
    ax[0].set_xscale("log")
    ax[0].set_yscale("log")
    ax[0].set_xlim(left=10)
    ax[0].set_xlabel(f"time since {since} [sqrt(m/kn)]")
    ax[0].set_ylabel("current-frame shear strain g")
    ax[0].set_title(("(a) " if len(ax) > 1 else "") + "strain against time (v: time to arrest)")
    ax[0].legend(fontsize=7, loc="upper left")
    ax[0].grid(alpha=0.3)
    n = sorted({p["N"] for p in pts})
    fig.suptitle(f"constant_stress, N = {', '.join(map(str, n))}, p a/kn = 1e-4, seeds "
                 f"{', '.join(map(str, sorted({p['seed'] for p in pts})))}; "
                 f"I_W: window W = {W:g} sqrt(m/kn)", fontsize=10)
    if len(ax) > 1:
        panels(ax, pts, mus, colours)
    fig.tight_layout()
    fig.savefig(path, dpi=120)


def panels(ax, pts, mus, colours):
    """(b)-(d) per tau/p: the seeds (small) and their mean ± half their difference."""
    from matplotlib.lines import Line2D

    for mu in mus:
        c = colours.get(mu, "k")
        mine = [p for p in pts if p["mu_s"] == mu]
        for i, key in ((1, "t_a"), (2, "strain"), (3, "I")):
            xs, ms, ss = [], [], []
            for tau in sorted({p["tau_over_p"] for p in mine}):
                grp = [p for p in mine if p["tau_over_p"] == tau]
                if key == "strain":
                    vals = [p["strain_a"] if p["state"] == "arrested" else p["strain_end"]
                            for p in grp]
                    for p, v in zip(grp, vals):
                        mk = {"arrested": "v", "creeping": "^", "flowing": "o"}[p["state"]]
                        ax[i].plot(tau, v, mk, ms=6, color=c,
                                   mfc=c if p["state"] == "arrested" else "none")
                    continue
                vals = [p[key] for p in grp if key != "I" or p["state"] == "flowing"]
                for v in vals:
                    ax[i].plot(tau, v, ".", color=c, alpha=0.5)
                m, s = mean_spread(vals)
                if not math.isnan(m):
                    xs.append(tau); ms.append(m); ss.append(0 if math.isnan(s) else s)
            if xs:
                ax[i].errorbar(xs, ms, yerr=ss, fmt="s", color=c, capsize=3, ms=5,
                               label=f"mu_s = {mu:g}: mean ± half the seeds' difference")
        for a in ax[1:]:
            if mu in MU10:
                a.axvline(MU10[mu], color=c, ls="--", lw=1)
    for mu in mus:
        mine = [p for p in pts if p["mu_s"] == mu]
        xs, ms_, ss = [], [], []
        for tau in sorted({p["tau_over_p"] for p in mine}):
            m, sp = mean_spread([p["t_a2"] for p in mine if p["tau_over_p"] == tau])
            if not math.isnan(m):
                xs.append(tau + 0.003); ms_.append(m); ss.append(0 if math.isnan(sp) else sp)
        if xs:
            ax[1].errorbar(xs, ms_, yerr=ss, fmt="D", mfc="none", color=colours.get(mu, "k"),
                           capsize=3, ms=5, label=f"mu_s = {mu:g}: with I_c = 1e-4 instead")
    taus = [p["tau_over_p"] for p in pts]
    for a in ax[1:]:
        a.set_xlim(min(taus) - 0.015, max(taus) + 0.015)
    ax[1].set_ylabel("time to arrest t_a [sqrt(m/kn)]")
    ax[1].set_title("(b) t_a: |I_W| < I_c from t_a on (filled: I_c = 1e-5)")
    ax[2].set_yscale("log")
    ax[2].set_ylabel("shear strain g")
    ax[2].set_title("(c) strain at t_a (filled v), at the end (^ creeping, o flowing)", fontsize=11)
    ax[3].set_ylabel("mean I over the second half of production")
    ax[3].set_title("(d) flowing points")
    if any(p["state"] == "flowing" for p in pts):
        ax[3].set_yscale("log")
    for a in ax[1:]:
        a.set_xlabel("tau/p")
        a.grid(alpha=0.3)
        h, l = a.get_legend_handles_labels()
        a.legend(h + [Line2D([], [], color="grey", ls="--", lw=1)], l + ["paper's mu_1^0"],
                 fontsize=7, loc="upper right" if a is ax[1] else "upper left")


def load(dirs):
    """analyse() of every completed point of the study folders; the others are named and left out."""
    pts = []
    for d in dirs:
        base = os.path.join(d, "points")
        for name in sorted(os.listdir(base)):
            if os.path.exists(os.path.join(base, name, "run", "summary.json")):
                pts.append(analyse(os.path.join(base, name)))
            else:
                print(f"{name}: not completed, left out", file=sys.stderr)
    return pts


def write_csv(path, pts, keys):
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(keys)
        for p in pts:
            w.writerow([f"{p[k]:.6g}" if isinstance(p[k], float) else p[k] for k in keys])


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("dirs", nargs="+")
    ap.add_argument("--md")
    ap.add_argument("--csv")
    ap.add_argument("--png")
    ap.add_argument("--since", default="the shear stress is on",
                    help="what the times count from, for the figure's axis")
    a = ap.parse_args()
    pts = load(a.dirs)
    pts.sort(key=lambda p: (-p["mu_s"], p["tau_over_p"], p["seed"]))
    md = tables(pts)
    print(md, end="")
    if a.md:
        open(a.md, "w").write(md)
    if a.csv:
        write_csv(a.csv, pts, ["mu_s", "tau_over_p", "seed", "N", "state", "t_a", "strain_a",
                               "t_a2", "I", "strain_end", "t_end", "steps"])
    if a.png:
        figure(pts, a.png, a.since)


if __name__ == "__main__":
    main()
