#!/usr/bin/env python3
"""Distribution of the time to arrest over seeds, per N or per tau/p (docs/validation.md).

  python3 docs/validation/arrest/distribution.py STUDY_DIR [STUDY_DIR ...] [--by N|tau_over_p]
      [--N N] [--md FILE] [--csv FILE] [--png FILE]

The STUDY_DIRs are gdem-study output folders of one mu_s and several seeds, and either one tau/p
and several N (--by N, the default; e.g. docs/validation/arrest/distribution.ini) or one N and
several tau/p (--by tau_over_p; e.g. distance.ini; --N keeps the points of that N only). Each
point's time to arrest t_a and its state are
those of time_to_arrest.py (same folder). A run that has not arrested by the end of production
is censored there: the survival S(t), the fraction of runs still flowing at time t, is exact
up to the common end time t_end, and the median is given when at least half the runs arrested.

Per group (N or tau/p) and threshold (I_c = 1e-5 and the looser 1e-4 of time_to_arrest.py): the runs and how
many arrested; the median, mean and standard deviation of t_a over the arrested runs (the
coefficient of variation std/mean is 1 for the memoryless exponential distribution); the mean of
log10 t_a with its standard error; the strain at t_a. Between pairs of groups: the two-sided
Mann-Whitney U test on t_a (normal approximation with ties), censored runs ranked last (tied at
t_end). The figure shows S(t) per group, t_a against N or tau/p, and the strain at t_a against
t_a.
"""
import argparse
import math
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import time_to_arrest as tta  # noqa: E402


T0 = 300.0  # left edge of the survival plot [sqrt(m/kn)]
THRESHOLDS = (("t_a", tta.I_C), ("t_a2", tta.I_C2))  # key of analyse()'s output, I_c


LABEL = {"N": "N", "tau_over_p": "tau/p"}


def grouped(pts, by):
    out = {}
    for p in pts:
        out.setdefault(p[by], []).append(p)
    return dict(sorted(out.items()))


def name(by, v):
    return f"{v:.2f}" if by == "tau_over_p" else f"{v}"


def arrest_times(grp, key="t_a"):
    """t_a of each run (key: t_a or t_a2), censored runs at +inf, and the common end time."""
    t_end = min(p["t_end"] for p in grp)
    return np.array([p[key] if math.isfinite(p[key]) else math.inf for p in grp]), t_end


def mann_whitney(a, b):
    """Two-sided U test, normal approximation with tie correction; returns (U of a, p)."""
    x = np.concatenate([a, b])
    order = np.argsort(x, kind="stable")
    xs = x[order]
    ranks = np.empty(len(x))
    ties = 0.0
    i = 0
    while i < len(xs):
        j = i
        while j + 1 < len(xs) and xs[j + 1] == xs[i]:
            j += 1
        ranks[order[i:j + 1]] = (i + j) / 2 + 1
        ties += (j - i + 1) ** 3 - (j - i + 1)
        i = j + 1
    n1, n2 = len(a), len(b)
    n = n1 + n2
    u = ranks[:n1].sum() - n1 * (n1 + 1) / 2
    var = n1 * n2 / 12 * ((n + 1) - ties / (n * (n - 1)))
    z = (u - n1 * n2 / 2) / math.sqrt(var) if var > 0 else 0.0
    return u, math.erfc(abs(z) / math.sqrt(2))


def strain_at(p, key):
    """The strain g at the time to arrest of this threshold."""
    if key == "t_a":
        return p["strain_a"]
    t, g = p["trace"]
    return float(np.interp(p[key], t, g))


def stats(grp, key="t_a"):
    t, t_end = arrest_times(grp, key)
    arr = t[np.isfinite(t)]
    strain = np.array([strain_at(p, key) for p in grp if math.isfinite(p[key])])
    n, k = len(t), len(arr)
    med = float(np.median(t))  # inf when half or more are censored
    lg = np.log10(arr)
    nan = math.nan
    return dict(
        runs=n, arrested=k, t_end=t_end, median=med if math.isfinite(med) else nan,
        mean=float(arr.mean()) if k else nan, std=float(arr.std(ddof=1)) if k > 1 else nan,
        min=float(arr.min()) if k else nan, max=float(arr.max()) if k else nan,
        log_mean=float(lg.mean()) if k else nan,
        log_se=float(lg.std(ddof=1) / math.sqrt(k)) if k > 1 else nan,
        strain_median=float(np.median(strain)) if k else nan,
        strain_min=float(strain.min()) if k else nan,
        strain_max=float(strain.max()) if k else nan)


def f(v, fmt="{:.0f}"):
    return "-" if v is None or (isinstance(v, float) and math.isnan(v)) else fmt.format(v)


def fixed(pts, by):
    """What the groups share: 'tau/p = 0.35' (by N) or 'N = 2000' (by tau/p)."""
    p = pts[0]
    return f"tau/p = {p['tau_over_p']:.2f}" if by == "N" else f"N = {p['N']}"


