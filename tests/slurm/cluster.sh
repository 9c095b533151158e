#!/usr/bin/env bash
# A single-node Slurm cluster of a test's own (Debian 12: Slurm 22.05, munge 0.5), as
# measured in ../shared/notes/slurm.md:
#
#   cluster.sh start DIR   munged, slurmctld, slurmd; returns once the node is idle and
#                          prints `export SLURM_CONF=DIR/slurm.conf` (also in DIR/env:
#                          `source DIR/env` before sbatch, squeue, scontrol, ...)
#   cluster.sh stop DIR    cancels every job, waits for the queue to drain, then stops
#                          slurmd, slurmctld, munged; a no-op on a stopped cluster, and
#                          cleans up a half-started one
#
# DIR is a scratch directory the caller owns. Everything the cluster writes is inside it:
# slurm.conf, env, state/, spool/, log/, run/ (Slurm's pid files), pid/ (the daemons'
# PIDs as recorded here) and munge/ (munged's key, socket, pid and seed files, owned by
# the munge user, mode 0711: munged refuses group- or world-writable directories and
# wants every directory above its socket executable by all, so start makes DIR a+x).
# /etc/munge, /run/munge, /var/lib/munge, /var/log/munge and /etc/slurm are not used.
# stop kills only what start recorded, after checking PID, start time and
# /proc/PID/comm, plus any slurmstepd (with its jobs) or slurmscriptd left behind by
# this cluster's daemons (found by a marker in their environment).
#
# Exit status: 0 done, 1 failed (with the tail of the logs), 77 cannot run here (not
# root, or munged/slurmctld/slurmd/sbatch/... missing: tools/setup.sh installs them).
set -euo pipefail

readonly start_timeout=30   # [s] munged, slurmctld and slurmd up and the node idle
readonly drain_timeout=30   # [s] stop: scancel'ed jobs gone from squeue
readonly term_timeout=5     # [s] stop: SIGTERM to gone, then SIGKILL
readonly node=ci-node

say() { echo "cluster.sh: $*" >&2; }
usage() { echo "usage: cluster.sh start|stop DIR" >&2; exit 2; }

[ $# -eq 2 ] || usage
cmd=$1
if [ "$cmd" = stop ] && [ ! -e "$2" ]; then exit 0; fi   # nothing there to stop
[ -d "$2" ] || { say "$2: not a directory"; exit 1; }
D=$(cd "$2" && pwd -P)
[ "$D" != / ] || { say "refusing DIR=/"; exit 1; }
export SLURM_CONF=$D/slurm.conf
marker="TAXIDYN_SLURM_CLUSTER=$D"   # in slurmctld's and slurmd's environment, so in slurmstepd's

# "STATE STARTTIME" of process $1, from /proc/$1/stat (comm may hold spaces: cut after ')').
proc_stat() {
  local s
  s=$(cat "/proc/$1/stat" 2>/dev/null) || return 1
  s=${s##*) }
  # shellcheck disable=SC2086
  set -- $s
  echo "$1 ${20}"
}

# Records daemon $1 started as PID $2 (PID and start time, against PID reuse).
record() {
  local st
  st=$(proc_stat "$2") || st="? ?"
  echo "$2 ${st#* }" > "$D/pid/$1.new"
  mv "$D/pid/$1.new" "$D/pid/$1"
}

# Succeeds if the process recorded as daemon $1 is alive (not a zombie): prints its PID.
alive() {
  local pid start st
  [ -f "$D/pid/$1" ] || return 1
  read -r pid start < "$D/pid/$1" || return 1
  [[ $pid =~ ^[0-9]+$ ]] || return 1
  st=$(proc_stat "$pid") || return 1
  [ "${st#* }" = "$start" ] || return 1        # PID reused by another process
  case ${st%% *} in Z|X|x) return 1 ;; esac    # dead, not yet reaped
  echo "$pid"
}

# Succeeds if $1 is alive and is the daemon itself (comm $1: not still exec'ing).
ours() {
  local pid
  for _ in 1 2 3 4 5 6 7 8 9 10; do
    pid=$(alive "$1") || return 1
    if [ "$(cat "/proc/$pid/comm" 2>/dev/null)" = "$1" ]; then echo "$pid"; return 0; fi
    sleep 0.1
  done
  say "PID $pid recorded as $1 is $(cat "/proc/$pid/comm" 2>/dev/null || echo gone): left alone"
  return 1
}

# Prints those of the processes $1 (PID:START ...) still alive (not zombies).
still_alive() {
  local p st
  for p in $1; do
    st=$(proc_stat "${p%:*}") || continue
    [ "${st#* }" = "${p#*:}" ] || continue
    case ${st%% *} in Z|X|x) continue ;; esac
    echo "$p"
  done
}

