#!/usr/bin/env bash
# gdem-study on a cluster scheduler: runs examples/studies/smoke.ini locally, as a SLURM job array
# on a single-node SLURM started here (slurmctld + slurmd + munged on localhost), and as a GNU
# parallel job list; the collected study.csv of both must equal the local run's.
#   bash scripts/test_slurm.sh [BUILD_DIR]      (default build/release; needs root for apt-get
#                                                and the daemons; about a minute)
# Installs Debian's slurm-wlm, munge and parallel if missing. The daemons use their own
# configuration and ports in a temporary folder, and are stopped on exit.
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build/release}
root=$PWD
[ "$(id -u)" = 0 ] || { echo "test_slurm: needs root (munged and slurmd run as root here)" >&2; exit 1; }
missing=()
for p in slurm-wlm munge parallel python3; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "test_slurm: installing ${missing[*]}" >&2
  apt-get update -qq
  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "${missing[@]}" >&2
fi
cmake --build "$build" --target gdem-run gdem-calibrate -j2 >/dev/null
export GDEM_RUN=$root/$build/examples/gdem-run GDEM_CALIBRATE=$root/$build/examples/gdem-calibrate
study=$root/scripts/gdem-study
work=$(mktemp -d /tmp/gdem-slurm.XXXXXX)
chmod 755 "$work"  # munged (user munge) works in a folder below it
cleanup() {
  local rc=$?
  for f in "$work"/slurmd.pid "$work"/slurmctld.pid "$work"/munged.pid; do
    [ -s "$f" ] && kill "$(cat "$f")" 2>/dev/null || true
  done
  sleep 1
  for f in "$work"/slurmd.pid "$work"/slurmctld.pid "$work"/munged.pid; do
    [ -s "$f" ] && kill -9 "$(cat "$f")" 2>/dev/null || true
  done
  [ $rc = 0 ] && rm -rf "$work" || echo "test_slurm: FAILED; files kept in $work" >&2
  exit $rc
}
trap cleanup EXIT
fail() { echo "test_slurm: FAIL: $*" >&2; exit 1; }

# --- the reference: the local run ------------------------------------------------------------
"$study" run examples/studies/smoke.ini --out "$work/local" --jobs 2 >"$work/local.log" 2>&1 ||
  { cat "$work/local.log"; fail "local run"; }

# --- GNU parallel ----------------------------------------------------------------------------
"$study" emit parallel examples/studies/smoke.ini --out "$work/par" >/dev/null
[ "$(wc -l <"$work/par/parallel/jobs.txt")" = 3 ] || fail "jobs.txt does not list 3 points"
parallel --jobs 2 --joblog "$work/par/joblog" <"$work/par/parallel/jobs.txt" >"$work/par.log" 2>&1 ||
  { cat "$work/par.log"; fail "GNU parallel run"; }
"$study" collect "$work/par" >/dev/null
cmp "$work/local/study.csv" "$work/par/study.csv" || fail "GNU parallel study.csv differs from the local one"
echo "test_slurm: GNU parallel: study.csv equals the local run's"

# --- munge -----------------------------------------------------------------------------------
mkdir -p "$work/munge" /var/lib/munge /var/log/munge /etc/munge
chown munge: "$work/munge" /var/lib/munge /var/log/munge
chmod 700 "$work/munge"
[ -s /etc/munge/munge.key ] || { dd if=/dev/urandom of=/etc/munge/munge.key bs=1024 count=1 2>/dev/null;
  chown munge: /etc/munge/munge.key; chmod 400 /etc/munge/munge.key; }
sock=$work/munge/munge.socket
runuser -u munge -- /usr/sbin/munged --socket="$sock" --pid-file="$work/munge/munged.pid" \
  --log-file="$work/munge/munged.log" --seed-file="$work/munge/seed" --force
for _ in $(seq 50); do [ -s "$work/munge/munged.pid" ] && break; sleep 0.1; done
cp "$work/munge/munged.pid" "$work/munged.pid"
munge -S "$sock" -n | unmunge -S "$sock" | grep -q Success || fail "munge does not authenticate"

# --- slurmctld and slurmd on localhost, own ports and folders ---------------------------------
mkdir -p "$work"/{state,spool,log}
mem=$(awk '/MemTotal/ {print int($2 / 1024 / 2)}' /proc/meminfo)
cpus=$(nproc)
export SLURM_CONF=$work/slurm.conf
cat >"$SLURM_CONF" <<EOF
ClusterName=gdemtest
SlurmctldHost=localhost
SlurmctldPort=16817
SlurmdPort=16818
SlurmUser=root
AuthType=auth/munge
AuthInfo=socket=$sock
CredType=cred/munge
MpiDefault=none
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
StateSaveLocation=$work/state
SlurmdSpoolDir=$work/spool
SlurmctldPidFile=$work/slurmctld.pid
SlurmdPidFile=$work/slurmd.pid
SlurmctldLogFile=$work/log/slurmctld.log
SlurmdLogFile=$work/log/slurmd.log
ReturnToService=2
SchedulerType=sched/backfill
NodeName=localhost CPUs=$cpus RealMemory=$mem State=UNKNOWN
PartitionName=debug Nodes=localhost Default=YES MaxTime=INFINITE State=UP
EOF
/usr/sbin/slurmctld -f "$SLURM_CONF"
/usr/sbin/slurmd -f "$SLURM_CONF" -N localhost
for _ in $(seq 100); do
  sinfo -h -o %T 2>/dev/null | grep -q idle && break
  sleep 0.2
done
sinfo -h -o %T | grep -q idle || { tail -20 "$work"/log/*.log; fail "the node is not idle"; }

# --- the emitted job array -------------------------------------------------------------------
"$study" emit slurm examples/studies/smoke.ini --out "$work/slurm" --time 00:10:00 --grace 30 >/dev/null
grep -q -- "--array=0-2" "$work/slurm/slurm/study.sbatch" || fail "the array does not have 3 tasks"
sbatch --wait "$work/slurm/slurm/study.sbatch" >"$work/sbatch.log" 2>&1 ||
  { cat "$work/sbatch.log" "$work"/slurm/slurm/task_*.out; fail "the job array failed"; }
"$study" collect "$work/slurm" >/dev/null
cmp "$work/local/study.csv" "$work/slurm/study.csv" || fail "SLURM study.csv differs from the local one"
echo "test_slurm: SLURM job array: study.csv equals the local run's"
