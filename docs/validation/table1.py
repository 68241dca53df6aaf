#!/usr/bin/env python3
"""Table 1 side by side: the fitted laws of several gdem-study folders beside the paper's values,
and each flowing state point against the paper's curves at its own I (docs/theory.md §7).

  python3 docs/validation/table1.py DIR [DIR ...]

Reads DIR/calibration.csv and DIR/study.csv (gdem-study collect); prints Markdown. Values are
"value(error in the last digits)"; the seeds of a tau/p are pooled (mean, error the larger of
the propagated error and half their spread). Delta = gdem - the paper's curve at gdem's I; the
paper quotes its offsets and exponents to two digits, so its curves are uncertain by about
0.005 in mu_1 and phi.
"""
import csv
import math
import os
import sys

from pool_seeds import pool_values

LAWS = (("mu1", "mu_1^0", "A1", "alpha1"), ("mu2", "mu_2^0", "A2", "alpha2"),
        ("mu3", None, "A3", "alpha3"), ("phi", "phi_0", "A4", "alpha4"))


def num(x):
    try:
        v = float(x)
        return v if math.isfinite(v) else None
    except (TypeError, ValueError):
        return None


def pm(v, e):
    """0.0903(11): the value to the error's second significant digit."""
    if v is None:
        return "-"
    if e is None or e <= 0:
        return f"{v:.3g}"
    d = -int(math.floor(math.log10(e)))
    d = max(0, d + (1 if round(e * 10 ** d) < 3 else 0))  # two digits for a leading 1 or 2
    if d == 0:
        return f"{v:.0f}({e:.0f})"
    return f"{v:.{d}f}({round(e * 10 ** d):d})"


def law(name, prm, i):
    off, amp, ex = prm
    if name == "mu1":
        return off + amp * i ** ex
    if name == "mu2":
        return off + amp * (i * i) ** ex
    if name == "mu3":
        return -amp * (i * i) ** ex
    return off - amp * i ** ex


def fits(d):
    with open(os.path.join(d, "calibration.csv"), newline="") as f:
        return list(csv.DictReader(f))


def pooled(d):
    """{(group, tau/p): {series: (mean, err)}} of the flowing points, seeds pooled."""
    with open(os.path.join(d, "study.csv"), newline="") as f:
        rows = [r for r in csv.DictReader(f)
                if r["status"] == "completed" and r.get("regime", "flowing") == "flowing"]
    by = {}
    for r in rows:
        by.setdefault((r["group"], float(r["tau_over_p"])), []).append(r)
    out = {}
    for key, rs in sorted(by.items()):
        q = {"steady": sum(r["steady_state_found"] == "true" and r["plateau_found"] == "true"
                           for r in rs), "n": len(rs)}
        for s in ("I", "mu1", "phi"):
            v = [num(r[s]) for r in rs]
            if None not in v:
                q[s] = pool_values([(x, num(r[s + "_err"]) or 0.0) for x, r in zip(v, rs)])
        out[key] = q
    return out


def main(dirs):
    print("| mu_s | source | " + " | ".join(
        c for _, off, amp, ex in LAWS for c in ((off,) if off else ()) + (amp, ex)) + " |")
    print("| --- " * (2 + 11) + "|")
    for d in dirs:
        rows = fits(d)
        for grp in dict.fromkeys(r["group"] for r in rows):
            g = {r["law"]: r for r in rows if r["group"] == grp}
            mu_s = next(iter(g.values()))["mu_s"]
            ours, paper = [], []
            for name, off, _, _ in LAWS:
                r = g.get(name, {})
                cols = (("offset",) if off else ()) + ("amplitude", "exponent")
                for c in cols:
                    ours.append(pm(num(r.get(c)), num(r.get(c + "_err"))))
                    p = num(r.get("paper_" + c))
                    paper.append("-" if p is None else f"{p:g}")
            print(f"| {mu_s} | gdem ({grp}) | " + " | ".join(ours) + " |")
            print(f"| {mu_s} | paper | " + " | ".join(paper) + " |")
    print()
    print("| mu_s | tau/p | seeds (certified) | I | mu_1 | paper mu_1(I) | Delta | phi | paper phi(I) | Delta |")
    print("| --- " * 10 + "|")
    for d in dirs:
        cal = {}
        for r in fits(d):
            p = [num(r.get("paper_" + c)) for c in ("offset", "amplitude", "exponent")]
            cal[(r["group"], r["law"])] = (r["mu_s"], p if None not in p else None)
        for (grp, tau), q in pooled(d).items():
            if "I" not in q:
                continue
            mu_s = cal.get((grp, "mu1"), ("?",))[0]
            cells = [mu_s, f"{tau:g}", f"{q['n']} ({q['steady']})", pm(*q["I"])]
            for s in ("mu1", "phi"):
                paper = cal.get((grp, s), (None, None))[1]
                if s not in q or paper is None:
                    cells += [pm(*q[s]) if s in q else "-", "-", "-"]
                    continue
                want = law(s, paper, q["I"][0])
                cells += [pm(*q[s]), f"{want:.4f}", f"{q[s][0] - want:+.4f}"]
            print("| " + " | ".join(cells) + " |")


if __name__ == "__main__":
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    main(sys.argv[1:])
