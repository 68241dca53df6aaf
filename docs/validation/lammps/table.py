#!/usr/bin/env python3
"""Markdown table of gdem against LAMMPS from the compare.csv files of scripts/validate_lammps.sh.

usage: table.py DIR...   (each DIR named mu<MU_S>_phi<PHI>_e<ERATE>, holding compare.csv)
Each quantity: LAMMPS value(error) / gdem value(error) and z = (gdem - LAMMPS)/sqrt(e1^2 + e2^2).
"""
import csv
import math
import os
import re
import sys

COLS = (("p", "p / 1e-4", 1e4), ("I", "I", 1), ("mu1", "mu_1", 1), ("Z_touch", "Z_touch", 1),
        ("N1_p", "N1/p", 1), ("N2_p", "N2/p", 1))


def fmt(v, e):
    digits = max(0, 1 - int(math.floor(math.log10(e)))) if e > 0 else 4
    return f"{v:.{digits}f}({round(e * 10 ** digits):d})"


def main():
    print("| mu_s | phi | dv_x/dy | " + " | ".join(f"{c[1]} LAMMPS / gdem (z)" for c in COLS) + " |")
    print("| --- " * (3 + len(COLS)) + "|")
    for d in sys.argv[1:]:
        m = re.match(r"mu([\d.]+)_phi([\d.]+)_e([\d.e-]+)", os.path.basename(d.rstrip("/")))
        rows = {r["label"]: r for r in csv.DictReader(open(os.path.join(d, "compare.csv")))}
        lmp, gd = rows["lammps"], rows["gdem"]
        cells = []
        for key, _, scale in COLS:
            a, ea = float(lmp[key]) * scale, float(lmp[key + "_err"]) * scale
            b, eb = float(gd[key]) * scale, float(gd[key + "_err"]) * scale
            z = (b - a) / math.hypot(ea, eb)
            cells.append(f"{fmt(a, ea)} / {fmt(b, eb)} ({z:+.1f})")
        print(f"| {m.group(1)} | {m.group(2)} | {m.group(3)} | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
