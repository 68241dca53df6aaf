# Sourced by thread_ceiling.sh and threads_ab.sh: the settings they share and one timed run.
#   N (10000), STEPS (4000), STATE (required): shear_throughput --particles/--steps/--state.
N=${N:-10000}
STEPS=${STEPS:-4000}
: "${STATE:?set STATE to a state file for shear_throughput --state (see docs/performance.md)}"
# rate BIN THREADS: atom-steps per second of one shear_throughput run.
rate() { "$1" --particles "$N" --state "$STATE" --steps "$STEPS" --threads "$2" |
  sed -n 's/^RESULT.*atom_steps_per_s=\([^ ]*\).*/\1/p'; }
