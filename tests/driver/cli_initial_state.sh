#!/usr/bin/env bash
# gdem-run --run.initial_state: a new run starts from a LAMMPS data file (written by lmp when it is
# installed, else by hand) or from a gdem state file, told apart by content; its particles and cell
# are the file's; a bad file is refused naming run.initial_state and FILE:LINE.
# usage: cli_initial_state.sh /path/to/gdem-run
source "$(dirname "$0")/common.sh"
common=(--system.diameter_min=1 --system.diameter_max=1 --ensemble.type=fixed_cell
        --run.steps=200 --run.sample_every=100 --run.progress=none)
# 27 spheres of diameter 1 and density 6/pi (mass 1) on a cubic lattice of spacing 3 in a
# 9 x 9 x 9 cell tilted by xy = 1.5, with velocities.
if command -v lmp >/dev/null; then
  printf '%s\n' "units lj" "atom_style sphere" "boundary p p p" \
    "region box prism 0 9 0 9 0 9 1.5 0 0" "create_box 1 box" "lattice sc 0.037037037037037035" \
    "create_atoms 1 box" "set type 1 diameter 1.0" "set type 1 density 1.9098593171027440" \
    "velocity all create 0.01 4928" "write_data $tmp/lmp.data" > "$tmp/in.make"
  (cd "$tmp" && lmp -in in.make -log none >/dev/null 2>&1)
else
  { printf 'hand-written\n\n27 atoms\n1 atom types\n0 9 xlo xhi\n0 9 ylo yhi\n0 9 zlo zhi\n'
    printf '1.5 0 0 xy xz yz\n\nAtoms # sphere\n\n'
    i=0; for z in 0 3 6; do for y in 0 3 6; do for x in 0 3 6; do i=$((i+1))
      echo "$i 1 1 1.9098593171027440 $x $y $z"; done; done; done; } > "$tmp/lmp.data"
fi
check "data file made" "[ -s $tmp/lmp.data ]"
"$run" "${common[@]}" --run.initial_state="$tmp/lmp.data" --run.output="$tmp/a" >/dev/null 2>"$tmp/err"
check "LAMMPS data start: exit 0 ($(tail -1 $tmp/err))" "[ $? -eq 0 ]"
check "LAMMPS data start: the file's 27 particles and 9 x 9 x 9 cell with xy = 1.5" "python3 - '$tmp/a' <<'PY'
import sys, json
d = sys.argv[1]
assert json.load(open(d + '/run.json'))['parameters']['run.initial_state'].endswith('lmp.data')
st = [l.split() for l in open(d + '/state_final.txt')]
cell = next(l for l in st if l[0] == 'cell')
assert [float(x) for x in cell[1:]] == [9, 1.5, 0, 9, 0, 9], cell
n = next(l for l in st if l[0] == 'particles')
assert n[1] == '27', n
PY"
# A gdem state file: the end of run a starts run b.
"$run" "${common[@]}" --run.initial_state="$tmp/a/state_final.txt" --run.output="$tmp/b" >/dev/null 2>"$tmp/err"
check "state file start: exit 0 ($(tail -1 $tmp/err))" "[ $? -eq 0 ]"
check "state file start: 27 particles, same cell" \
  "grep -q '^particles 27$' $tmp/b/state_final.txt && [ \"\$(grep '^cell ' $tmp/a/state_final.txt)\" = \"\$(grep '^cell ' $tmp/b/state_final.txt)\" ]"
# Refusals: exit 1, the key named, and FILE:LINE for a cut file.
refuse() {
  local what=$1 want=$2; shift 2
  local msg rc
  msg=$("$run" "${common[@]}" --run.output="$tmp/r" "$@" 2>&1 >/dev/null); rc=$?
  check "$what: exit 1 and '$want' ($rc: $msg)" "[ $rc -eq 1 ] && grep -qF -- \"$want\" <<<\"\$msg\""
}
head -n 20 "$tmp/lmp.data" > "$tmp/cut.data"
refuse "truncated data file" "run.initial_state: lammps_data: $tmp/cut.data:" --run.initial_state="$tmp/cut.data"
refuse "missing file" "run.initial_state" --run.initial_state="$tmp/none.data"
refuse "with run.restart" "run.initial_state: is not read with run.restart" \
  --run.initial_state="$tmp/lmp.data" --run.restart="$tmp/a/state_final.txt"
refuse "with system.particles" "system.particles: is not read with run.initial_state" \
  --run.initial_state="$tmp/lmp.data" --system.particles=50
refuse "units that do not describe the file" "system.density" \
  --run.initial_state="$tmp/lmp.data" --system.density=2
finish
