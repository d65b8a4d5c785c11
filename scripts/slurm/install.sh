#!/usr/bin/env bash
# Install the Debian packages of a single-node Slurm cluster (slurmctld,
# slurmd, slurm-client, munge) when any of them is missing. Needs root and
# apt-get; does nothing when everything is installed. No service is started
# (scripts/slurm/start.sh starts the daemons directly).
set -euo pipefail
pkgs=(slurmctld slurmd slurm-client munge)
missing=()
for p in "${pkgs[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "slurm: packages present (${pkgs[*]})"
  exit 0
fi
if [ "$(id -u)" -ne 0 ] || ! command -v apt-get >/dev/null; then
  echo "slurm: missing ${missing[*]}; install them as root with apt-get (cluster tests will be skipped)" >&2
  exit 0
fi
echo "slurm: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
apt-get update -qq
apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
