#!/usr/bin/env bash
# gdem-run configuration errors: each must exit 1, name the key, and write nothing into run.output.
# usage: cli_errors.sh /path/to/gdem-run
source "$(dirname "$0")/common.sh"
expect_error() { # key, args...
  local key=$1; shift
  local out="$tmp/out_$pass$fail"
  local msg rc
  msg=$("$run" --run.output="$out" --run.progress=none "$@" 2>&1 >/dev/null); rc=$?
  if [ $rc -ne 1 ]; then echo "FAIL [$key]: exit $rc (want 1): $msg"; fail=$((fail+1)); return; fi
  if ! grep -qF -- "$key" <<<"$msg"; then echo "FAIL [$key]: message does not name it: $msg"; fail=$((fail+1)); return; fi
  if [ -e "$out" ] && [ -n "$(ls -A "$out")" ]; then echo "FAIL [$key]: wrote into $out"; fail=$((fail+1)); return; fi
  echo "ok   [$key]: $msg"; pass=$((pass+1))
}
expect_error bogus.key --bogus.key=1
expect_error ensemble.pressure --ensemble.pressure=-1e-4
expect_error contact.friction --contact.friction=-0.1
expect_error ensemble.type --ensemble.type=npt
expect_error contact.law --contact.law=lj
expect_error neighbour.strategy --neighbour.strategy=octree
expect_error neighbour.inner_skin --neighbour.inner_skin=0.3
expect_error neighbour.inner_skin --neighbour.skin=0.1 --neighbour.inner_skin=0.15
expect_error system.particles --system.particles=1
expect_error system.initial_volume_fraction --system.initial_volume_fraction=0.6
expect_error run.dt_over_tc --run.dt_over_tc=0.5
expect_error run.dt_over_tc --run.dt_over_tc=0.19
expect_error ensemble.shear_stress_ratio --ensemble.shear_stress_ratio=abc
expect_error neighbour.cutoff --system.particles=10 --system.initial_volume_fraction=0.3
# Unknown key in an INI file, and an unreadable file.
printf '[system]\nparticles = 100\n[ensemble]\nbogus = 3\n' > "$tmp/bad.ini"
expect_error ensemble.bogus --config "$tmp/bad.ini"
expect_error config --config "$tmp/missing.ini"
# Restart files: missing, and one refused with its line.
expect_error run.restart --run.restart="$tmp/missing_state.txt"
printf 'gdem_checkpoint 2\ntime 0 step 0\ncell 5 0 0 5 0 5\nparticles 2\n0 1 1 0.1 0.1 0.1 0 0 0 0 0 0\n0 1 1 0.5 0.5 0.5 0 0 0 0 0 0\n' > "$tmp/dup.txt"
expect_error "dup.txt:6: particle ids" --run.restart="$tmp/dup.txt"
printf 'gdem_checkpoint 2\ntime 0 step 0\ncell 5 0 0 5 0 5\nparticles 2\n0 1 1 0.1 0.1 0.1 0 0 0 0 0 0\n1 1 1 0.5 0.5 0.5 0 0 0 0 0 0\ncontacts -1\n' > "$tmp/neg.txt"
expect_error "neg.txt:7: expected 'contacts <K>'" --run.restart="$tmp/neg.txt"
head -6 "$tmp/neg.txt" > "$tmp/ok.txt"
expect_error system.density --run.restart="$tmp/ok.txt" --system.density=1 # the file has 6/pi
expect_error system.diameter_max --run.restart="$tmp/ok.txt" --system.diameter_max=0.95 --system.diameter_min=0.9
# Integer keys: negative, fractional, exponent and overflowing values are refused by name.
for k in system.particles system.seed run.steps run.sample_every run.preparation_max_steps \
         run.threads run.sort_every run.checkpoint_every; do
  expect_error "$k" --$k=-10
  expect_error "$k" --$k=1.5
