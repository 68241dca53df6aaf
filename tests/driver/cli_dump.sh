#!/usr/bin/env bash
# gdem-run's dump.lammpstrj: one frame every run.dump_every steps in LAMMPS's text dump grammar
# (triclinic box bounds, the documented columns); the last frame parsed back agrees with
# state_final.txt (box, count, one particle's fields), and LAMMPS itself (lmp read_dump) reads it.
# usage: cli_dump.sh /path/to/gdem-run
source "$(dirname "$0")/common.sh"
# A sheared cell (constant_volume: xy tilts), a frame every 100 steps and one of the final state,
# which state_final.txt also holds.
"$run" --system.particles=150 --ensemble.type=constant_volume --ensemble.volume_fraction=0.5 \
  --ensemble.shear_rate=0.05 --run.compression_rate=0.01 --run.steps=2000 --run.sample_every=100 \
  --run.dump_every=100 --run.output="$tmp/a" --run.progress=none >/dev/null 2>"$tmp/err"
check "exit 0 ($(tail -1 $tmp/err))" "[ $? -eq 0 ]"
check "dump written" "[ -s $tmp/a/dump.lammpstrj ]"
check "dump grammar, box and last frame against state_final.txt" "python3 - '$tmp/a' <<'PY'
import sys, math
d = sys.argv[1]
lines = open(d + '/dump.lammpstrj').read().split('\n')
assert lines[-1] == '', 'ends with a newline'
frames, k = [], 0
cols = 'id type radius x y z vx vy vz fx fy fz omegax omegay omegaz'.split()
while k < len(lines) - 1:
    assert lines[k] == 'ITEM: TIMESTEP', lines[k]
    step = int(lines[k + 1])
    assert lines[k + 2] == 'ITEM: NUMBER OF ATOMS'
    n = int(lines[k + 3])
    assert lines[k + 4] == 'ITEM: BOX BOUNDS xy xz yz pp pp pp', lines[k + 4]
    b = [list(map(float, lines[k + 5 + i].split())) for i in range(3)]
    assert all(len(r) == 3 for r in b)
    assert lines[k + 8].split()[:2] == ['ITEM:', 'ATOMS'] and lines[k + 8].split()[2:] == cols
    atoms = [dict(zip(cols, map(float, lines[k + 9 + i].split()))) for i in range(n)]
    assert all(len(a) == len(cols) for a in atoms)
    frames.append((step, b, atoms))
    k += 9 + n
steps = [f[0] for f in frames]
assert steps == sorted(set(steps)) and all(s % 100 == 0 for s in steps[:-1]), steps
step, b, atoms = frames[-1]
xy, xz, yz = b[0][2], b[1][2], b[2][2]
lx = b[0][1] - b[0][0] - (max(0, xy, xz, xy + xz) - min(0, xy, xz, xy + xz))
ly = b[1][1] - b[1][0] - (max(0, yz) - min(0, yz))
lz = b[2][1] - b[2][0]
st = [l.split() for l in open(d + '/state_final.txt') if l.strip() and not l.startswith('#')]
assert int(st[1][3]) == step, (st[1], step)
cell = [l for l in st if l[0] == 'cell'][0]
Lx, cxy, cxz, Ly, cyz, Lz = map(float, cell[1:])
for u, v in ((lx, Lx), (ly, Ly), (lz, Lz), (xy, cxy), (xz, cxz), (yz, cyz)):
    assert abs(u - v) <= 1e-12 * max(1, abs(v)), (u, v)
assert abs(xy) > 1e-3, 'the sheared cell is tilted'
p = next(i for i, l in enumerate(st) if l[0] == 'particles')
assert int(st[p][1]) == len(atoms)
rows = {int(r[0]): list(map(float, r[1:])) for r in st[p + 1:p + 1 + len(atoms)]}
a = next(x for x in atoms if x['id'] == 8)
r = rows[7]  # gdem ids start at 0, LAMMPS ids at 1
s = r[2:5]
x = (Lx * s[0] + cxy * s[1] + cxz * s[2], Ly * s[1] + cyz * s[2], Lz * s[2])
assert abs(a['radius'] - r[0] / 2) < 1e-15
for u, v in zip((a['x'], a['y'], a['z']), x):
    assert abs(u - v) < 1e-12, (u, v)
for u, v in zip((a['vx'], a['vy'], a['vz'], a['omegax'], a['omegay'], a['omegaz']), r[5:11]):
    assert u == v, (u, v)
