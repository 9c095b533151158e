#!/usr/bin/env bash
# taxidyn sweep on a real Slurm cluster: starts a single-node cluster of its own
# (tests/slurm/cluster.sh) in a scratch directory (made under $2, else $TMPDIR, else
# /tmp), runs a 20-case sweep (5 speeds × 4 weights of the reference vehicle, 2 s runs)
# with the local backend and through the cluster (`--slurm --wait`: a 5-task job array
# and the dependent collect job), and checks that
#   - the tables (peaks.csv, peaks.json, envelope.csv) are byte-identical,
#   - every case's summary and history are byte-identical,
#   - the re-submitted complete sweep runs zero cases (no array submitted, no case file
#     rewritten: their modification times unchanged),
# then stops the cluster and removes the scratch directory, also when a check fails.
#
# Usage: sweep.sh TAXIDYN [PARENT]. Exit status: 0 pass, 1 fail, 77 skipped.
set -euo pipefail

here=$(cd "$(dirname "$0")" && pwd)
top=$(cd "$here/../.." && pwd)
taxidyn=${1:?usage: sweep.sh TAXIDYN [PARENT]}
parent=${2:-${TMPDIR:-/tmp}}
readonly limit=300   # [s] for the Slurm sweep

W=$(mktemp -d "$parent/slurm-sweep.XXXXXX")
W=$(cd "$W" && pwd -P)

ms() { echo $(($(date +%s%N) / 1000000)); }
say() { echo "slurm-sweep: $*"; }
fail() { say "FAIL: $*" >&2; exit 1; }

cleanup() {
  local rc=$? f
  trap - EXIT INT TERM HUP
  case $rc in 0|77) ;; *) rc=1 ;; esac
  if [ "$rc" -eq 1 ]; then
    for f in "$W"/log/* "$W"/slurm/out/slurm/*.out "$W"/*.err; do
      [ -s "$f" ] && { echo "---- ${f#"$W"/} (last 15 lines)"; tail -n 15 "$f"; } >&2
    done
  fi
  "$here/cluster.sh" stop "$W" || { say "FAIL: cluster.sh stop" >&2; rc=1; }
  rm -rf -- "$W"
  [ "$rc" -ne 0 ] || say "PASS"
  exit "$rc"
}
trap cleanup EXIT
trap 'say "interrupted" >&2; exit 1' INT TERM HUP

rc=0
"$here/cluster.sh" start "$W" >/dev/null || rc=$?
case $rc in
  0) ;;
  77) say "skipped: the cluster cannot run here"; exit 77 ;;
  *) fail "cluster.sh start $W: exit $rc" ;;
esac
# shellcheck source=/dev/null
source "$W/env"   # SLURM_CONF

# The same sweep twice, into two directories.
for backend in local slurm; do
  mkdir -p "$W/$backend"
  cat > "$W/$backend/sweep.toml" <<EOF
base = "$top/configs/reference-beam-am2.toml"
output = "out"
set = { "motion.duration" = 2.0 }

[[axis]]
key = "motion.speed"
range = { from = 500.0, to = 1300.0, count = 5 }

[[axis]]
name = "weight"
scale = ["structure.weight", "gear.main.unsprung_weight"]
values = [0.85, 0.95, 1.05, 1.15]
EOF
done

t=$(ms)
"$taxidyn" sweep -q --jobs 2 "$W/local/sweep.toml" 2> "$W/local.err" || fail "local sweep: exit $?"
t_local=$(($(ms) - t))

t=$(ms)
timeout "$limit" "$taxidyn" sweep --slurm --wait --tasks 5 "$W/slurm/sweep.toml" 2> "$W/slurm.err" ||
  fail "Slurm sweep: exit $?"
t_slurm=$(($(ms) - t))

n=$(find "$W/slurm/out/cases" -name summary.json | wc -l)
[ "$n" -eq 20 ] || fail "$n case summaries from Slurm, not 20"
for f in peaks.csv peaks.json envelope.csv; do
  cmp -s "$W/local/out/$f" "$W/slurm/out/$f" || fail "$f differs between the local and the Slurm backend"
done
for d in "$W"/local/out/cases/case-*; do
  id=${d##*/}
  for f in summary.json history.csv; do
    cmp -s "$d/$f" "$W/slurm/out/cases/$id/$f" || fail "$id/$f differs between the backends"
  done
done
rows=$(($(wc -l < "$W/slurm/out/peaks.csv") - 1))
[ "$rows" -gt 0 ] || fail "peaks.csv has no rows"

# Re-submitted, complete: nothing to run, nothing rewritten.
stamps() { find "$W/slurm/out/cases" -type f -printf '%p %T@\n' | sort; }
before=$(stamps)
timeout "$limit" "$taxidyn" sweep --slurm --wait "$W/slurm/sweep.toml" 2> "$W/again.err" ||
  fail "re-submitted sweep: exit $?"
grep -q "20 cases, 0 to run: collect job" "$W/again.err" || fail "re-submitted sweep: $(cat "$W/again.err")"
[ "$(stamps)" = "$before" ] || fail "the re-submitted sweep rewrote case files"
cmp -s "$W/local/out/peaks.csv" "$W/slurm/out/peaks.csv" || fail "peaks.csv changed on re-submission"

say "20 cases: local (2 workers) $t_local ms, Slurm (5-task array + collect) $t_slurm ms; $rows rows of peaks"
