#!/usr/bin/env bash
# vs_lammps.sh — gdem's shear_throughput side by side with LAMMPS (docs/performance.md).
#
# Same physics and parameters on both sides: N polydisperse Hookean spheres (d in [0.9, 1.1]),
# mu_s = 0.3, kn = kt = 1, gamma_n = 0.5/tc, gamma_t = gamma_n/2, dt = 0.02 tc, phi = 0.58,
# constant-volume simple shear at erate = dv_x/dy = 8.68e-4 (Lees–Edwards), Verlet skin 0.2
# checked every step. LAMMPS: the decks in benchmarks/lammps (shear_prepare.in to prepare a steady sheared
# restart, shear_bench.in to time it), 1 rank, newton off, OMP_NUM_THREADS=1. gdem: shear_throughput,
# timing the same configuration (by default LAMMPS's restart, converted with write_data and read
# with --lammps-data; with SAME_STATE=0 its own state, prepared the same way: insertion,
# frictionless compression, relaxation, strain-3 shear). For each N the two are run alternately REPS times
# (the order swapped every repetition), NSTEPS = ATOMSTEPS / N steps each, and the ratio of
# particle-steps per second gdem/LAMMPS is reported per pair with min/median/max.
#
#   benchmarks/vs_lammps.sh                          # N = 2000, 3 pairs, ATOMSTEPS = 4e7
#   NLIST="2000 10000" REPS=5 benchmarks/vs_lammps.sh
#
# Environment: NLIST, REPS, ATOMSTEPS, WORK (scratch dir, default /tmp/gdem_vs_lammps; prepared
# states are kept there and reused), RESULTS (default $WORK/vs_lammps_results.txt),
# LAMMPS_DECKS (default <repo>/benchmarks/lammps), GDEM_ARGS (extra shear_throughput
# options, e.g. "--neighbour verlet_list" for the single-level list), SAME_STATE (1, the default: gdem times
# LAMMPS's own prepared configuration, converted by LAMMPS's write_data, instead of its own; the
# contact histories then start at zero; 0: each code times its own prepared state),
# GDEM_BIN (default <repo>/build/perf/benchmarks/shear_throughput), LMP (default lmp),
# LMP_LAUNCH (a command prefix for the timed LAMMPS runs only; e.g. to compare on two cores:
# LMP_LAUNCH="mpirun --allow-run-as-root -np 2" GDEM_ARGS="--threads 2").
# Build gdem first:
#   cmake -S . -B build/perf -DCMAKE_BUILD_TYPE=Release -DGDEM_BUILD_BENCHMARKS=ON \
#         -DGDEM_BUILD_TESTS=OFF -DGDEM_BUILD_EXAMPLES=OFF
#   cmake --build build/perf --target shear_throughput
# Run nothing else on the machine meanwhile; the load average is printed at the start and end, and
# both programs' CPU use (process CPU time / wall time; below ~99% the run was descheduled, so its
# wall-clock rate is not trustworthy) is printed as the last column. Two ratios are reported: of
# wall-clock rates (what LAMMPS prints) and of CPU-time rates (atom-steps per CPU second = wall rate
# x 100 / CPU%), which is less sensitive to other jobs taking the cores.
set -euo pipefail

ROOT=$(git -C "$(dirname "$0")" rev-parse --show-toplevel)
DECKS=${LAMMPS_DECKS:-$ROOT/benchmarks/lammps}
GDEM_BIN=${GDEM_BIN:-$ROOT/build/perf/benchmarks/shear_throughput}
LMP=${LMP:-lmp}
read -r -a LMP_PREFIX <<< "${LMP_LAUNCH:-}"
WORK=${WORK:-/tmp/gdem_vs_lammps}
NLIST=${NLIST:-2000}
REPS=${REPS:-3}
ATOMSTEPS=${ATOMSTEPS:-40000000}
PHI=0.58
MU=0.3
ERATE=8.68e-4
SKIN=${SKIN:-0.2}  # Verlet skin on both sides (env override)
GDEM_ARGS=${GDEM_ARGS:-} # extra shear_throughput options, e.g. "--neighbour verlet_list"
SAME_STATE=${SAME_STATE:-1} # 1 (default): gdem starts from LAMMPS's prepared state (write_data of the restart)
PREPSTEPS=78000 # shear steps of the preparation: strain 3 at erate, dt
SEED=4242

