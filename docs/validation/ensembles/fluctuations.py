#!/usr/bin/env python3
"""The fluctuations of the two ensembles in their steady windows (docs/validation.md, "The fixed
cell's pressure distribution near yield"): the fixed cell's pressure (p / p_ext: mean, median,
their ratio beside the exp(var(ln p) / 2) of a log-normal distribution, standard deviation,
skewness; mu_1 as the ratio of the means of -sigma_xy and p and as that of their medians) and
the stress-controlled cell's shear rate and volume fraction.

  python3 docs/validation/ensembles/fluctuations.py DIR [DIR ...] [--mu_s X] [--md F] [--png F]

Each DIR is a gdem-run output folder (summary.json and thermo.csv) or a study folder (its
points/*/run); --mu_s keeps the runs of that friction. The samples are the production samples
from the summary's steady_start_step on. Each statistic's error is the standard error over
eight consecutive blocks of the window. The figure's right panel is logarithmic: values at or
below zero are left out of it (the tables hold them).
"""
import csv
import glob
import json
import math
import os
import sys

import numpy as np

BLOCKS = 8


def runs(d):
    """The gdem-run output folders under d."""
    if os.path.isfile(os.path.join(d, "summary.json")):
        return [d]
    found = glob.glob(os.path.join(d, "points", "*", "run", "summary.json"))
    if not found:
        sys.exit(f"{d}: neither a gdem-run output folder nor a study folder with finished points")
    return sorted(os.path.dirname(f) for f in found)


def parameters(d):
    return json.load(open(os.path.join(d, "summary.json")))["parameters"]


def window(d):
    """{column: [values]} of the steady window of one run."""
    start = json.load(open(os.path.join(d, "summary.json")))["steady_start_step"]
    keep = ("p", "sigma_xy", "phi", "gamma_dot")
    cols = {k: [] for k in keep}
    with open(os.path.join(d, "thermo.csv")) as f:
        r = csv.reader(f)
        head = next(r)
        ix = {k: head.index(k) for k in keep + ("step", "phase")}
        for row in r:
            if row[ix["phase"]] != "1" or int(row[ix["step"]]) < start:
                continue
            for k in keep:
                cols[k].append(float(row[ix[k]]))
    return cols


mean, sd, median = np.mean, np.std, np.median  # sd: the population standard deviation


def skew(x):
    s = sd(x)
    return float(np.mean((np.asarray(x) - mean(x)) ** 3) / s**3) if s > 0 else 0.0


def blocked(f, x):
    """(f(x), standard error of f over BLOCKS consecutive blocks)."""
    n = len(x) // BLOCKS
    vals = [f(x[i * n:(i + 1) * n]) for i in range(BLOCKS)]
    return f(x), sd(vals) / math.sqrt(BLOCKS - 1)


def lognormal_tail(x):
    return math.exp(sd(np.log(x)) ** 2 / 2) - 1


def ratio_of(f):
    """mu_1 from (p, -sigma_xy) pairs as f(-sigma_xy) / f(p)."""
    return lambda pairs: f(pairs[:, 1]) / f(pairs[:, 0])


def stats(d, par):
    c = window(d)
    row = {
        "N": int(par["system.particles"]),
        "seed": int(par["system.seed"]),
        "mu_s": float(par["contact.friction"]),
        "ensemble": par["ensemble.type"],
        "samples": len(c["p"]),
    }
    if len(c["p"]) < 4 * BLOCKS:
        sys.exit(f"{d}: {len(c['p'])} samples in the steady window, too few")
    if row["ensemble"] == "constant_volume":
        p = np.asarray(c["p"]) / float(par["ensemble.pressure"])
        if p.min() <= 0:
            sys.exit(f"{d}: a sample with p <= 0 in the steady window")
        pairs = np.column_stack([c["p"], -np.asarray(c["sigma_xy"])])
        row.update(series=p, phi=float(par["ensemble.volume_fraction"]), p_mean=blocked(mean, p),
                   p_median=blocked(median, p), p_tail=blocked(lambda x: mean(x) / median(x) - 1, p),
                   p_lognormal=blocked(lognormal_tail, p), p_sd=blocked(sd, p), p_skew=blocked(skew, p),
                   mu_means=blocked(ratio_of(mean), pairs), mu_medians=blocked(ratio_of(median), pairs))
    else:
        rate = np.asarray(c["gamma_dot"]) / mean(c["gamma_dot"])
        row.update(series=rate, tau=float(par["ensemble.shear_stress_ratio"]), rate_sd=blocked(sd, rate),
                   rate_skew=blocked(skew, rate), phi_sd=blocked(sd, c["phi"]),
                   rate_tail=blocked(lambda x: mean(x) / median(x) - 1, rate))
    return row


def fmt(v, digits=3):
    return f"{v[0]:.{digits}f}({v[1]:.{digits}f})"


