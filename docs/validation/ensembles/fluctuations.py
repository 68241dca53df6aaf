#!/usr/bin/env python3
"""The fluctuations of the two ensembles in their steady windows: the fixed cell's pressure
(p / p_ext: mean, median, their ratio beside the exp(var(ln p) / 2) of a log-normal
distribution, standard deviation, skewness; mu_1 as the ratio of the means of -sigma_xy and p and
as that of their medians) and the stress-controlled cell's shear
rate and volume fraction (docs/validation.md, "Ensemble equivalence at N = 2000, 4000 and 10000").

  python3 docs/validation/ensembles/fluctuations.py DIR [DIR ...] [--mu_s X] [--md F] [--png F]

Each DIR is a gdem-run output folder (summary.json and thermo.csv) or a study folder (its
points/*/run); --mu_s keeps the runs of that friction. The samples are the production samples from the summary's steady_start_step on.
Each statistic's error is the standard error over eight consecutive blocks of the window.
"""
import csv
import glob
import json
import math
import os
import sys

BLOCKS = 8


def runs(d):
    """The gdem-run output folders under d."""
    if os.path.isfile(os.path.join(d, "summary.json")):
        return [d]
    found = sorted(os.path.dirname(f) for f in glob.glob(os.path.join(d, "points", "*", "run", "summary.json")))
    if not found:
        sys.exit(f"{d}: neither a gdem-run output folder nor a study folder with finished points")
    return found


def window(d):
    """(parameters, {column: [values]}) of the steady window of one run."""
    s = json.load(open(os.path.join(d, "summary.json")))
    start = s["steady_start_step"]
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
    return s["parameters"], cols


def mean(x):
    return sum(x) / len(x)


def sd(x):
    m = mean(x)
    return math.sqrt(sum((v - m) ** 2 for v in x) / len(x))


def skew(x):
    m, s = mean(x), sd(x)
    return sum((v - m) ** 3 for v in x) / len(x) / s**3 if s > 0 else 0.0


