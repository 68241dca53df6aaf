#!/usr/bin/env python3
"""The near-yield difference between the ensembles against N: the fixed cell's p / p_ext and its
mu_1 minus the constant_stress mu_1, each constant_volume seed and their pool, at each
(constant_stress folder, constant_volume folder, mu_s[, tau/p]) given (docs/validation.md, "Ensemble
equivalence at N = 2000, 4000 and 10000").

  python3 docs/validation/ensembles/size_gap.py CS_DIR,CV_DIR,MU_S[,TAU] [...] --png F

Each constant_volume point is compared with the constant_stress tau/p (of that friction) whose
pooled phi is nearest its own, and kept if that is TAU (when given); the errors are those of
from_stress.py compare.
"""
import math
import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
from pool_seeds import pool_values  # noqa: E402
from from_stress import by_tau, cv_groups, nearest_tau, value  # noqa: E402

COLOURS = {0.0: "tab:blue", 0.1: "tab:orange", 0.3: "tab:green"}


def gaps(cs, cv, mu_s, tau=None):
    """[(N, tau/p, [(p/p_ext, err), ...] per seed, (d mu_1, err) per seed)] of one pair of folders."""
    pts = by_tau(cs, mu_s)
    out = []
    for (phi, _), cvs in cv_groups(cv, mu_s).items():
        cvs = [c for c in cvs if c.get("flowing")]
        t, ss = nearest_tau(pts, phi)
        if not cvs or tau is not None and t != tau:
            continue
        pext = float(ss[0]["parameters"]["ensemble.pressure"])
        mu_cs = pool_values([value(x, "mu1") for x in ss])
        p = [(value(c, "p")[0] / pext, value(c, "p")[1] / pext) for c in cvs]
        dmu = [(value(c, "mu1")[0] - mu_cs[0], math.hypot(value(c, "mu1")[1], mu_cs[1])) for c in cvs]
        out.append((int(cvs[0]["parameters"]["system.particles"]), t, p, dmu))
    return out


def main(args):
    if "--png" not in args or args.index("--png") + 1 >= len(args):
        sys.exit(__doc__)
    i = args.index("--png")
    png, triples = args[i + 1], args[:i] + args[i + 2:]
    if not triples:
        sys.exit(__doc__)
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(1, 2, figsize=(10, 4), constrained_layout=True)
    labelled = set()
    for tr in triples:
        try:
            cs, cv, *rest = tr.split(",")
            mu, tau = float(rest[0]), float(rest[1]) if len(rest) == 2 else None
            if len(rest) > 2:
                raise ValueError
        except (ValueError, IndexError):
            sys.exit(f"{tr}: give CS_DIR,CV_DIR,MU_S[,TAU]")
        found = gaps(cs, cv, mu, tau)
        if not found:
            sys.exit(f"{tr}: no flowing constant_volume point of mu_s = {mu:g}"
                     + ("" if tau is None else f" at tau/p = {tau:g}") + " there")
        for n, t, p, dmu in found:
            c = COLOURS.get(mu, "k")
            shift = {0.0: 0.96, 0.1: 1.0, 0.3: 1.04}.get(mu, 1.0)
            for k, series in enumerate((p, dmu)):
                for v, e in series:
                    ax[k].errorbar(n * shift, v, yerr=e, fmt=".", color=c, alpha=0.35, ms=5)
                m, e = pool_values(series)
                lab = f"mu_s = {mu:g}, tau/p = {t:g}"
                ax[k].errorbar(n * shift, m, yerr=e, fmt="o", color=c, ms=7, capsize=3,
                               label=lab if (k, lab) not in labelled else None)
                labelled.add((k, lab))
    ax[0].axhline(1.0, color="0.5", lw=0.8)
    ax[1].axhline(0.0, color="0.5", lw=0.8)
    for a in ax:
        a.set_xscale("log")
        a.minorticks_off()
        a.set_xticks([2000, 4000, 10000])
        a.set_xticklabels(["2000", "4000", "10000"])
        a.set_xlabel("N")
    ax[0].set_ylabel("fixed cell p / p_ext at the constant_stress phi")
    ax[1].set_ylabel("mu_1 (fixed cell) - mu_1 (constant_stress)")
    ax[0].legend(loc="upper right", fontsize=8)
    fig.suptitle("Near yield, constant_volume against constant_stress at the same phi and dv_x/dy "
                 "(small: each seed; large: the seeds pooled)", fontsize=10)
    fig.savefig(png, dpi=120)


if __name__ == "__main__":
    main(sys.argv[1:])