# Waits up to $2 s until the processes $1 (PID:START ...) are gone; fails if not.
wait_gone() {
  local deadline=$((SECONDS + $2))
  while [ -n "$(still_alive "$1")" ]; do
    [ $SECONDS -lt "$deadline" ] || return 1
    sleep 0.1
  done
}

# SIGTERM to the processes $1 (PID:START ...), SIGKILL to those left after term_timeout.
terminate() {
  local p left
  [ -n "$1" ] || return 0
  for p in $(still_alive "$1"); do kill -TERM "${p%:*}" 2>/dev/null || true; done
  wait_gone "$1" "$term_timeout" && return 0
  left=$(still_alive "$1")
  for p in $left; do
    say "PID ${p%:*} ($(cat "/proc/${p%:*}/comm" 2>/dev/null)) ignored SIGTERM for ${term_timeout} s: SIGKILL"
    kill -KILL "${p%:*}" 2>/dev/null || true
  done
  wait_gone "$left" "$term_timeout" || say "still there after SIGKILL: $(still_alive "$left")"
}

stop_daemon() {
  local pid st
  if pid=$(ours "$1"); then
    st=$(proc_stat "$pid") || st="? ?"
    terminate "$pid:${st#* }"
  fi
  # Forgotten once gone, or when the PID is not (any more) the daemon's.
  if pid=$(alive "$1") && [ "$(cat "/proc/$pid/comm" 2>/dev/null)" = "$1" ]; then
    say "$1 (PID $pid) still running"
  else
    rm -f "$D/pid/$1"
  fi
}

