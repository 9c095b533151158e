#!/usr/bin/env bash
# Smoke test of tests/slurm/cluster.sh: starts a single-node Slurm cluster in a scratch
# directory of its own (made under $1, else $TMPDIR, else /tmp), runs a 6-task job array
# through sbatch (one file per task: its index) and a job depending on it (afterany:
# it must start after the array, and see all 6 files), checks the files and what
# `scontrol -o show job` says of every task (COMPLETED, ExitCode 0:0), then stops the
# cluster and removes the scratch directory, also when a check fails or on a signal.
#
# Exit status: 0 pass, 1 fail, 77 skipped (cluster.sh start cannot run here).
set -euo pipefail

here=$(cd "$(dirname "$0")" && pwd)
readonly job_timeout=120   # [s] for the array, and again for the dependent job

parent=${1:-${TMPDIR:-/tmp}}
W=$(mktemp -d "$parent/slurm-smoke.XXXXXX")
W=$(cd "$W" && pwd -P)

ms() { echo $(($(date +%s%N) / 1000000)); }
say() { echo "smoke: $*"; }
fail() { say "FAIL: $*" >&2; exit 1; }

cleanup() {
  local rc=$? t f
  trap - EXIT INT TERM HUP
  case $rc in 0|77) ;; *) rc=1 ;; esac
  if [ "$rc" -eq 1 ]; then
    for f in "$W"/log/* "$W"/job/slurm-*.out; do
      [ -s "$f" ] && { echo "---- ${f#"$W"/} (last 15 lines)"; tail -n 15 "$f"; } >&2
    done
  fi
  t=$(ms)
  "$here/cluster.sh" stop "$W" || { say "FAIL: cluster.sh stop" >&2; rc=1; }
  [ "$rc" -eq 77 ] || say "stop: $(($(ms) - t)) ms"
  rm -rf -- "$W"
  [ "$rc" -ne 0 ] || say "PASS"
  exit "$rc"
}
trap cleanup EXIT
trap 'say "interrupted" >&2; exit 1' INT TERM HUP

t=$(ms)
rc=0
"$here/cluster.sh" start "$W" >/dev/null || rc=$?
case $rc in
  0) ;;
  77) say "skipped: the cluster cannot run here"; exit 77 ;;
  *) fail "cluster.sh start $W: exit $rc" ;;
esac
t_start=$(($(ms) - t))
# shellcheck source=/dev/null
source "$W/env"   # SLURM_CONF
mkdir "$W/job"

# Waits (bounded) until squeue no longer lists job $1; $2 names it; with $3, records in
# the variable held_seen whether job $3 was seen pending for its dependency meanwhile.
wait_job() {
  local deadline=$((SECONDS + job_timeout)) q
  while :; do
    if q=$(timeout 5 squeue -h -j "$1" 2>/dev/null) && [ -z "$q" ]; then return 0; fi
    if [ -n "${3:-}" ] && [ "$(timeout 5 squeue -h -j "$3" -o %T:%r 2>/dev/null)" = PENDING:Dependency ]; then
      held_seen=yes
    fi
    [ $SECONDS -lt "$deadline" ] || fail "$2 (job $1) not done within ${job_timeout} s: $q"
    sleep 0.2
  done
}

# Field $2 (e.g. JobState) of a `scontrol -o show job` line $1.
field() { local v=" $1"; v=${v#* "$2"=}; echo "${v%% *}"; }

t=$(ms)
# shellcheck disable=SC2016  # $SLURM_ARRAY_TASK_ID is the job's
array=$(sbatch --parsable --array=0-5 --job-name=smoke-array --chdir="$W/job" \
  --output="$W/job/slurm-%A_%a.out" --wrap 'echo $SLURM_ARRAY_TASK_ID > out.$SLURM_ARRAY_TASK_ID')
array=${array%%;*}
dep=$(sbatch --parsable --dependency=afterany:"$array" --job-name=smoke-dep --chdir="$W/job" \
  --output="$W/job/slurm-%j.out" --wrap 'ls out.* | wc -l > dep.seen')
dep=${dep%%;*}
[[ $array =~ ^[0-9]+$ && $dep =~ ^[0-9]+$ ]] || fail "sbatch gave job ids '$array', '$dep'"
held_seen=no
wait_job "$array" "the array" "$dep"
t_array=$(($(ms) - t))
t=$(ms)
wait_job "$dep" "the dependent job"
t_dep=$(($(ms) - t))

for i in 0 1 2 3 4 5; do
  [ -f "$W/job/out.$i" ] || fail "task $i wrote no out.$i"
  [ "$(cat "$W/job/out.$i")" = "$i" ] || fail "out.$i holds '$(cat "$W/job/out.$i")', not $i"
done
n=$(find "$W/job" -name 'out.*' | wc -l)
[ "$n" -eq 6 ] || fail "$n out.* files, not 6"

info=$(timeout 5 scontrol -o show job "$array") || fail "scontrol show job $array"
tasks='' last_end=''
while IFS= read -r line; do
  [ -n "$line" ] || continue
  id=$(field "$line" ArrayTaskId)
  [ "$(field "$line" JobState)" = COMPLETED ] || fail "task $id: JobState=$(field "$line" JobState)"
  [ "$(field "$line" ExitCode)" = 0:0 ] || fail "task $id: ExitCode=$(field "$line" ExitCode)"
  tasks+=" $id"
  end=$(field "$line" EndTime)
  if [[ $end > $last_end ]]; then last_end=$end; fi
done <<< "$info"
[ "$(echo "$tasks" | tr ' ' '\n' | sed '/^$/d' | sort -n | tr '\n' ' ')" = "0 1 2 3 4 5 " ] ||
  fail "scontrol shows tasks$tasks, not 0-5"

line=$(timeout 5 scontrol -o show job "$dep") || fail "scontrol show job $dep"
[ "$(field "$line" JobState)" = COMPLETED ] || fail "dependent job: JobState=$(field "$line" JobState)"
[ "$(field "$line" ExitCode)" = 0:0 ] || fail "dependent job: ExitCode=$(field "$line" ExitCode)"
[[ ! $(field "$line" StartTime) < $last_end ]] ||
  fail "dependent job started at $(field "$line" StartTime), before the array's last end $last_end"
[ "$(tr -d ' ' < "$W/job/dep.seen")" = 6 ] ||
  fail "dependent job saw $(cat "$W/job/dep.seen") out.* files, not 6: it ran too early"
[ "$held_seen" = yes ] || fail "dependent job never seen pending for its Dependency"

say "start: $t_start ms, array of 6: $t_array ms, dependent job: $t_dep ms"
