#!/usr/bin/env bash
# Start a single-node Slurm cluster on this machine, as root, without systemd
# or cgroups: munged, slurmctld and slurmd are started directly, with every
# file (config, key, sockets, state, logs, pid files) under DIR.
#
#   scripts/slurm/start.sh DIR        # then: export SLURM_CONF=DIR/slurm.conf
#   scripts/slurm/stop.sh DIR
#
# Ports: SLURMCTLD_PORT and SLURMD_PORT (default 6817, 6818). Needs the Debian
# packages slurmctld, slurmd, slurm-client and munge (scripts/slurm/install.sh).
# Prints "export SLURM_CONF=..." on success; exits 1 with the reason and the
# daemons' log tails otherwise. Waits until the node is idle (at most 60 s).
set -euo pipefail
dir="${1:?usage: start.sh DIR}"
ctld_port="${SLURMCTLD_PORT:-6817}"
slurmd_port="${SLURMD_PORT:-6818}"

fail() {
  echo "slurm start: $*" >&2
  for f in "$dir"/munged.log "$dir"/slurmctld.log "$dir"/slurmd.log; do
    [ -f "$f" ] && { echo "--- $f" >&2; tail -n 15 "$f" >&2; }
  done
  exit 1
}

[ "$(id -u)" -eq 0 ] || fail "must run as root (SlurmUser=root, slurmd runs jobs as their user)"
for b in munged mungekey slurmctld slurmd sbatch sinfo scontrol; do
  command -v "$b" >/dev/null || [ -x "/usr/sbin/$b" ] || fail "$b not found (install: scripts/slurm/install.sh)"
done
export PATH="$PATH:/usr/sbin"

mkdir -p "$dir"
dir="$(cd "$dir" && pwd)"
# munged refuses a socket unless every folder on its path is world-executable
# (a mktemp -d folder is 700).
chmod 755 "$dir"
mkdir -p "$dir/munge" "$dir/state" "$dir/spool" "$dir/log"
chmod 755 "$dir/munge"
chmod 700 "$dir/state" "$dir/spool"
p="$dir"
while [ "$p" != "/" ]; do
  p="$(dirname "$p")"
  perms="$(stat -c %a "$p")"
  (( 8#$perms & 8#001 )) || fail "$p is not world-executable (mode $perms): munged refuses a socket below it"
done

[ -f "$dir/munge/munge.key" ] || mungekey --create --keyfile="$dir/munge/munge.key" >/dev/null
chmod 600 "$dir/munge/munge.key"
socket="$dir/munge/munge.socket.2"
munged --force --socket="$socket" --key-file="$dir/munge/munge.key" \
  --pid-file="$dir/munged.pid" --log-file="$dir/munged.log" \
  --seed-file="$dir/munge/munged.seed" || fail "munged did not start"

host="$(hostname -s)"
node="$(slurmd -C | head -n 1)"
case "$node" in NodeName=*) ;; *) fail "slurmd -C printed no node line: $node" ;; esac
# The node line names the short host name; make sure it is the one used here.
node="NodeName=$host ${node#NodeName=* }"
cat > "$dir/slurm.conf" <<CONF
# Single-node test cluster written by scripts/slurm/start.sh.
ClusterName=airgem-test
SlurmctldHost=$host
SlurmUser=root
SlurmctldPort=$ctld_port
SlurmdPort=$slurmd_port
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$socket
StateSaveLocation=$dir/state
SlurmdSpoolDir=$dir/spool
SlurmctldPidFile=$dir/slurmctld.pid
SlurmdPidFile=$dir/slurmd.pid
SlurmctldLogFile=$dir/slurmctld.log
SlurmdLogFile=$dir/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
SchedulerType=sched/backfill
SchedulerParameters=batch_sched_delay=0
ReturnToService=2
MpiDefault=none
MinJobAge=300
KillWait=5
$node State=UNKNOWN
PartitionName=debug Nodes=ALL Default=YES MaxTime=INFINITE State=UP
CONF
export SLURM_CONF="$dir/slurm.conf"

slurmctld -f "$SLURM_CONF" -i || fail "slurmctld did not start"
slurmd -f "$SLURM_CONF" || fail "slurmd did not start"

for _ in $(seq 1 120); do
  state="$(sinfo -h -N -o %T 2>/dev/null | head -n 1 || true)"
  case "$state" in idle*) echo "export SLURM_CONF=$SLURM_CONF"; exit 0 ;; esac
  sleep 0.5
done
fail "node not idle after 60 s (state: '${state:-none}')"