def table(rows):
    cv = [r for r in rows if r["ensemble"] == "constant_volume"]
    cs = [r for r in rows if r["ensemble"] != "constant_volume"]
    out = []
    if cv:
        out += ["| mu_s | N | seed | phi | samples | p / p_ext mean | median | mean / median - 1 "
                "| exp(var ln p / 2) - 1 | sd | skewness | mu_1 of means | mu_1 of medians |",
                "| --- " * 13 + "|"]
        out += [f"| {r['mu_s']:g} | {r['N']} | {r['seed']} | {r['phi']:.5f} | {r['samples']} | "
                f"{fmt(r['p_mean'])} | {fmt(r['p_median'])} | {fmt(r['p_tail'])} | {fmt(r['p_lognormal'])} | "
                f"{fmt(r['p_sd'])} | {fmt(r['p_skew'], 2)} | {fmt(r['mu_means'], 4)} | {fmt(r['mu_medians'], 4)} |"
                for r in cv]
    if cs:
        out += [""] if cv else []
        out += ["| mu_s | tau/p | N | seed | samples | gamma_dot sd / mean | mean / median - 1 | skewness "
                "| phi sd |",
                "| --- " * 9 + "|"]
        out += [f"| {r['mu_s']:g} | {r['tau']:g} | {r['N']} | {r['seed']} | {r['samples']} | {fmt(r['rate_sd'])} | "
                f"{fmt(r['rate_tail'])} | {fmt(r['rate_skew'], 2)} | {fmt(r['phi_sd'], 5)} |"
                for r in cs]
    return "\n".join(out) + "\n"


def plot(rows, png):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(1, 3, figsize=(14, 4.2), constrained_layout=True)
    sizes = sorted({r["N"] for r in rows})
    colour = {n: f"C{i}" for i, n in enumerate(sizes)}
    panels = ((0, True, "p / p_ext, fixed cell", (0, 3)),
              (1, False, "gamma_dot / mean, stress-controlled cell", (0.4, 1.6)))
    for k, fixed, xlabel, span in panels:
        for n in sizes:
            sel = [r for r in rows if r["N"] == n and (r["ensemble"] == "constant_volume") == fixed]
            if sel:
                ax[k].hist(np.concatenate([r["series"] for r in sel]), bins=80, range=span, density=True,
                           histtype="step", color=colour[n],
                           label=f"N = {n} ({len(sel)} run{'s' if len(sel) > 1 else ''})")
        ax[k].axvline(1, color="grey", lw=0.8, ls=":")
        ax[k].set_xlabel(xlabel)
        ax[k].set_ylabel("probability density")
        ax[k].legend(fontsize=8)
    for key, marker, label in (("p_sd", "o", "sd of p / p_ext (fixed cell)"),
                               ("p_skew", "s", "skewness of p (fixed cell)"),
                               ("p_tail", "^", "mean / median - 1 of p (fixed cell)"),
                               ("rate_sd", "D", "sd of gamma_dot / mean (stress-controlled)")):
        sel = [r for r in rows if key in r and r[key][0] > 0]
        if sel:
            ax[2].errorbar([r["N"] * (1 + 0.02 * (r["seed"] - 1)) for r in sel], [r[key][0] for r in sel],
                           yerr=[r[key][1] for r in sel], fmt=marker, ms=4, capsize=2, label=label)
    if len(sizes) > 1:
        for key, style, label, power in (("p_sd", "k--", "sd of p at the smallest N times (N0 / N)^(1/2)", 0.5),
                                         ("p_tail", "k:", "mean / median - 1 at the smallest N times N0 / N", 1)):
            ref = [r[key][0] for r in rows if key in r and r["N"] == sizes[0]]
            if ref:
                ax[2].plot(sizes, [mean(ref) * (sizes[0] / n) ** power for n in sizes], style, lw=0.8, label=label)
    ax[2].set_xscale("log")
    ax[2].set_yscale("log")
    ax[2].set_xticks(sizes, [str(n) for n in sizes])
    ax[2].minorticks_off()
    ax[2].set_xlabel("N")
    ax[2].set_ylabel("width and tail (positive values)")
    ax[2].set_ylim(3e-4, 4)
    ax[2].legend(fontsize=7, loc="lower left")
    frictions = ", ".join(f"{m:g}" for m in sorted({r["mu_s"] for r in rows}))
    fig.suptitle(f"steady-state fluctuations, mu_s = {frictions}: "
                 "each ensemble's histogram pooled over its runs at each N")
    fig.savefig(png, dpi=130)


def main(args):
    opt = {"--md": None, "--png": None, "--mu_s": None}
    dirs = []
    i = 0
    while i < len(args):
        if args[i] in opt:
            if i + 1 >= len(args):
                sys.exit(__doc__)
            opt[args[i]] = args[i + 1]
            i += 2
        elif args[i].startswith("-"):
            sys.exit(__doc__)
        else:
            dirs.append(args[i])
            i += 1
    if not dirs:
        sys.exit(__doc__)
    try:
        mu_s = None if opt["--mu_s"] is None else float(opt["--mu_s"])
    except ValueError:
        sys.exit(f"--mu_s {opt['--mu_s']}: not a number")
    chosen = [(r, par) for d in dirs for r in runs(d) for par in [parameters(r)]
              if mu_s is None or abs(float(par["contact.friction"]) - mu_s) < 1e-12]
    if not chosen:
        sys.exit("no runs of that friction")
    rows = sorted((stats(r, par) for r, par in chosen),
                  key=lambda r: (r["ensemble"], r["mu_s"], r["N"], r.get("phi", 0), r["seed"]))
    t = table(rows)
    if opt["--md"]:
        with open(opt["--md"], "w") as f:
            f.write(t)
    print(t, end="")
    if opt["--png"]:
        plot(rows, opt["--png"])


if __name__ == "__main__":
    main(sys.argv[1:])