if ! command -v "$LMP" > /dev/null 2>&1; then
  echo "vs_lammps.sh: '$LMP' not found (Debian: apt-get install lammps); nothing to compare"
  exit 0
fi
for f in shear_prepare.in shear_bench.in; do
  [ -f "$DECKS/$f" ] || { echo "vs_lammps.sh: $DECKS/$f missing (set LAMMPS_DECKS)" >&2; exit 1; }
done
[ -x "$GDEM_BIN" ] || { echo "vs_lammps.sh: $GDEM_BIN not built (see the header)" >&2; exit 1; }
DECKS=$(cd "$DECKS" && pwd)
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMP_NUM_THREADS=1
mkdir -p "$WORK"
cd "$WORK"
RESULTS=${RESULTS:-$WORK/vs_lammps_results.txt}

# LAMMPS log -> "atomsteps/s loop_s steps rebuilds dangerous Pair% Neigh% Comm% Modify% Z cpu%"
lammps_parse() {
  python3 - "$1" << 'EOF'
import re, sys
text = open(sys.argv[1]).read()
loops = re.findall(r"Loop time of (\S+) on \d+ procs for (\d+) steps with (\d+) atoms", text)
loop, steps, atoms = float(loops[-1][0]), int(loops[-1][1]), int(loops[-1][2])
tail = text[text.rfind("Loop time of"):]
def pct(name):
    m = re.search(r"^%s\s*\|.*\|\s*(\S+)\s*$" % name, tail, re.M)
    return m.group(1) if m else "nan"
def count(label):
    m = re.search(label + r"\s*=\s*(\d+)", tail)
    return m.group(1) if m else "nan"
thermo = text[:text.rfind("Loop time of")].strip().splitlines()[-1].split()
# LAMMPS prints the CPU use per MPI task: times the tasks, like gdem's whole-process figure
cpu = re.search(r"([0-9.]+)% CPU use with (\d+) MPI tasks x (\d+)", tail)
cpu_all = "%.1f" % (float(cpu.group(1)) * int(cpu.group(2)) * int(cpu.group(3))) if cpu else "nan"
print("%.4e %.3f %d %s %s %s %s %s %s %s %s" % (atoms * steps / loop, loop, steps,
      count("Neighbor list builds"), count("Dangerous builds"),
      pct("Pair"), pct("Neigh"), pct("Comm"), pct("Modify"), thermo[-1], cpu_all))
EOF
}

# shear_throughput output -> "atomsteps/s loop_s steps rebuilds forces% neigh% integ% ensemble% Z cpu%"
gdem_parse() {
  sed -n 's/^RESULT //p' "$1" | tr ' ' '\n' | awk -F= '{v[$1]=$2}
    END {print v["atom_steps_per_s"], v["loop_s"], v["steps"], v["rebuilds"], v["forces_pct"],
               v["neigh_pct"], v["integ_pct"], v["ensemble_pct"], v["Z"], v["cpu_pct"]}'
}

{
  echo "# vs_lammps.sh $(date -u +%FT%TZ) host: $(env -u OMP_NUM_THREADS nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ *//')"
  echo "# LAMMPS: $("$LMP" -h | sed -n 2p | sed 's/^ *//') (${LMP_LAUNCH:-1 rank}, newton off, OMP_NUM_THREADS=1)"
  echo "# gdem: $GDEM_BIN $GDEM_ARGS ($(git -C "$ROOT" rev-parse --short HEAD)$(git -C "$ROOT" diff --quiet HEAD -- include benchmarks || echo '+local changes'))"
  echo "# phi=$PHI mu_s=$MU erate=$ERATE skin=$SKIN ATOMSTEPS=$ATOMSTEPS REPS=$REPS SAME_STATE=$SAME_STATE; load at start: $(cut -d' ' -f1-3 /proc/loadavg)"
  echo "# lammps columns: atom-steps/s loop_s steps neigh_builds dangerous Pair% Neigh% Comm% Modify% Z CPU%"
  echo "# gdem   columns: atom-steps/s loop_s steps rebuilds forces% neigh% integ% ensemble+stress% Z CPU%"
} | tee "$RESULTS"

