#!/usr/bin/env bash
# Runs the README's Slurm recipe on a one-node Slurm cluster on this machine and checks
# that the merged summary.json is byte-identical to an unsharded run's.
#
#   tests/slurm/run.sh [path/to/doorsim]     (default: target/release/doorsim)
#
# Installs Debian's slurm-wlm and munge when sbatch is missing (needs root and apt),
# configures a cluster of this one host (slurmctld + slurmd, munge authentication), takes
# `shards.sbatch` and the submit commands verbatim from README.md, scales them down
# (4 array tasks of 1 CPU, 10 trials per scenario), submits, waits, and compares. Also
# checks that a shard that fails cancels the merge instead of leaving it pending.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/../.." && pwd)"
doorsim="$(realpath "${1:-$root/target/release/doorsim}")"
[ -x "$doorsim" ] || { echo "no doorsim binary at $doorsim (cargo build --release)" >&2; exit 2; }

install_slurm() {
  command -v sbatch >/dev/null && return
  export DEBIAN_FRONTEND=noninteractive
  apt-get install -y --no-install-recommends slurm-wlm munge >/dev/null ||
    { apt-get update >/dev/null && apt-get install -y --no-install-recommends slurm-wlm munge >/dev/null; }
}

start_munge() {
  mkdir -p /etc/munge /var/lib/munge /var/log/munge /run/munge
  [ -s /etc/munge/munge.key ] || dd if=/dev/urandom of=/etc/munge/munge.key bs=1024 count=1 status=none
  chown -R munge:munge /etc/munge /var/lib/munge /var/log/munge /run/munge
  chmod 0400 /etc/munge/munge.key
  pgrep -x munged >/dev/null || runuser -u munge -- /usr/sbin/munged
}

configure_slurm() {
  local host cpus mem
  host="$(hostname -s)"
  cpus="$(nproc)"
  mem="$(awk '/MemTotal/ { print int($2 / 1024) - 512 }' /proc/meminfo)"
  mkdir -p /etc/slurm /var/spool/slurmctld /var/spool/slurmd /var/log/slurm
  cat >/etc/slurm/slurm.conf <<EOF
ClusterName=doorsim
SlurmctldHost=$host
SlurmUser=root
AuthType=auth/munge
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
ReturnToService=2
StateSaveLocation=/var/spool/slurmctld
SlurmdSpoolDir=/var/spool/slurmd
SlurmctldLogFile=/var/log/slurm/slurmctld.log
SlurmdLogFile=/var/log/slurm/slurmd.log
JobAcctGatherType=jobacct_gather/none
MpiDefault=none
SchedulerParameters=defer_batch
NodeName=$host CPUs=$cpus RealMemory=$mem State=UNKNOWN
PartitionName=debug Nodes=$host Default=YES MaxTime=INFINITE State=UP
EOF
}

start_slurm() {
  pgrep -x slurmctld >/dev/null || slurmctld
  pgrep -x slurmd >/dev/null || slurmd
  for _ in $(seq 60); do
    sinfo -h -o %t 2>/dev/null | grep -qE '^(idle|mix|alloc)' && return
    sleep 1
  done
  echo "the Slurm node did not come up:" >&2
  sinfo >&2 || true
  tail -20 /var/log/slurm/slurmctld.log /var/log/slurm/slurmd.log >&2 || true
  exit 1
}

# A fenced block of README.md: the first ```sh block after the line containing $1.
readme_block() {
  awk -v mark="$1" 'index($0, mark) { found = 1; next }
    found && /^```sh$/ { inside = 1; next }
    inside && /^```$/ { exit }
    inside { print }' "$root/README.md"
}

# The recipe, scaled down to this machine.
scaled() {
  sed -e 's/--array=0-15/--array=0-3/' -e 's/--cpus-per-task=8/--cpus-per-task=1/' \
      -e 's/--time=02:00:00/--time=00:10:00/' -e 's/--trials 2000/--trials 10/'
}

wait_for_jobs() {
  for _ in $(seq 600); do
    [ -z "$(squeue -h -u root 2>/dev/null)" ] && return
    sleep 1
  done
  echo "jobs still queued after 10 minutes:" >&2
  squeue >&2
  exit 1
}

install_slurm
start_munge
configure_slurm
start_slurm

work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
cd "$work"
export PATH="$(dirname "$doorsim"):$PATH"
readme_block 'Save this as `shards.sbatch`' | scaled >shards.sbatch
readme_block 'then submit it and a merge' | scaled >submit.sh
[ -s shards.sbatch ] && [ -s submit.sh ] || { echo "README's Slurm recipe not found" >&2; exit 1; }
head -1 shards.sbatch | grep -q '^#!/bin/bash' || { echo "shards.sbatch does not start with #!" >&2; exit 1; }

started=$SECONDS
bash submit.sh
wait_for_jobs
[ -f runs/r1/all/summary.json ] || { echo "no merged summary; shard logs:" >&2; cat slurm-*.out >&2; exit 1; }
doorsim run regression --trials 10 --jobs "$(nproc)" --out unsharded >/dev/null
cmp runs/r1/all/summary.json unsharded/summary.json
# Trial lines agree but for wall_time_s, the one field that is not a function of the trial.
python3 - runs/r1/all/results.jsonl unsharded/results.jsonl <<'PY'
import json, sys
a, b = ([{k: v for k, v in json.loads(l).items() if k != "wall_time_s"} for l in open(f)]
        for f in sys.argv[1:])
sys.exit(0 if a == b else "merged results.jsonl differs from the unsharded run's")
PY
echo "slurm: 4 shards + merge byte-identical to the unsharded run ($((SECONDS - started)) s)"

# Resubmitting the same array continues (--resume) instead of refusing the folders.
rm -rf runs/r1/all
bash submit.sh
wait_for_jobs
cmp runs/r1/all/summary.json unsharded/summary.json
echo "slurm: a resubmitted array resumes its shards and merges the same summary"

# A failing shard cancels the dependent merge (--kill-on-invalid-dep=yes).
rm -rf runs
sed -e 's/--trials 10/--trials 10 --seed nonsense/' shards.sbatch >bad.sbatch
jid=$(sbatch --parsable bad.sbatch)
mid=$(sbatch --parsable --dependency=afterok:$jid --kill-on-invalid-dep=yes \
  --wrap 'doorsim merge runs/r1/shard-* --out runs/r1/all')
wait_for_jobs
[ ! -e runs/r1/all ] || { echo "merge $mid ran after a failed shard" >&2; exit 1; }
echo "slurm: a failed shard cancels the merge"
