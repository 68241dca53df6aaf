#!/usr/bin/env python3
"""Writes a finished study folder without gdem-run: points.txt, study.ini and, per point,
point.ini, run/thermo.csv (synthetic production series) and run/summary.json.

  fixture_points.py DIR NAME:MU_S:TAU:SEED:N:P:KIND ...

KIND: steady (certified steady), stationary (not certified, phi and I without drift), small
(not certified, phi falling by 0.35% and I growing by 2% between the window's halves, beyond
their errors), stops (flowing, then I = 0 from early in the window), noisy (phi falling by 3% within its large drift error), runaway (phi falling,
I growing), unsteady (phi rising, I falling), arrested, failed (gdem-run's runaway diagnosis, no
summary); legacy-KIND: KIND with a summary without steady.drift (an older gdem-run)."""
import json
import os
import random
import sys

HEADER = ("step,time,phase,phi,p,sigma_xx,sigma_yy,sigma_zz,sigma_xy,sigma_xz,sigma_yz,"
          "L_xx,L_xy,L_xz,L_yx,L_yy,L_yz,L_zx,L_zy,L_zz,gamma_dot,I,mu1,"
          "F_xx,F_xy,F_xz,F_yx,F_yy,F_yz,F_zx,F_zy,F_zz,contacts,touching,Z,Z2,Na0,E_kin,volume,"
          "flips,rebuilds,A_xx,A_xy,A_xz,A_yy,A_yz,A_zz").split(",")
ROWS, EVERY, START = 400, 100, 20000  # production rows, steps between them, window start
TRENDS = {"runaway": (-0.12, 6.0), "unsteady": (0.04, -0.6), "small": (-0.008, 0.1),
          "noisy": (-0.06, 0.0)}  # changes of phi (absolute) and I (relative) over the rows
RATE_PER_I = 2.0  # the shear rate the fixture's summaries report per unit I


def series(kind, tau, rng):
    """(phi, I) per production row."""
    i0 = max(0.01, (tau - 0.35) * 0.8)
    phi, inertial = [], []
    for k in range(ROWS):
        u = k / (ROWS - 1)
        a = TRENDS.get(kind, (0.0, 0.0))
        phi.append(0.58 - 0.2 * i0 + a[0] * u + rng.gauss(0, 1e-3))
        inertial.append(max(1e-4, i0 * (1 + a[1] * u) + rng.gauss(0, 0.02 * i0)))
    return phi, inertial


def drift(x, error):
    """steady.drift.<series> of gdem-run's summary for the window x: means of its halves."""
    h = len(x) // 2
    m1, m2 = sum(x[:h]) / h, sum(x[len(x) - h:]) / h
    return {"mean_first": m1, "mean_second": m2, "drift": m2 - m1, "drift_error": error,
            "plateau": False, "steady": abs(m2 - m1) <= 2 * error}


def main():
    out = sys.argv[1]
    names, values = [], {}
    for spec in sys.argv[2:]:
        name, mu, tau, seed, n, p, kind = spec.split(":")
        names.append(name)
        for key, v in (("mu_s", mu), ("tau_over_p", tau), ("seeds", seed), ("N", n), ("p", p)):
            values.setdefault(key, [])
            if v not in values[key]:
                values[key].append(v)
        folder = os.path.join(out, "points", name)
        os.makedirs(os.path.join(folder, "run"), exist_ok=True)
        params = {"system.particles": n, "system.seed": seed, "contact.friction": mu,
                  "ensemble.pressure": p, "ensemble.shear_stress_ratio": tau, "run.steps": "40000",
                  "run.sample_every": str(EVERY)}
        with open(os.path.join(folder, "point.ini"), "w") as f:
            for sec in ("system", "contact", "ensemble", "run"):
                f.write(f"[{sec}]\n")
                for k, v in params.items():
                    if k.startswith(sec + "."):
                        f.write(f"{k.split('.')[1]} = {v}\n")
        legacy = kind.startswith("legacy-")
        kind = kind[len("legacy-"):] if legacy else kind
        if kind == "failed":
            with open(os.path.join(folder, "run", "run.json"), "w") as f:
                json.dump({"status": "failed", "diagnosis": "runaway dilation at step 30000: phi "
                           "= 0.099 fell below run.min_volume_fraction = 0.1"}, f)
            continue
        rng = random.Random(f"{name}")
        phi, inertial = series(kind, float(tau), rng)
        if kind == "arrested":
            inertial = [0.0] * ROWS
        if kind == "stops":  # flows, then arrests in the first half of the window
            inertial = [v if k < 260 else 0.0 for k, v in enumerate(inertial)]
        with open(os.path.join(folder, "run", "thermo.csv"), "w") as f:
            f.write(",".join(HEADER) + "\n")
            for k in range(ROWS):
                row = dict.fromkeys(HEADER, "0")
                row.update(step=str((k + 1) * EVERY), time=str((k + 1) * EVERY * 0.02), phase="1",
                           phi=f"{phi[k]:.10g}", I=f"{inertial[k]:.10g}")
                f.write(",".join(row[c] for c in HEADER) + "\n")
        w = slice(START // EVERY - 1, ROWS)
        mean = lambda x: sum(x[w]) / len(x[w])
        flowing = kind != "arrested"
        steady = {"phi": {"mean": mean(phi), "stderr": 2e-4},
                  "stress_shear_ratio": {"mean": float(tau), "stderr": 1e-3}}
        if flowing:
            i = mean(inertial)
            steady.update(I={"mean": i, "stderr": 0.03 * i},
                          mu1={"mean": 0.33 + 0.5 * i ** 0.6, "stderr": 0.004},
                          mu2={"mean": 0.1 + 0.3 * i ** 0.8, "stderr": 0.004},
                          mu3={"mean": -0.06 * i ** 1.0, "stderr": 0.002},
                          Z2={"mean": 4.5 - 5 * i, "stderr": 0.02})
        if not legacy:
            i0 = sum(inertial[w]) / len(inertial[w])
            steady["drift"] = {
                "phi": drift(phi[w], 0.01 if kind == "noisy" else 1.4e-4),
                "shear_rate": drift([RATE_PER_I * v for v in inertial[w]],
                                    RATE_PER_I * 0.003 * i0)}
        ran = {"run.checkpoint_every": str(4000 * int(seed)),  # seeds continued in place differ here
               "run.restart": f"points/{name}/run/state_final.txt" if seed != "1" else ""}
        summary = {"parameters": dict(params, **ran), "steady_state_found": kind == "steady",
                   "steady_state_watched": ["phi", "shear_rate"], "steady_start_step": START,
                   "samples": ROWS - START // EVERY + 1, "plateau_found": False,
                   "flowing": flowing, "strain_in_window": 2.0 if flowing else 0.0,
                   "steady": steady}
        with open(os.path.join(folder, "run", "summary.json"), "w") as f:
            json.dump(summary, f, indent=1)
    with open(os.path.join(out, "points.txt"), "w") as f:
        f.write("\n".join(names) + "\n")
    with open(os.path.join(out, "study.ini"), "w") as f:
        f.write("[study]\nname = fixture\nsteps = 40000\n")
        for k, v in values.items():
            f.write(f"{k} = {', '.join(v)}\n")
        f.write(f"\n[run]\nsample_every = {EVERY}\n")


if __name__ == "__main__":
    main()
