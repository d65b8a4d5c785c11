#!/usr/bin/env bash
# Stop the cluster started by scripts/slurm/start.sh DIR: slurmd, slurmctld
# and munged, by the pids in their pid files under DIR (never by name, so
# other daemons on the machine are left alone). Waits up to 10 s for each.
set -uo pipefail
dir="${1:?usage: stop.sh DIR}"
for d in slurmd slurmctld munged; do
  f="$dir/$d.pid"
  [ -f "$f" ] || continue
  pid="$(tr -dc 0-9 < "$f")"
  [ -n "$pid" ] || continue
  # Only a process whose command is the daemon named by the pid file.
  if [ "$(cat "/proc/$pid/comm" 2>/dev/null)" = "$d" ]; then
    kill "$pid" 2>/dev/null
    for _ in $(seq 1 100); do
      [ -d "/proc/$pid" ] || break
      sleep 0.1
    done
    [ -d "/proc/$pid" ] && kill -9 "$pid" 2>/dev/null
  fi
  rm -f "$f"
done
exit 0