# slurmstepd (of jobs that could not be cancelled, e.g. slurmctld died) and slurmscriptd
# processes of this cluster still alive once slurmd and slurmctld are gone: they and all
# their descendants. Found by the marker in their environment, inherited from our daemons.
stray_steps() {
  local d p pid st c all=() n
  for d in /proc/[0-9]*; do
    pid=${d#/proc/}
    read -r c 2>/dev/null < "$d/comm" || continue
    [ "$c" = slurmstepd ] || [ "$c" = slurmscriptd ] || continue
    tr '\0' '\n' 2>/dev/null < "$d/environ" | grep -qxF -- "$marker" || continue
    all+=("$pid")
  done
  [ ${#all[@]} -gt 0 ] || return 0
  # Their descendants, by PPid, until no new one turns up.
  n=0
  while [ ${#all[@]} -ne "$n" ]; do
    n=${#all[@]}
    for d in /proc/[0-9]*; do
      pid=${d#/proc/}
      [[ " ${all[*]} " == *" $pid "* ]] && continue
      read -r st 2>/dev/null < "$d/stat" || continue
      p=${st##*) }; p=${p#* }; p=${p%% *}
      [[ " ${all[*]} " == *" $p "* ]] && all+=("$pid")
    done
  done
  for p in "${all[@]}"; do
    st=$(proc_stat "$p") || continue
    echo "$p:${st#* }"
  done
}

logs_tail() {
  local f
  for f in "$D"/log/*; do
    [ -s "$f" ] || continue
    echo "---- ${f#"$D"/} (last 15 lines)" >&2
    tail -n 15 "$f" >&2
  done
}

do_stop() {
  local ids deadline q stray p
  [ -d "$D/pid" ] || return 0
  if p=$(alive slurmctld) && [ "$(cat "/proc/$p/comm" 2>/dev/null)" = slurmctld ] && [ -f "$SLURM_CONF" ]; then
    if ids=$(timeout 5 squeue -h -o %F 2>/dev/null | sort -u) && [ -n "$ids" ]; then
      # shellcheck disable=SC2086
      timeout 10 scancel $ids 2>/dev/null || say "scancel failed"
    fi
    deadline=$((SECONDS + drain_timeout))
    while :; do
      if q=$(timeout 5 squeue -h 2>/dev/null) && [ -z "$q" ]; then break; fi
      if [ $SECONDS -ge "$deadline" ] || ! alive slurmctld >/dev/null; then
        say "gave up waiting for the queue to drain:"; echo "$q" >&2; break
      fi
      sleep 0.2
    done
  fi
  stop_daemon slurmd
  stop_daemon slurmctld
  stray=$(stray_steps)
  if [ -n "$stray" ]; then
    say "left by this cluster's daemons (slurmstepd with its jobs, slurmscriptd): ${stray//$'\n'/ }"
    terminate "${stray//$'\n'/ }"
  fi
  stop_daemon munged
  rmdir "$D/pid" 2>/dev/null || say "not all daemons stopped: $(ls "$D/pid")"
}

# Free TCP port pair P, P+1 (no socket on either, /proc/net/tcp{,6}) below the ephemeral
# range, chosen at random so that two clusters started at once rarely race for one.
free_ports() {
  local low p
  read -r low _ < /proc/sys/net/ipv4/ip_local_port_range || low=32768
  [ "$low" -gt 12000 ] || low=32768
  for _ in $(seq 100); do
    p=$((10000 + RANDOM % (low - 10002)))
    if ! grep -qiE "^ *[0-9]+: [0-9a-f]+:($(printf %04X $p)|$(printf %04X $((p + 1)))) " \
         /proc/net/tcp /proc/net/tcp6 2>/dev/null; then
      echo "$p $((p + 1))"; return 0
    fi
  done
  return 1
}

fail() {
  say "start failed: $*"
  logs_tail
  do_stop || true
  exit 1
}

# Polls until command "$@" succeeds, the deadline passes (fail) or a daemon dies (fail).
poll() {
  local what=$1 d; shift
  until "$@"; do
    for d in "${daemons[@]}"; do
      alive "$d" >/dev/null || fail "$d exited while waiting for $what"
    done
    [ $SECONDS -lt "$deadline" ] || fail "no $what within ${start_timeout} s"
    sleep 0.1
  done
}

munge_ok() { timeout 2 munge -S "$D/munge/munge.socket" -n >/dev/null 2>&1; }
ctld_ok() { timeout 5 scontrol ping 2>/dev/null | grep -q "is UP"; }
node_idle() {
  local s
  s=$(timeout 5 sinfo -h -n "$node" -o %T 2>/dev/null) || return 1
  case $s in
    idle) return 0 ;;
    drain*|down*|fail*) fail "node $node is $s: $(timeout 5 sinfo -h -R 2>/dev/null)" ;;
  esac
  return 1
}

do_start() {
  local b d missing=() ports cport dport p mem cpus
  [ "$(id -u)" -eq 0 ] || { say "skipped: needs root (munged runs as the munge user, slurmd as root)"; exit 77; }
  for b in munged munge slurmctld slurmd sbatch squeue sinfo scontrol scancel setpriv setsid timeout; do
    command -v "$b" >/dev/null 2>&1 || PATH=$PATH:/usr/sbin command -v "$b" >/dev/null 2>&1 || missing+=("$b")
  done
  [ ${#missing[@]} -eq 0 ] || { say "skipped: missing ${missing[*]} (tools/setup.sh installs munge slurmctld slurmd slurm-client)"; exit 77; }
  id munge >/dev/null 2>&1 || { say "skipped: no user munge (package munge)"; exit 77; }
  PATH=$PATH:/usr/sbin

  for d in munged slurmctld slurmd; do
    if p=$(alive "$d"); then say "a cluster is already running in $D ($d PID $p): stop it first"; exit 1; fi
  done
  # munged checks every directory above its socket: executable by all.
  p=$D
  while [ "$p" != / ]; do
    p=$(dirname "$p")
    (( (8#$(stat -c %a "$p") & 8#111) == 8#111 )) ||
      { say "$p (above $D) is not executable by all, which munged requires: choose another DIR"; exit 1; }
  done
  chmod a+x "$D"

  rm -rf "$D/state" "$D/spool" "$D/log" "$D/run" "$D/pid" "$D/munge" "$D/slurm.conf" "$D/env"
  mkdir -m 0755 "$D/state" "$D/spool" "$D/log" "$D/run" "$D/pid"
  install -d -o munge -g munge -m 0711 "$D/munge"
  # The key: 1024 random bytes (not mungekey: its default path is /etc/munge/munge.key).
  dd if=/dev/urandom of="$D/munge/munge.key" bs=1024 count=1 status=none
  chown munge:munge "$D/munge/munge.key"
  chmod 0600 "$D/munge/munge.key"

  ports=$(free_ports) || { say "no free TCP port pair found"; exit 1; }
  read -r cport dport <<< "$ports"
  cpus=$(nproc)
  mem=$(awk '/^MemTotal:/ { m = int($2 / 1024) - 1024; print (m > 100 ? m : 100) }' /proc/meminfo)
  cat > "$D/slurm.conf" <<EOF
# Written by tests/slurm/cluster.sh: a single-node cluster inside $D.
ClusterName=ci
SlurmctldHost=$(hostname -s)(127.0.0.1)
SlurmctldPort=$cport
SlurmdPort=$dport
SlurmUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$D/munge/munge.socket
MpiDefault=none
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
SchedulerParameters=batch_sched_delay=0,sched_interval=1,sched_min_interval=0
ReturnToService=2
KillWait=2
MailProg=/bin/true
StateSaveLocation=$D/state
SlurmdSpoolDir=$D/spool
SlurmctldPidFile=$D/run/slurmctld.pid
SlurmdPidFile=$D/run/slurmd.pid
SlurmctldLogFile=$D/log/slurmctld.log
SlurmdLogFile=$D/log/slurmd.log
NodeName=$node NodeAddr=127.0.0.1 CPUs=$cpus RealMemory=$mem State=UNKNOWN
PartitionName=debug Nodes=ALL Default=YES MaxTime=INFINITE State=UP
EOF
  printf 'export SLURM_CONF=%q\n' "$SLURM_CONF" > "$D/env"

  trap 'fail "interrupted"' INT TERM HUP
  deadline=$((SECONDS + start_timeout))
  daemons=(munged)
  # setsid: a session of their own (no terminal's SIGINT); it and setpriv exec, so $! is
  # the daemon. Output to files: never the caller's stdout (ctest would wait for it).
  setsid setpriv --reuid=munge --regid=munge --init-groups \
    munged -F --socket="$D/munge/munge.socket" --key-file="$D/munge/munge.key" \
    --pid-file="$D/munge/munged.pid" --seed-file="$D/munge/munged.seed" \
    --log-file="$D/munge/munged.log" </dev/null >>"$D/log/munged.log" 2>&1 &
  record munged $!
  poll "munge credential" munge_ok

  daemons+=(slurmctld)
  env "$marker" setsid slurmctld -D -i -f "$SLURM_CONF" </dev/null >>"$D/log/slurmctld.out" 2>&1 &
  record slurmctld $!
  poll "answer from slurmctld" ctld_ok

  daemons+=(slurmd)
  env "$marker" setsid slurmd -D -N "$node" -f "$SLURM_CONF" </dev/null >>"$D/log/slurmd.out" 2>&1 &
  record slurmd $!
  poll "idle node" node_idle

  for d in "${daemons[@]}"; do ours "$d" >/dev/null || fail "$d is not running as recorded"; done
  trap - INT TERM HUP
  say "up in $D (slurmctld port $cport, slurmd port $dport)"
  cat "$D/env"
}

case $cmd in
  start) do_start ;;
  stop) do_stop ;;
  *) usage ;;
esac