def median(x):
    y = sorted(x)
    n = len(y)
    return y[n // 2] if n % 2 else 0.5 * (y[n // 2 - 1] + y[n // 2])


def blocked(f, x):
    """(f(x), standard error of f over BLOCKS consecutive blocks)."""
    n = len(x) // BLOCKS
    vals = [f(x[i * n:(i + 1) * n]) for i in range(BLOCKS)]
    return f(x), sd(vals) / math.sqrt(BLOCKS - 1)


def rel(x):
    m = mean(x)
    return [v / m for v in x]


def stats(d):
    par, c = window(d)
    row = {
        "run": d,
        "N": int(par["system.particles"]),
        "seed": int(par["system.seed"]),
        "mu_s": float(par["contact.friction"]),
        "ensemble": par["ensemble.type"],
        "samples": len(c["p"]),
    }
    if len(c["p"]) < 4 * BLOCKS:
        sys.exit(f"{d}: {len(c['p'])} samples in the steady window, too few")
    if row["ensemble"] == "constant_volume":
        p = [v / float(par["ensemble.pressure"]) for v in c["p"]]
        row["series"] = p
        row["p_mean"] = blocked(mean, p)
        row["p_median"] = blocked(median, p)
        row["p_tail"] = blocked(lambda x: mean(x) / median(x) - 1, p)
        row["p_lognormal"] = blocked(lambda x: math.exp(sd([math.log(v) for v in x]) ** 2 / 2) - 1, p)
        pairs = list(zip(c["p"], [-v for v in c["sigma_xy"]]))
        row["mu_means"] = blocked(lambda x: mean([t for _, t in x]) / mean([q for q, _ in x]), pairs)
        row["mu_medians"] = blocked(lambda x: median([t for _, t in x]) / median([q for q, _ in x]), pairs)
        row["p_sd"] = blocked(sd, p)
        row["p_skew"] = blocked(skew, p)
    else:
        row["tau"] = float(par["ensemble.shear_stress_ratio"])
        rate = rel(c["gamma_dot"])
        row["series"] = rate
        row["rate_sd"] = blocked(sd, rate)
        row["rate_skew"] = blocked(skew, rate)
        row["phi_sd"] = blocked(sd, c["phi"])
        row["rate_tail"] = blocked(lambda x: mean(x) / median(x) - 1, rate)
    return row


def fmt(v, digits=3):
    return f"{v[0]:.{digits}f}({v[1]:.{digits}f})"


def table(rows):
    cv = [r for r in rows if r["ensemble"] == "constant_volume"]
    cs = [r for r in rows if r["ensemble"] != "constant_volume"]
    out = []
    if cv:
        out += [
            "| mu_s | N | seed | samples | p / p_ext mean | median | mean / median - 1 | exp(var ln p / 2) - 1 "
            "| sd | skewness | mu_1 of means | mu_1 of medians |",
            "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |",
        ]
        out += [
            f"| {r['mu_s']:g} | {r['N']} | {r['seed']} | {r['samples']} | {fmt(r['p_mean'])} | {fmt(r['p_median'])} | "
            f"{fmt(r['p_tail'])} | {fmt(r['p_lognormal'])} | {fmt(r['p_sd'])} | {fmt(r['p_skew'], 2)} | "
            f"{fmt(r['mu_means'], 4)} | {fmt(r['mu_medians'], 4)} |"
            for r in cv
        ]
    if cs:
        out += [""] if cv else []
        out += [
            "| mu_s | tau/p | N | seed | samples | gamma_dot sd / mean | mean / median - 1 | skewness | phi sd |",
            "| --- | --- | --- | --- | --- | --- | --- | --- | --- |",
        ]
        out += [
            f"| {r['mu_s']:g} | {r['tau']:g} | {r['N']} | {r['seed']} | {r['samples']} | {fmt(r['rate_sd'])} | "
            f"{fmt(r['rate_tail'])} | {fmt(r['rate_skew'], 2)} | {fmt(r['phi_sd'], 5)} |"
            for r in cs
        ]
    return "\n".join(out) + "\n"


def plot(rows, png):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(1, 3, figsize=(14, 4.2), constrained_layout=True)
    sizes = sorted({r["N"] for r in rows})
    colour = {n: f"C{i}" for i, n in enumerate(sizes)}
    for k, ens, xlabel in ((0, "constant_volume", "p / p_ext, fixed cell"),
                           (1, "constant_stress", "gamma_dot / mean, stress-controlled cell")):
        for n in sizes:
            sel = [r for r in rows if r["N"] == n and (r["ensemble"] == "constant_volume") == (ens == "constant_volume")]
            if not sel:
                continue
            x = [v for r in sel for v in r["series"]]
            ax[k].hist(x, bins=80, range=(0, 3) if k == 0 else (0.4, 1.6), density=True, histtype="step",
                       color=colour[n], label=f"N = {n} ({len(sel)} run{'s' if len(sel) > 1 else ''})")
        ax[k].axvline(1, color="grey", lw=0.8, ls=":")
        ax[k].set_xlabel(xlabel)
        ax[k].set_ylabel("probability density")
        ax[k].legend(fontsize=8)
    for key, marker, label in (("p_sd", "o", "sd of p / p_ext (fixed cell)"),
                               ("p_skew", "s", "skewness of p (fixed cell)"),
                               ("p_tail", "^", "mean / median - 1 of p (fixed cell)"),
                               ("rate_sd", "D", "sd of gamma_dot / mean (stress-controlled)")):
        sel = [r for r in rows if key in r]
        if not sel:
            continue
        ax[2].errorbar([r["N"] * (1 + 0.02 * (r["seed"] - 1)) for r in sel], [r[key][0] for r in sel],
                       yerr=[r[key][1] for r in sel], fmt=marker, ms=4, capsize=2, label=label)
    ref = [r for r in rows if "p_sd" in r and r["N"] == sizes[0]]
    if ref and len(sizes) > 1:
        s0 = mean([r["p_sd"][0] for r in ref])
        ax[2].plot(sizes, [s0 * math.sqrt(sizes[0] / n) for n in sizes], "k--", lw=0.8,
                   label="sd of p at the smallest N times (N0 / N)^(1/2)")
    ref = [r for r in rows if "p_tail" in r and r["N"] == sizes[0]]
    if ref and len(sizes) > 1:
        t0 = mean([r["p_tail"][0] for r in ref])
        ax[2].plot(sizes, [t0 * sizes[0] / n for n in sizes], "k:", lw=0.8,
                   label="mean / median - 1 at the smallest N times N0 / N")
    ax[2].set_xscale("log")
    ax[2].set_yscale("log")
    ax[2].set_xticks(sizes, [str(n) for n in sizes])
    ax[2].minorticks_off()
    ax[2].set_xlabel("N")
    frictions = ", ".join(f"{m:g}" for m in sorted({r["mu_s"] for r in rows}))
    fig.suptitle(f"steady-state fluctuations, mu_s = {frictions}: each ensemble's histogram pooled over its runs at each N")
    ax[2].set_ylim(3e-4, 4)
    ax[2].legend(fontsize=7, loc="lower left")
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
    md, png = opt["--md"], opt["--png"]
    rows = sorted((stats(r) for d in dirs for r in runs(d)), key=lambda r: (r["ensemble"], r["mu_s"], r["N"], r["seed"]))
    if opt["--mu_s"] is not None:
        try:
            rows = [r for r in rows if abs(r["mu_s"] - float(opt["--mu_s"])) < 1e-12]
        except ValueError:
            sys.exit(f"--mu_s {opt['--mu_s']}: not a number")
    if not rows:
        sys.exit("no runs of that friction")
    t = table(rows)
    if md:
        with open(md, "w") as f:
            f.write(t)
    print(t, end="")
    if png:
        plot(rows, png)


if __name__ == "__main__":
    main(sys.argv[1:])
