#!/usr/bin/env bash
# gdem-study plot on a fixed study folder (tests/study/fixture: study.csv and calibration.json of
# a gdem-study run): each figure is written as a PNG and a PDF that parse, with its caption; a
# folder without study.csv is refused; two folders plotted together (--out) are the folder
# holding both.
#   study_plot.sh GDEM_STUDY SOURCE_DIR
source "$(dirname "$0")/common.sh"
cp "$src"/tests/study/fixture/study.csv "$src"/tests/study/fixture/calibration.json "$work"/
"$study" plot "$work" >"$work/out.txt" || fail "plot exit $?"
python3 - "$work/figures" <<'PY' || fail "a figure does not parse"
import os, struct, sys, zlib
d = sys.argv[1]
for stem in ("friction_and_phi", "normal_stress_differences", "fabric"):
    png = open(os.path.join(d, stem + ".png"), "rb").read()
    assert png[:8] == b"\x89PNG\r\n\x1a\n", stem + ".png: no PNG signature"
    pos, chunks = 8, []
    while pos < len(png):
        n, kind = struct.unpack(">I4s", png[pos:pos + 8])
        body = png[pos + 8:pos + 8 + n]
        crc, = struct.unpack(">I", png[pos + 8 + n:pos + 12 + n])
        assert zlib.crc32(kind + body) == crc, f"{stem}.png: bad CRC in {kind}"
        chunks.append(kind)
        if kind == b"IHDR":
            w, h = struct.unpack(">II", body[:8])
            assert w >= 800 and h >= 400, f"{stem}.png: {w}x{h}"
        pos += 12 + n
    assert chunks[0] == b"IHDR" and chunks[-1] == b"IEND" and b"IDAT" in chunks, stem + ".png"
    pdf = open(os.path.join(d, stem + ".pdf"), "rb").read()
    assert pdf.startswith(b"%PDF-1."), stem + ".pdf: no PDF header"
    assert pdf.rstrip().endswith(b"%%EOF"), stem + ".pdf: no %%EOF"
    start = int(pdf[pdf.rindex(b"startxref") + 9:].split()[0])
    assert pdf[start:start + 4] == b"xref" or b" obj" in pdf[start:start + 40], stem + ".pdf: bad startxref"
    assert b"/Type /Page" in pdf or b"/Type/Page" in pdf, stem + ".pdf: no page"
print("figures parse")
PY
grep -q "figures: .*friction_and_phi.png" "$work/out.txt" || fail "plot does not say where the figures are"
# Two folders plotted together are the one folder that holds both: the same caption.
mkdir "$work/h1" "$work/h2" "$work/both"
{ head -4 "$work/study.csv"; } >"$work/h1/study.csv"
{ head -1 "$work/study.csv"; tail -n +5 "$work/study.csv"; } >"$work/h2/study.csv"
cp "$work/calibration.json" "$work/h1/"
"$study" plot "$work/h1" "$work/h2" --out "$work/both" >/dev/null || fail "plot of two folders exit $?"
cmp "$work/figures/caption.txt" "$work/both/figures/caption.txt" ||
  fail "two folders plotted together differ from the folder holding both"
[ -s "$work/both/figures/fabric.png" ] && [ ! -e "$work/h1/figures" ] || fail "--out not honoured"
mkdir "$work/empty"
rc=0
"$study" plot "$work/empty" 2>"$work/err.txt" || rc=$?
[ $rc = 1 ] && grep -q "study.csv: missing" "$work/err.txt" || fail "a folder without study.csv: exit $rc"
echo "study_plot: all checks passed"
