#!/usr/bin/env bash
# The sharded proof on a real Slurm cluster: a single-node cluster on this machine
# (slurmctld and slurmd on localhost, munge authentication), the proof submitted as a job
# array of N parts (scripts/shards/slurm.sbatch), then a dependent job that merges the parts
# and audits the whole certificate. docs/sharding.md holds the output of a run.
#
#   scripts/shards/slurm-local.sh [N [MODEL [VEHICLE]]]     (defaults: 4, the 2-64-64-1)
#
# Needs root: it installs Debian's slurm-wlm and munge when missing, writes
# /etc/slurm/slurm.conf and starts munged, slurmctld and slurmd (those already running are
# reused). Exit status: the audit's (0 valid), 70 when the cluster does not come up.
set -euo pipefail
cd "$(dirname "$0")/../.."
n=${1:-4}
model=$(realpath "${2:-certificates/paper_car_2x64x64.json}")
vehicle=$(realpath "${3:-certificates/paper_car.toml}")

missing=()
for p in slurm-wlm munge; do dpkg -s "$p" > /dev/null 2>&1 || missing+=("$p"); done
if [ ${#missing[@]} -gt 0 ]; then
  apt-get update -q
  DEBIAN_FRONTEND=noninteractive apt-get install -y -q --no-install-recommends "${missing[@]}"
fi
cargo build --release --quiet --bin clfcert
bin=$PWD/target/release

host=$(hostname -s)
mem=$(($(awk '/MemTotal/ {print $2}' /proc/meminfo) / 1024 - 1024))
mkdir -p /etc/slurm /var/spool/slurmctld /var/spool/slurmd /var/log/slurm
cat > /etc/slurm/slurm.conf << EOF
ClusterName=clfcert
SlurmctldHost=$host
SlurmUser=root
AuthType=auth/munge
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
StateSaveLocation=/var/spool/slurmctld
SlurmdSpoolDir=/var/spool/slurmd
SlurmctldLogFile=/var/log/slurm/slurmctld.log
SlurmdLogFile=/var/log/slurm/slurmd.log
JobCompType=jobcomp/filetxt
JobCompLoc=/var/log/slurm/jobcomp.log
ReturnToService=2
NodeName=$host CPUs=$(nproc) RealMemory=$mem State=UNKNOWN
PartitionName=main Nodes=$host Default=YES MaxTime=INFINITE State=UP
EOF

[ -s /etc/munge/munge.key ] || mungekey --create --force
install -d -o munge -g munge -m 0755 /run/munge
pgrep -x munged > /dev/null || runuser -u munge -- /usr/sbin/munged
pgrep -x slurmctld > /dev/null || slurmctld
pgrep -x slurmd > /dev/null || slurmd
for _ in $(seq 60); do
  state=$(sinfo -h -n "$host" -o %t 2> /dev/null || true)
  [ "$state" = idle ] && break
  sleep 1
done
[ "$state" = idle ] || { echo "slurm-local: node $host is '${state:-down}', not idle"; exit 70; }
sinfo

work=$(mktemp -d /tmp/clfcert-slurm.XXXXXX)
echo "slurm-local: $n parts of $(basename "$model") in $work"
# The tasks' exit statuses are certify's (1 refuted, 2 inconclusive): the audit decides.
jid=$(PATH=$bin:$PATH sbatch --parsable --chdir="$work" --array="1-$n" \
  scripts/shards/slurm.sbatch "$model" "$vehicle" "$work")
echo "slurm-local: submitted array job $jid"
status=0
mid=$(PATH=$bin:$PATH sbatch --parsable --chdir="$work" --dependency="afterany:$jid" \
  --job-name=clfcert-merge --output=merge-%j.log --wait --wrap \
  "clfcert merge part*.json -o whole.cert.json && \
   clfcert audit whole.cert.json --model '$model' --vehicle '$vehicle' --with-z3") || status=$?
# Slurm's own record of the jobs (jobcomp/filetxt): id, name, state, exit code, times.
grep -E "(JobId=$mid |ArrayJobId=$jid )" /var/log/slurm/jobcomp.log | tr ' ' '\n' |
  awk -F= '$1 == "JobId" { if (line) print line; line = "" }
    $1 ~ /^(JobId|Name|JobState|ExitCode|NodeList|SubmitTime|StartTime|EndTime|ArrayJobId|ArrayTaskId)$/ { line = line " " $0 }
    END { print line }'
cat "$work"/merge-*.log
echo "slurm-local: merge-and-audit job $mid exited $status"
exit "$status"