def tables(pts, groups, by="N"):
    mu, g = pts[0]["mu_s"], LABEL[by]
    lines = [f"mu_s = {mu:g}, {fixed(pts, by)}; times in sqrt(m/kn) since the shear stress is on",
             "",
             f"| {g} | seed | state | t_a | strain at t_a | t_a at I_c = 1e-4 | strain reached |",
             "| --- | --- | --- | --- | --- | --- | --- |"]
    for n, grp in groups.items():
        for p in sorted(grp, key=lambda q: q["seed"]):
            lines.append(f"| {name(by, n)} | {p['seed']} | {p['state']} | {f(p['t_a'])} | "
                         f"{f(p['strain_a'], '{:.4f}')} | {f(p['t_a2'])} | "
                         f"{p['strain_end']:.4f} |")
    lines += ["", f"| I_c | {g} | runs | arrested by t_end | median t_a | mean t_a | std t_a | "
              "std/mean | t_a range | mean log10 t_a | strain at t_a: median (range) |",
              "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    for key, ic in THRESHOLDS:
        for n, grp in groups.items():
            s = stats(grp, key)
            cv = s["std"] / s["mean"] if s["arrested"] > 1 else math.nan
            lines.append(
                f"| {ic:g} | {name(by, n)} | {s['runs']} | {s['arrested']} | {f(s['median'])} | "
                f"{f(s['mean'])} | {f(s['std'])} | {f(cv, '{:.2f}')} | "
                f"{f(s['min'])}-{f(s['max'])} | "
                f"{f(s['log_mean'], '{:.3f}')} ± {f(s['log_se'], '{:.3f}')} | "
                f"{f(s['strain_median'], '{:.3f}')} ({f(s['strain_min'], '{:.3f}')}-"
                f"{f(s['strain_max'], '{:.3f}')}) |")
    ns = list(groups)
    if len(ns) > 1:
        lines += ["", f"| I_c | {g} against {g} | Mann-Whitney U | n1, n2 | p (two-sided) |",
                  "| --- | --- | --- | --- | --- |"]
        for key, ic in THRESHOLDS:
            for i in range(len(ns)):
                for j in range(i + 1, len(ns)):
                    a, _ = arrest_times(groups[ns[i]], key)
                    b, _ = arrest_times(groups[ns[j]], key)
                    u, pv = mann_whitney(a, b)
                    lines.append(f"| {ic:g} | {name(by, ns[i])} against {name(by, ns[j])} | "
                                 f"{u:.1f} | "
                                 f"{len(a)}, {len(b)} | {pv:.2f} |")
    ends = sorted({round(p["t_end"]) for p in pts})
    t_end = f"{ends[0]}" if len(ends) == 1 else f"{ends[0]}-{ends[-1]}"
    lines += ["", f"t_end = {t_end} sqrt(m/kn) for every run; mean log10 t_a ± its standard "
              "error; censored runs count in the median and U, not in the mean, std or mean log10."]
    return "\n".join(lines) + "\n"


def figure(pts, groups, path, by="N"):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.ticker import FuncFormatter, LogLocator, NullFormatter

    fig, ax = plt.subplots(1, 3, figsize=(14, 4.8))
    for c, (n, grp) in enumerate(groups.items()):
        col = f"C{c}"
        for key, ic in THRESHOLDS:
            t, t_end = arrest_times(grp, key)
            ts = np.sort(t[np.isfinite(t)])
            alive = 1 - np.arange(1, len(ts) + 1) / len(t)
            ls = "-" if key == "t_a" else "--"
            ax[0].step(np.concatenate([[T0], ts, [t_end]]),
                       np.concatenate([[1.0], alive, [1 - len(ts) / len(t)]]), where="post",
                       color=col, lw=1.8 if key == "t_a" else 1.1, ls=ls,
                       label=f"{LABEL[by]} = {name(by, n)}: {len(ts)} of {len(t)} arrested"
                       if key == "t_a" else None)
            if len(ts) < len(t):
                ax[0].plot([t_end], [1 - len(ts) / len(t)], "|", color=col, ms=12)
        # the seeds spread about the group's x; the mean and median just right of it
        at = (lambda sd: n * (1 + 0.05 * sd)) if by == "N" else (lambda sd: n + 0.0035 * sd)
        for p in grp:
            x = at((p["seed"] - 5.5) / 5)
            if p["state"] == "arrested":
                ax[1].plot(x, p["t_a"], "v", color=col, ms=6)
                ax[2].plot(p["t_a"], p["strain_a"], "v", color=col, ms=6,
                           label=f"{LABEL[by]} = {name(by, n)}")
            else:
                ax[1].plot(x, t_end, "^", color=col, mfc="none", ms=6)
            if math.isfinite(p["t_a2"]):
                ax[1].plot(x, p["t_a2"], "D", color=col, mfc="none", ms=4)
        s = stats(grp)
        if s["arrested"] > 1:
            m, e = 10 ** s["log_mean"], s["log_se"]
            ax[1].errorbar([at(3)], [m], yerr=[[m - 10 ** (s["log_mean"] - e)],
                                                  [10 ** (s["log_mean"] + e) - m]],
                           fmt="s", color=col, capsize=3, ms=6)
        if not math.isnan(s["median"]):
            ax[1].plot([at(3)], [s["median"]], "_", color="k", ms=14, mew=2)
    ax[0].set_xscale("log")
    ax[0].set_xlim(T0, None)
    ax[0].set_xlabel("time since the shear stress is on [sqrt(m/kn)]")
    ax[0].set_ylabel("S(t): fraction of runs still flowing")
    ax[0].set_ylim(-0.03, 1.03)
    ax[0].set_title("(a) survival, I_c = 1e-5 (solid) and 1e-4 (dashed);\n"
                    "| : end of the runs (censored)", fontsize=10)
    ax[0].legend(fontsize=8, loc="upper right")
    ns = list(groups)
    if by == "N":
        ax[1].set_xscale("log")
    ax[1].set_xticks(ns)
    ax[1].set_xticklabels([name(by, n) for n in ns])
    ax[1].xaxis.set_minor_formatter(NullFormatter())
    ax[1].set_xlabel(LABEL[by])
    ax[1].set_ylabel("time to arrest t_a [sqrt(m/kn)]")
    ax[1].set_title("(b) t_a per seed (v; D: I_c = 1e-4; ^ not arrested, at t_end);\n"
                    "squares: geometric mean ± s.e., bars: median (I_c = 1e-5)", fontsize=10)
    ax[2].set_xlabel("time to arrest t_a [sqrt(m/kn)]")
    ax[2].set_ylabel("shear strain g at t_a")
    ax[2].set_title("(c) strain at arrest (I_c = 1e-5)", fontsize=10)
    h, l = ax[2].get_legend_handles_labels()
    seen = dict(zip(l, h))
    ax[2].legend(seen.values(), seen.keys(), fontsize=8, loc="lower right")
    for a in ax[1:]:
        a.set_yscale("log")
        a.yaxis.set_major_locator(LogLocator(subs=(1, 2, 5)))
        a.yaxis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:g}"))
        a.yaxis.set_minor_formatter(NullFormatter())
    ax[2].set_xscale("log")
    ax[2].xaxis.set_major_locator(LogLocator(subs=(1, 2, 5)))
    ax[2].xaxis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:g}"))
    ax[2].xaxis.set_minor_formatter(NullFormatter())
    for a in ax:
        a.grid(alpha=0.3)
    p0 = pts[0]
    fig.suptitle(f"constant_stress, mu_s = {p0['mu_s']:g}, {fixed(pts, by)}, "
                 f"p a/kn = 1e-4, seeds {min(p['seed'] for p in pts)}-"
                 f"{max(p['seed'] for p in pts)} per {LABEL[by]}; t_a: |I_W| < I_c from t_a on, "
                 f"W = {tta.W:g} sqrt(m/kn)", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=120)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("dirs", nargs="+")
    ap.add_argument("--by", choices=tuple(LABEL), default="N",
                    help="group the runs by N (one tau/p) or by tau/p (one N)")
    ap.add_argument("--N", type=int, help="only the points of this N")
    ap.add_argument("--md")
    ap.add_argument("--csv")
    ap.add_argument("--png")
    a = ap.parse_args()
    pts = [p for p in tta.load(a.dirs) if a.N is None or p["N"] == a.N]
    where = ", ".join(a.dirs)
    if not pts:
        sys.exit(f"{where}: no completed points")
    other = "tau_over_p" if a.by == "N" else "N"
    if len({(p["mu_s"], p[other]) for p in pts}) > 1:
        sys.exit(f"{where}: points of more than one mu_s and {LABEL[other]}")
    seen = set()
    for p in pts:  # a run counted twice would weigh double in the statistics
        k = (p[a.by], p["seed"])
        if k in seen:
            sys.exit(f"{where}: seed {p['seed']} at {LABEL[a.by]} = {name(a.by, p[a.by])} is in "
                     "more than one folder")
        seen.add(k)
    groups = grouped(pts, a.by)
    md = tables(pts, groups, a.by)
    print(md, end="")
    if a.md:
        open(a.md, "w").write(md)
    if a.csv:
        tta.write_csv(a.csv, sorted(pts, key=lambda q: (q[a.by], q["seed"])),
                      [a.by, "seed", "state", "t_a", "strain_a", "t_a2", "strain_end", "t_end",
                       "steps"])
    if a.png:
        figure(pts, groups, a.png, a.by)


if __name__ == "__main__":
    main()