assert any(abs(x['fx']) > 0 for x in atoms), 'forces written'
PY"
# run.dump_contacts: a contacts.<step>.lammpstrj (LAMMPS dump local) beside every dump frame; in
# the last one the normal part lies along the branch, the tangential part across it within the
# Coulomb bound, and the contact forces summed per particle give the dump's fx fy fz.
"$run" --system.particles=150 --ensemble.type=constant_volume --ensemble.volume_fraction=0.6 \
  --ensemble.shear_rate=0.05 --run.compression_rate=0.01 --run.steps=1000 --run.sample_every=100 \
  --run.dump_every=500 --run.dump_contacts=true --run.output="$tmp/c" --run.progress=none \
  >/dev/null 2>"$tmp/err"
check "dump_contacts: exit 0 ($(tail -1 $tmp/err))" "[ $? -eq 0 ]"
check "dump_contacts: one file per frame, parsed back" "python3 - '$tmp/c' <<'PY'
import sys, glob, json, re, math
d = sys.argv[1]
mu = json.load(open(d + '/run.json'))['parameters']['contact.friction']
dump = open(d + '/dump.lammpstrj').read().split('\n')
steps = [int(dump[k + 1]) for k in range(len(dump)) if dump[k] == 'ITEM: TIMESTEP']
files = sorted(glob.glob(d + '/contacts.*.lammpstrj'), key=lambda f: int(re.findall(r'\.(\d+)\.', f)[-1]))
assert [int(re.findall(r'\.(\d+)\.', f)[-1]) for f in files] == steps, (files, steps)
L = open(files[-1]).read().split('\n')
assert L[0] == 'ITEM: TIMESTEP' and int(L[1]) == steps[-1]
assert L[2] == 'ITEM: NUMBER OF ENTRIES'
k = int(L[3])
assert L[4] == 'ITEM: BOX BOUNDS xy xz yz pp pp pp'
cols = 'id1 id2 bx by bz fnx fny fnz ftx fty ftz'.split()
assert L[8].split() == ['ITEM:', 'ENTRIES'] + cols, L[8]
rows = [dict(zip(cols, map(float, l.split()))) for l in L[9:9 + k]]
assert len(rows) == k > 100 and L[9 + k:] == [''], (k, L[9 + k:])
n = int(dump[-len(dump) + [i for i in range(len(dump)) if dump[i] == 'ITEM: NUMBER OF ATOMS'][-1] + 1])
atoms = [list(map(float, l.split())) for l in dump[-(n + 1):-1]]
f = {int(a[0]): [0.0, 0.0, 0.0] for a in atoms}
worst = 0.0
for r in rows:
    b = [r['bx'], r['by'], r['bz']]; fn = [r['fnx'], r['fny'], r['fnz']]; ft = [r['ftx'], r['fty'], r['ftz']]
    nb = math.sqrt(sum(x * x for x in b)); nfn = math.sqrt(sum(x * x for x in fn))
    cross = [b[1] * fn[2] - b[2] * fn[1], b[2] * fn[0] - b[0] * fn[2], b[0] * fn[1] - b[1] * fn[0]]
    assert math.sqrt(sum(x * x for x in cross)) <= 1e-9 * nb * nfn + 1e-300
    assert abs(sum(x * y for x, y in zip(b, ft))) <= 1e-9 * nb * (nfn + 1)
    assert math.sqrt(sum(x * x for x in ft)) <= mu * nfn * (1 + 1e-9) + 1e-12
    for c in range(3):
        f[int(r['id1'])][c] += fn[c] + ft[c]
        f[int(r['id2'])][c] -= fn[c] + ft[c]
scale = sum(math.sqrt(sum(x * x for x in a[9:12])) for a in atoms) / n
for a in atoms:
    worst = max(worst, max(abs(f[int(a[0])][c] - a[9 + c]) for c in range(3)))
assert worst <= 0.05 * scale, (worst, scale)
print('contacts', k, 'largest per-particle difference', worst, 'mean |f|', scale, file=sys.stderr)
PY"
if command -v lmp >/dev/null; then
  step=$(sed -n 's/^time .* step \([0-9]*\)$/\1/p' "$tmp/a/state_final.txt")
  printf '%s\n' "units lj" "atom_style sphere" "atom_modify map array" "boundary p p p" \
    "region box prism 0 1 0 1 0 1 0 0 0" "create_box 1 box" \
    "read_dump $tmp/a/dump.lammpstrj $step x y z vx vy vz box yes add keep" \
    'print "CHECK $(count(all)) $(xy:%.17g)"' > "$tmp/in.check"
  out=$(cd "$tmp" && lmp -in in.check -log none 2>&1 | grep '^CHECK')
  check "LAMMPS read_dump reads 150 atoms and the tilt ($out)" "python3 -c 'v=\"$out\".split(); c=[l.split() for l in open(\"$tmp/a/state_final.txt\") if l.startswith(\"cell \")][0]; assert v[1]==\"150\" and abs(float(v[2])-float(c[2]))<1e-12, (v, c)'"
else
  echo "note: lmp not found; the LAMMPS reader check is left out"
fi
finish
