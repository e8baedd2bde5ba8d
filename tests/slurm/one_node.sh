#!/usr/bin/env bash
# Proves `boomlab sweep` on a real Slurm: starts a one-node cluster on this machine (Debian's
# slurm-wlm and munge, installed here when missing; REFERENCE §8), runs tests/slurm/small.toml as
# a four-task array job with `sbatch --wait`, merges the shards and compares the merged tables
# byte for byte with the same sweep run locally. The daemons it starts are stopped by their
# process ids on exit; a munged that was already running is left alone.
#
# Usage: tests/slurm/one_node.sh PATH/TO/boomlab       (as root: it installs packages and
#        starts daemons). Exit 0 when the cluster run equals the local run.
set -euo pipefail
bin="$(realpath "${1:?usage: one_node.sh PATH/TO/boomlab}")"
here="$(cd "$(dirname "$0")" && pwd)"
sweep="$here/small.toml"
if [ "$(id -u)" != 0 ]; then
  echo "one_node.sh: must run as root (it installs slurm-wlm and munge and starts their daemons)" >&2
  exit 2
fi
if ! command -v slurmctld >/dev/null || ! command -v munged >/dev/null; then
  echo "installing slurm-wlm and munge" >&2
  DEBIAN_FRONTEND=noninteractive apt-get update -qq
  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq slurm-wlm munge >/dev/null
fi

work="$(mktemp -d /tmp/boomlab-slurm.XXXXXX)"
pids=()
cleanup() {
  for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done
  for p in "${pids[@]}"; do
    for _ in $(seq 50); do kill -0 "$p" 2>/dev/null || break; sleep 0.1; done
  done
  rm -rf "$work"
}
trap cleanup EXIT

# munge: a key if there is none, the daemon as user munge unless one runs.
mkdir -p /etc/munge /run/munge /var/log/munge /var/lib/munge
[ -s /etc/munge/munge.key ] || mungekey -c -k /etc/munge/munge.key
chown -R munge:munge /etc/munge /run/munge /var/log/munge /var/lib/munge
chmod 400 /etc/munge/munge.key
if ! munge -n 2>/dev/null | unmunge >/dev/null 2>&1; then
  rm -f /run/munge/munged.pid
  su -s /bin/sh munge -c munged
  for _ in $(seq 50); do [ -s /run/munge/munged.pid ] && break; sleep 0.1; done
  pids+=("$(cat /run/munge/munged.pid)")
fi
munge -n | unmunge | grep -q "STATUS: *Success"

# Slurm with its own configuration and folders (SLURM_CONF), so the system's is untouched.
host="$(hostname -s)"
mem_mb=$(( $(awk '/MemTotal/ {print $2}' /proc/meminfo) / 1024 - 512 ))
mkdir -p "$work/state" "$work/spool" "$work/out"
export SLURM_CONF="$work/slurm.conf"
cat > "$SLURM_CONF" <<CONF
ClusterName=boomlab
SlurmctldHost=$host
AuthType=auth/munge
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SlurmUser=root
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
JobAcctGatherType=jobacct_gather/none
ReturnToService=2
StateSaveLocation=$work/state
SlurmdSpoolDir=$work/spool
SlurmctldPidFile=$work/slurmctld.pid
SlurmdPidFile=$work/slurmd.pid
SlurmctldLogFile=$work/slurmctld.log
SlurmdLogFile=$work/slurmd.log
NodeName=$host CPUs=$(nproc) RealMemory=$mem_mb State=UNKNOWN
PartitionName=main Nodes=$host Default=YES MaxTime=INFINITE State=UP
CONF
slurmctld
for _ in $(seq 50); do [ -s "$work/slurmctld.pid" ] && break; sleep 0.1; done
pids+=("$(cat "$work/slurmctld.pid")")
slurmd
for _ in $(seq 50); do [ -s "$work/slurmd.pid" ] && break; sleep 0.1; done
pids+=("$(cat "$work/slurmd.pid")")
for _ in $(seq 60); do
  sinfo -h -o %T 2>/dev/null | grep -q idle && break
  sleep 0.5
done
sinfo -h -o "%P %D %T" | grep -q idle || { echo "one_node.sh: the node did not come up" >&2; cat "$work/slurmctld.log" "$work/slurmd.log" >&2; exit 1; }
echo "slurm: one node up ($(sinfo -h -o '%N %c CPUs %T'))"

# The array job, the merge, and the same sweep run locally.
"$bin" sweep "$sweep" --emit slurm --tasks 4 --time 00:10:00 --out "$work/out/cluster" > "$work/job.sbatch"
sbatch --wait "$work/job.sbatch"
ls -d "$work"/out/cluster/shard_* | wc -l | grep -qx 4 || { echo "one_node.sh: expected 4 shard folders" >&2; cat "$work"/out/cluster/slurm-*.log >&2; exit 1; }
"$bin" sweep merge "$work"/out/cluster/shard_* --out "$work/out/cluster"
"$bin" sweep "$sweep" --out "$work/out/local" --jobs 2 >/dev/null
for f in results.csv points.csv sweep.json; do
  cmp "$work/out/cluster/$f" "$work/out/local/$f"
done
echo "slurm: the four-task array run equals the local run (results.csv, points.csv, sweep.json)"
