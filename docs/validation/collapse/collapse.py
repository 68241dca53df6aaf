#!/usr/bin/env python3
"""The vorticity-direction collapse of per_component_stress beside constant_stress.

  python3 docs/validation/collapse/collapse.py [OUT_DIR] [--md FILE] [--csv FILE] [--png FILE]

OUT_DIR holds the runs of docs/validation/collapse/collapse.sh ({per_component_stress,
constant_stress}_seed{1,2}/ with run.json and thermo.csv). From each run's production rows
(phase = 1; gdem-run resets F to I at the first of them):

- L_z/L_z0 = F_zz: the vorticity width of the cell (H = F H_0 is upper triangular, so H_zz is
  the distance between the cell's z faces) relative to its value L_z0 when the shear stress is
  switched on (L_z0: the initial cell side times the last preparation row's F_zz); L_x/L_x0 =
  F_xx and L_y/L_y0 = F_yy likewise;
- g: the shear strain accumulated in the current frame, g_{i+1} = g_i + (F_{i+1} F_i^-1)_xy
  (docs/theory.md §6), from 0 at the start of production;
- a run that stopped with gdem-run's cell collapse diagnosis (run.json status failed): the time
  at collapse, (last_good_step - first production step) dt in sqrt(m/kn), and the strain g of
  its last sample; per ensemble, the mean over the seeds +- half their difference; a completed
  run's I, mu_1 and N0/tau from its summary.json.

Writes a markdown table (--md, also printed), a CSV (--csv) and the figure (--png): L_z/L_z0
against g and against time, with the collapse width 2 (cutoff + skin) of the diagnosis marked.
"""
import argparse
import csv
import json
import math
import os
import re

import numpy as np

RUNS = [(e, s) for e in ("per_component_stress", "constant_stress") for s in (1, 2)]


def load(folder):
    run = json.load(open(os.path.join(folder, "run.json")))
    with open(os.path.join(folder, "thermo.csv")) as f:
        rows = list(csv.DictReader(f))
    phase = np.array([int(r["phase"]) for r in rows])
    first = int(np.argmax(phase == 1))
    # F is relative to the dilute start in preparation and reset to I at production's first row
    lz0 = run["derived"]["initial_cell_side"] * float(rows[first - 1]["F_zz"] if first else 1)
    rows = rows[first:]
    F = np.array([[[float(r[f"F_{a}{b}"]) for b in "xyz"] for a in "xyz"] for r in rows])
    dg = [(F[i + 1] @ np.linalg.inv(F[i]))[0, 1] for i in range(len(F) - 1)]
    t = np.array([float(r["time"]) for r in rows])
    step0 = int(rows[0]["step"])
    d = {
        "status": run["status"], "diagnosis": run.get("diagnosis", ""),
        "t": t - t[0], "g": np.concatenate([[0.0], np.cumsum(dg)]),
        "lx": F[:, 0, 0] / F[0, 0, 0], "ly": F[:, 1, 1] / F[0, 1, 1], "lz": F[:, 2, 2] / F[0, 2, 2],
        "phi": np.array([float(r["phi"]) for r in rows]),
        "lz0": lz0,
        "steps": int(rows[-1]["step"]) - step0,
    }
    d["summary"] = {}
    sp = os.path.join(folder, "summary.json")
    if os.path.exists(sp):
        st = json.load(open(sp))["steady"]
        d["summary"] = {k: (st[k]["mean"], st[k]["stderr"]) for k in ("I", "mu1", "N0_over_tau")}
    dt = run["derived"]["dt"]
    if d["status"] == "failed" and "collapse" in str(d["diagnosis"]):
        last = run.get("last_good_step")
        d["t_c"] = (int(last) - step0) * dt if last is not None else d["t"][-1]
        d["g_c"] = d["g"][-1]
        m = re.search(r"\(cutoff \+ skin\) = ([0-9.eE+-]+[0-9])", str(d["diagnosis"]))
        d["width"] = float(m.group(1)) if m else math.nan
    else:
        d["t_c"] = d["g_c"] = d["width"] = math.nan
    return d