done
expect_error run.steps --run.steps=1e3
expect_error system.seed --system.seed=18446744073709551616
expect_error system.particles --system.particles=-5
# The config file: a directory, a positional file read as the config, two files.
mkdir -p "$tmp/adir"
expect_error config --config="$tmp/adir"
expect_error config "$tmp/adir"
expect_error ensemble.bogus "$tmp/bad.ini"
expect_error config "$tmp/bad.ini" --config "$tmp/bad.ini"
# Keys the chosen ensemble, law or strategy does not read (given explicitly).
expect_error ensemble.shear_stress_ratio --ensemble.type=constant_volume --ensemble.shear_stress_ratio=0.3
expect_error ensemble.volume_fraction --ensemble.volume_fraction=0.6
expect_error ensemble.shear_rate --ensemble.type=constant_stress --ensemble.shear_rate=1e-3
expect_error ensemble.pressure --ensemble.type=fixed_cell --ensemble.pressure=1e-3
expect_error run.preparation --ensemble.type=constant_volume --run.preparation=dilute
expect_error contact.friction --contact.law=frictionless --contact.friction=0.5
expect_error contact.lever_arm --contact.law=frictionless --contact.lever_arm=radius
expect_error neighbour.inner_skin --neighbour.strategy=verlet_list --neighbour.inner_skin=0.01
expect_error neighbour.skin --neighbour.strategy=linked_cells --neighbour.skin=0.1
printf '[ensemble]\ntype = constant_volume\nshear_stress_ratio = 0.2\n' > "$tmp/ignored.ini"
expect_error ensemble.shear_stress_ratio "$tmp/ignored.ini"
# Huge N: refused from the memory estimate before anything is allocated (quickly).
t0=$(date +%s)
expect_error system.particles --system.particles=4000000000
expect_error "GiB available" --system.particles=100000000
check_fast=$(( $(date +%s) - t0 ))
if [ $check_fast -le 5 ]; then pass=$((pass+1)); else echo "FAIL: huge N took ${check_fast}s"; fail=$((fail+1)); fi
# Checkpoints: cut before the contacts section, reduced coordinates outside [0, 1), a bad phase.
printf 'gdem_checkpoint 3\ntime 0 step 0\ncell 5 0 0 5 0 5\nparticles 2\n0 1 1 0.1 0.1 0.1 0 0 0 0 0 0\n1 1 1 0.5 0.5 0.5 0 0 0 0 0 0\n' > "$tmp/cut.txt"
expect_error "cut.txt:6: unexpected end of file, expected 'contacts <K>'" --run.restart="$tmp/cut.txt"
printf 'gdem_checkpoint 3\ntime 0 step 0\ncell 5 0 0 5 0 5\nparticles 2\n0 1 1 0.1 0.1 0.1 0 0 0 0 0 0\n1 1 1 1.5 0.5 0.5 0 0 0 0 0 0\ncontacts 0\n' > "$tmp/outside.txt"
expect_error "outside.txt:6: reduced coordinates must lie in [0, 1)" --run.restart="$tmp/outside.txt"
printf 'gdem_checkpoint 3\ntime 0 step 5\nphase production 9 0\ncell 5 0 0 5 0 5\nparticles 2\n0 1 1 0.1 0.1 0.1 0 0 0 0 0 0\n1 1 1 0.5 0.5 0.5 0 0 0 0 0 0\ncontacts 0\n' > "$tmp/phase.txt"
expect_error "phase.txt:3: expected 'phase" --run.restart="$tmp/phase.txt"
# run.overwrite with a restart file inside run.output would delete it.
mkdir -p "$tmp/inplace"; head -6 "$tmp/neg.txt" > "$tmp/inplace/state_checkpoint.txt"
msg=$("$run" --run.output="$tmp/inplace" --run.restart="$tmp/inplace/state_checkpoint.txt" --run.overwrite=true --run.progress=none 2>&1 >/dev/null); rc=$?
if [ $rc -eq 1 ] && grep -qF run.overwrite <<<"$msg"; then pass=$((pass+1)); else echo "FAIL [run.overwrite in place]: $rc $msg"; fail=$((fail+1)); fi
# --help lists every key with its default.
help=$("$run" --help)
for k in system.particles system.seed system.initial_volume_fraction ensemble.volume_fraction \
         contact.law contact.friction ensemble.type ensemble.pressure ensemble.shear_stress_ratio \
         ensemble.shear_rate neighbour.strategy run.steps run.sample_every run.output \
         run.allow_overlap; do
  if grep -qF -- "--$k" <<<"$help"; then pass=$((pass+1)); else echo "FAIL: --help lacks $k"; fail=$((fail+1)); fi
done
# The --help lists of laws, ensembles and strategies come from the driver's registry.
for name in "hooke | frictionless | hertz_mindlin" \
            "constant_stress | per_component_stress | constant_volume | pressure_shear_rate | fixed_cell" \
            "nested_verlet_list | verlet_list | linked_cells | all_pairs"; do
  if tr -s '[:space:]' ' ' <<<"$help" | grep -qF -- "$name"; then pass=$((pass+1)); else echo "FAIL: --help lacks '$name'"; fail=$((fail+1)); fi
done
# An error quoting a Boost placeholder ("%value%") is written at once, not expanded forever.
msg=$(timeout -s KILL 20 "$run" '--run.s%original_token%=1' 2>&1)
check "'%' in a command-line key: exit 1 naming it" "[ $? -eq 1 ] && grep -qF 'run.s%original_token%: unknown key' <<<\"\$msg\""
printf '[run]\n# 50%% = half\ns%%original_token%% = 1\n' >"$tmp/pct.ini"
msg=$(timeout -s KILL 20 "$run" "$tmp/pct.ini" 2>&1)
check "'%' in a file's key: exit 1 naming it" "[ $? -eq 1 ] && grep -qF 's%original_token%: unknown key' <<<\"\$msg\""
msg=$(timeout -s KILL 20 "$run" '--contact.friction=%value%' 2>&1)
check "'%value%' as a value: exit 1 quoting it" "[ $? -eq 1 ] && grep -qF \"contact.friction: the argument ('%value%')\" <<<\"\$msg\""
printf '[contact]\nfriction = x%%value%%\n' >"$tmp/pct2.ini"
msg=$(timeout -s KILL 20 "$run" "$tmp/pct2.ini" 2>&1)
check "'%' in a file's value: exit 1 naming the key" "[ $? -eq 1 ] && grep -qF \"friction: the argument ('x%value%')\" <<<\"\$msg\""
printf '[contact]\n%%invalid_line%%\n' >"$tmp/pct3.ini"
msg=$(timeout -s KILL 20 "$run" "$tmp/pct3.ini" 2>&1)
check "'%' in a file's invalid line: exit 1 quoting it" "[ $? -eq 1 ] && grep -qF \"invalid line '%invalid_line%'\" <<<\"\$msg\""
# Keys in full on the command line, as in the file: an abbreviation is an unknown key.
msg=$("$run" --run.st=5 2>&1)
check "an abbreviated key: exit 1 naming it" "[ $? -eq 1 ] && grep -qF 'run.st: unknown key' <<<\"\$msg\""
msg=$("$run" --run.overwrite=maybe 2>&1)
check "a bad boolean: exit 1 naming its key" "[ $? -eq 1 ] && grep -qF 'run.overwrite: ' <<<\"\$msg\""
finish
