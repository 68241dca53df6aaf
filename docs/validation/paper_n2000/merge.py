#!/usr/bin/env python3
"""Puts the points of a later study (near_yield.ini) into a published folder: its rows replace
the folder's rows of the same mu_s, tau/p and seed in study.csv and table.txt, its summaries
replace theirs, every row's regime is derived again from its summary, and the calibration is
refitted when the folder has one, all by gdem-study's own code (classify, table_text, calibrate:
gdem-calibrate on the folder's flowing and arrested summaries).

  python3 docs/validation/paper_n2000/merge.py NEW_DIR DEST_DIR MU_S

NEW_DIR: a collected gdem-study folder (study.csv, points/*/run/summary.json); DEST_DIR: e.g.
docs/validation/paper_n2000/mu0.3 (study.csv, table.txt, calibration.*, summaries/) or
docs/validation/size (no calibration). Needs GDEM_CALIBRATE (or gdem-calibrate on PATH) for a
folder with a calibration.
"""
import csv
import importlib.machinery
import importlib.util
import json
import os
import shutil
import sys
import tempfile

here = os.path.dirname(os.path.abspath(__file__))
path = os.path.join(here, "..", "..", "..", "scripts", "gdem-study")
loader = importlib.machinery.SourceFileLoader("gdem_study", path)
spec = importlib.util.spec_from_loader("gdem_study", loader)
gs = importlib.util.module_from_spec(spec)
loader.exec_module(gs)


def rows_of(csv_path):
    with open(csv_path) as f:
        return list(csv.DictReader(f))


def key(r):
    return f"{float(r['mu_s']):g}", f"{float(r['tau_over_p']):.2f}", r["seed"]


def as_row(r):
    """A study.csv row as collect's rows: flags as booleans."""
    x = dict(r)
    for k in ("steady_state_found", "plateau_found", "flowing"):
        x[k] = x.get(k) == "true"
    return x


def refit(dest, full):
    """dest's calibration again, from its summaries laid out as a study folder."""
    with tempfile.TemporaryDirectory() as tmp:
        for r in full:
            s = os.path.join(dest, "summaries", r["point"] + ".json")
            if os.path.exists(s):
                os.makedirs(os.path.join(tmp, "points", r["point"], "run"))
                shutil.copyfile(s, os.path.join(tmp, "points", r["point"], "run", "summary.json"))
        print(gs.calibrate(tmp, full))
        for f in ("calibration.csv", "calibration.json"):
            shutil.copyfile(os.path.join(tmp, f), os.path.join(dest, f))


def main(new_dir, dest, mu_s):
    new = [r for r in rows_of(os.path.join(new_dir, "study.csv"))
           if r["status"] == "completed" and float(r["mu_s"]) == float(mu_s)]
    old = rows_of(os.path.join(dest, "study.csv"))
    by_key = {key(r): r for r in new}
    rows, replaced = [], []
    for r in old:
        n = by_key.get(key(r))
        if n is None:
            rows.append(r)
            continue
        src = os.path.join(new_dir, "points", n["point"], "run", "summary.json")
        shutil.copyfile(src, os.path.join(dest, "summaries", r["point"] + ".json"))
        rows.append(dict(n, point=r["point"], group=r["group"]))
        replaced.append(f"{n['point']} -> {r['point']}")
    if not replaced:
        sys.exit(f"merge: no completed point of {new_dir} at mu_s = {mu_s} matches {dest}")
    for r in rows:  # every regime from its summary, by collect's current rules
        path = os.path.join(dest, "summaries", r["point"] + ".json")
        if r["status"] != "completed" or not os.path.exists(path):
            continue
        with open(path) as f:
            regime, drifts = gs.classify(os.path.join(dest, "no-thermo"), json.load(f))
        if regime != r["regime"]:
            print(f"merge: {r['point']}: {r['regime']} -> {regime}")
        r["regime"] = regime
        r.update({k: gs.fmt(v) for k, v in drifts.items()})
    with open(os.path.join(dest, "study.csv"), "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=gs.COLUMNS, lineterminator="\n")
        w.writeheader()
        w.writerows(rows)
    full = [as_row(r) for r in rows]
    with open(os.path.join(dest, "table.txt"), "w") as f:
        f.write(gs.table_text(full) + "\n")
    if os.path.exists(os.path.join(dest, "calibration.json")):  # docs/validation/size has none
        refit(dest, full)
    print("merge: " + ", ".join(replaced) + f" into {dest}")


if __name__ == "__main__":
    if len(sys.argv) != 4:
        sys.exit(__doc__.strip())
    main(*sys.argv[1:])