for N in $NLIST; do
  NSTEPS=$((ATOMSTEPS / N))
  RESTART=state_N$N.restart
  GSTATE=gdem_state_N$N.txt
  if [ ! -f "$RESTART" ]; then
    echo "# preparing LAMMPS state $RESTART (strain 3) ..."
    "$LMP" -in "$DECKS/shear_prepare.in" -var N "$N" -var phi $PHI -var erate $ERATE \
      -var mu_s $MU -var skin $SKIN -var steps $PREPSTEPS -var seed $SEED -var tag prep_N$N \
      -var restartout state_N$N -log prep_N$N.log -screen none
  fi
  if [ "$SAME_STATE" != 1 ] && [ ! -f "$GSTATE" ]; then
    echo "# preparing gdem state $GSTATE (strain 3) ..."
    "$GDEM_BIN" --particles "$N" --steps 0 --phi $PHI --erate $ERATE --mu $MU --skin $SKIN \
      --prep-steps $PREPSTEPS --seed $SEED --state "$GSTATE" > gdem_prep_N$N.out
    grep '^#' gdem_prep_N$N.out
  fi
  GDEM_STATE_ARGS=(--state "$GSTATE")
  if [ "$SAME_STATE" = 1 ]; then
    LDATA=lammps_state_N$N.data
    if [ ! -f "$LDATA" ]; then
      printf 'read_restart %s\nwrite_data %s nocoeff\n' "$RESTART" "$LDATA" > convert_N$N.in
      "$LMP" -in convert_N$N.in -log none -screen none
    fi
    GDEM_STATE_ARGS=(--lammps-data "$LDATA")
  fi
  ratios=()
  cpuratios=()
  for rep in $(seq 1 "$REPS"); do
    run_lammps() {
      "${LMP_PREFIX[@]}" "$LMP" -in "$DECKS/shear_bench.in" -var rfile "$RESTART" -var nsteps "$NSTEPS" \
        -var erate $ERATE -var skin $SKIN -var newton off -log lammps_N${N}_r$rep.log \
        -screen none < /dev/null > /dev/null
    }
    run_gdem() {
      "$GDEM_BIN" --particles "$N" --steps "$NSTEPS" --phi $PHI --erate $ERATE --mu $MU \
        --skin $SKIN "${GDEM_STATE_ARGS[@]}" $GDEM_ARGS > gdem_N${N}_r$rep.out
    }
    if [ $((rep % 2)) -eq 1 ]; then run_lammps; run_gdem; else run_gdem; run_lammps; fi
    L=$(lammps_parse lammps_N${N}_r$rep.log)
    G=$(gdem_parse gdem_N${N}_r$rep.out)
    r=$(awk -v g="${G%% *}" -v l="${L%% *}" 'BEGIN {printf "%.3f", g / l}')
    rc=$(awk -v g="${G%% *}" -v gc="${G##* }" -v l="${L%% *}" -v lc="${L##* }" \
      'BEGIN {printf "%.3f", (g * 100 / gc) / (l * 100 / lc)}')
    ratios+=("$r")
    cpuratios+=("$rc")
    {
      echo "N=$N rep=$rep lammps: $L"
      echo "N=$N rep=$rep gdem:   $G"
      echo "N=$N rep=$rep ratio gdem/lammps = $r (wall clock), $rc (CPU time)"
    } | tee -a "$RESULTS"
  done
  summary() { # $1 = label, then the ratios
    local label=$1
    shift
    printf '%s\n' "$@" | sort -g | awk -v n="$N" -v lab="$label" '{a[NR] = $1}
      END {med = (NR % 2) ? a[(NR + 1) / 2] : (a[NR / 2] + a[NR / 2 + 1]) / 2;
           printf "N=%s ratio gdem/lammps (%s) over %d pairs: min %.3f median %.3f max %.3f\n",
                  n, lab, NR, a[1], med, a[NR]}'
  }
  { summary "wall clock" "${ratios[@]}"; summary "CPU time" "${cpuratios[@]}"; } | tee -a "$RESULTS"
done
echo "# load at end: $(cut -d' ' -f1-3 /proc/loadavg)" | tee -a "$RESULTS"
