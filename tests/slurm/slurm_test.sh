#!/usr/bin/env bash
# A real single-node Slurm on loopback, inside a private network and PID namespace:
#   unshare --net --pid --fork --mount-proc bash tests/slurm/slurm_test.sh RIDESWEEP PYTHON
# 4 shards of a small sweep, one made to fail; analyze refuses and names it; the failed
# shard is re-run alone; analyze passes; the dataset equals a single-machine run.
set -euo pipefail
RIDESWEEP=$1
PYTHON=$2
REPO=$(cd "$(dirname "$0")/../.." && pwd)
W=$(mktemp -d /tmp/ridesweep-slurm.XXXXXX)
export SLURM_CONF=$W/etc/slurm.conf
PIDS=()
cleanup() {
    for f in "$W"/run/slurmd.pid "$W"/run/slurmctld.pid "$W"/munge/munged.pid; do
        [ -s "$f" ] && kill "$(cat "$f")" 2>/dev/null || true
    done
}
trap cleanup EXIT
fail() { echo "slurm test FAILED: $*" >&2; for l in "$W"/log/*.log; do echo "== $l"; tail -20 "$l"; done >&2; exit 1; }

ip link set lo up
ip addr add 127.0.0.2/8 dev lo 2>/dev/null || true

mkdir -p "$W"/{etc,state,spool,run,log,munge/run}
chmod 700 "$W/munge"; chmod 755 "$W/munge/run"
mungekey -c -k "$W/munge/munge.key" >/dev/null 2>&1 || dd if=/dev/urandom of="$W/munge/munge.key" bs=1024 count=1 2>/dev/null
chmod 600 "$W/munge/munge.key"
munged --key-file="$W/munge/munge.key" --socket="$W/munge/run/munge.socket" --pid-file="$W/munge/munged.pid" \
    --log-file="$W/log/munged.log" --seed-file="$W/munge/seed" --force
MEM=$(( $(awk '/MemTotal/ {print $2}' /proc/meminfo) / 1024 / 2 ))
cat > "$SLURM_CONF" <<CONF
ClusterName=ci
SlurmctldHost=localhost(127.0.0.1)
SlurmctldPort=16817
SlurmdPort=16818
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$W/munge/run/munge.socket
StateSaveLocation=$W/state
SlurmdSpoolDir=$W/spool
SlurmctldPidFile=$W/run/slurmctld.pid
SlurmdPidFile=$W/run/slurmd.pid
SlurmctldLogFile=$W/log/slurmctld.log
SlurmdLogFile=$W/log/slurmd.log
MailProg=/bin/true
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
SchedulerType=sched/backfill
SchedulerParameters=batch_sched_delay=0,sched_min_interval=0
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
MpiDefault=none
ReturnToService=2
MinJobAge=5
KillWait=5
Waittime=0
NodeName=localhost NodeAddr=127.0.0.1 CPUs=$(nproc) RealMemory=$MEM State=UNKNOWN
PartitionName=debug Nodes=localhost Default=YES MaxTime=INFINITE State=UP
CONF
slurmctld -i
slurmd -N localhost
for _ in $(seq 60); do
    state=$(timeout 3 sinfo -h -n localhost -o %T 2>/dev/null || true)
    [ "$state" = "idle" ] && break
    sleep 0.5
done
[ "$state" = "idle" ] || fail "node not idle (state: ${state:-none})"

# A sweep of 12 short rides.
cat > "$W/sweep.toml" <<TOML
[sweep]
classes = ["A", "C"]
speeds_kmh = [50, 90, 130]
durations_s = [30]
seeds = [1, 2]
[solver]
settle_s = 5
[output]
checkpoint_s = 10
TOML
DATA=$W/data
# Shard 2 cannot write its scenarios part: a directory sits where the file goes.
mkdir -p "$DATA/scenarios/part-00002-of-00004.parquet"
set +e
"$RIDESWEEP" slurm "$W/sweep.toml" --out "$DATA" --shards 4 --backend cpu --submit > "$W/first.out" 2> "$W/first.err"
code=$?
set -e
[ "$code" = 2 ] || fail "the first submission should end in an incomplete dataset (exit $code): $(cat "$W/first.err")"
grep -q "2/4" "$W/first.err" || fail "analyze did not name shard 2/4: $(cat "$W/first.err")"
for s in 0 1 3; do
    [ -f "$DATA/_shards/part-0000$s-of-00004.json" ] || fail "shard $s/4 did not finish"
done
rmdir "$DATA/scenarios/part-00002-of-00004.parquet"
set +e
sbatch --wait --array=2 "$DATA/slurm/sweep.sbatch" > "$W/rerun.out"
code=$?
set -e
[ "$code" = 0 ] || fail "re-running shard 2 alone failed (exit $code): $(cat "$DATA"/slurm/logs/*_2.out)"
"$RIDESWEEP" analyze "$DATA" > "$W/analyze.out" || fail "analyze after the re-run"
"$RIDESWEEP" run "$W/sweep.toml" --out "$W/single" --backend cpu --quiet
"$PYTHON" "$REPO/tests/same_dataset.py" "$DATA" "$W/single" || fail "the Slurm dataset differs from the single-machine run"
echo "slurm test passed: 4 shards, shard 2/4 failed and was named, re-run alone, dataset equals the single run"