def ms(v, f="{:.2f}"):
    v = [x for x in v if not math.isnan(x)]
    if not v:
        return "-"
    m = float(np.mean(v))
    return f.format(m) + (" ± " + f.format((max(v) - min(v)) / 2) if len(v) > 1 else "")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("out", nargs="?", default="out/collapse")
    ap.add_argument("--md")
    ap.add_argument("--csv")
    ap.add_argument("--png")
    a = ap.parse_args()
    runs = {}
    for e, s in RUNS:
        f = os.path.join(a.out, f"{e}_seed{s}")
        if all(os.path.exists(os.path.join(f, x)) for x in ("run.json", "thermo.csv")):
            runs[(e, s)] = load(f)
    lines = ["| ensemble | seed | status | production steps | time at collapse [sqrt(m/kn)] | "
             "strain g at collapse | L_z/L_z0 at the end | L_x/L_x0 | L_y/L_y0 | "
             "phi start -> end | "
             "I, mu_1, N0/tau (summary.json) |",
             "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    for (e, s), d in runs.items():
        tc = "-" if math.isnan(d["t_c"]) else f"{d['t_c']:.0f}"
        gc = "-" if math.isnan(d["g_c"]) else f"{d['g_c']:.3f}"
        lines.append(
            f"| {e} | {s} | {d['status']} | {d['steps']} | {tc} | {gc} | "
            f"{d['lz'][-1]:.3f} | {d['lx'][-1]:.3f} | {d['ly'][-1]:.3f} | "
            f"{d['phi'][0]:.4f} -> {d['phi'][-1]:.4f} | "
            + (", ".join(f"{m:.4f} ± {e:.4f}" for m, e in d["summary"].values()) or "-") + " |")
    lines += ["", "| ensemble | runs collapsed | time at collapse [sqrt(m/kn)] | "
              "strain g at collapse | strain g reached |", "| --- | --- | --- | --- | --- |"]
    for e in ("per_component_stress", "constant_stress"):
        ds = [d for (ee, _), d in runs.items() if ee == e]
        if not ds:
            continue
        nc = sum(not math.isnan(d["t_c"]) for d in ds)
        lines.append(f"| {e} | {nc} of {len(ds)} | {ms([d['t_c'] for d in ds], '{:.0f}')} | "
                     f"{ms([d['g_c'] for d in ds])} | {ms([d['g'][-1] for d in ds])} |")
    md = "\n".join(lines) + "\n"
    print(md, end="")
    if a.md:
        open(a.md, "w").write(md)
    if a.csv:
        with open(a.csv, "w", newline="") as f:
            w = csv.writer(f)
            w.writerow(["ensemble", "seed", "status", "steps", "t_collapse", "g_collapse",
                        "g_end", "Lz_end_over_Lz0", "Lx_end_over_Lx0", "Ly_end_over_Ly0",
                        "phi_start", "phi_end", "collapse_width", "Lz0"])
            for (e, s), d in runs.items():
                w.writerow([e, s, d["status"], d["steps"], f"{d['t_c']:.6g}", f"{d['g_c']:.6g}",
                            f"{d['g'][-1]:.6g}", f"{d['lz'][-1]:.6g}", f"{d['lx'][-1]:.6g}",
                            f"{d['ly'][-1]:.6g}", f"{d['phi'][0]:.6g}", f"{d['phi'][-1]:.6g}",
                            f"{d['width']:.6g}", f"{d['lz0']:.6g}"])
    if a.png:
        figure(runs, a.png)


def figure(runs, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(1, 2, figsize=(12, 4.6))
    style = {"per_component_stress": "C3", "constant_stress": "C0"}
    for (e, s), d in runs.items():
        c = style[e]
        ls = "-" if s == 1 else "--"
        lab = f"{e}, seed {s}" + (" (collapse)" if not math.isnan(d["t_c"]) else "")
        for i, x in enumerate((d["g"], d["t"])):
            ax[i].plot(x, d["lz"], color=c, ls=ls, lw=1.3, label=lab)
            if e == "per_component_stress" and s == 1:
                for k, col in (("lx", "C1"), ("ly", "C2")):
                    ax[i].plot(x, d[k], color=col, ls=":", lw=1,
                               label=f"per_component, seed 1: L_{k[1]}/L_{k[1]}0")
            if not math.isnan(d["t_c"]):
                ax[i].plot(x[-1], d["lz"][-1], "x", color="k", ms=8)
                if not math.isnan(d["width"]):
                    ax[i].axhline(d["width"] / d["lz0"], color="grey", lw=0.8, ls="-.")
    ax[0].set_xlabel("current-frame shear strain g")
    ax[1].set_xlabel("time since the shear stress is on [sqrt(m/kn)]")
    for a in ax:
        a.set_ylabel("cell width / its value at the start of production")
        a.grid(alpha=0.3)
        a.set_ylim(bottom=0)
    ax[0].set_title("L_z/L_z0 against strain (x: collapse; dash-dot: 2 (cutoff + skin))")
    ax[1].set_title("against time")
    ax[0].legend(fontsize=7, loc="upper left")
    fig.suptitle("mu_s = 0.3, tau/p = 0.5, p a/kn = 1e-4, N = 2000: per_component_stress "
                 "(the paper's eq. 2.10d as printed) against constant_stress", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=120)


if __name__ == "__main__":
    main()
