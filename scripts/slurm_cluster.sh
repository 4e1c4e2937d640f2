#!/usr/bin/env bash
# A real SLURM cluster on this machine, for the tests and for trying the SLURM profile
# (docs/cluster.md): munge, MariaDB + slurmdbd (accounting: sacct), slurmctld and one
# slurmd with this machine's CPUs and memory in one partition. The daemons are started
# directly (no systemd), as root; the configuration comes from scripts/slurm/*.in, filled
# in for this host, and every file (configuration, databases, logs, spool) lives under
# the state directory.
#
#   sudo ./scripts/slurm_cluster.sh start     # installs the Debian packages if missing
#   sinfo; sbatch ...; squeue; sacct
#   sudo ./scripts/slurm_cluster.sh status
#   sudo ./scripts/slurm_cluster.sh stop      # cancels the jobs, stops all, removes the state
#
# The configuration is linked from /etc/slurm/slurm.conf, the path every SLURM command
# reads (a job's own srun too: snakemake-executor-plugin-slurm-jobstep clears the SLURM_*
# variables, SLURM_CONF among them, before it starts the job's step); `start` refuses when
# another slurm.conf is there, `stop` removes the link.
# SPINODAL_SLURM_DIR sets the state directory (default /tmp/spinodal-slurm). Where the
# cluster cannot run here (not root, no apt-get, the packages not installable) the script
# says why and exits with status 77, so that a test can tell "cannot run here" from a
# failure.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
TEMPLATES="$ROOT/scripts/slurm"
STATE="${SPINODAL_SLURM_DIR:-/tmp/spinodal-slurm}"
export SLURM_CONF="$STATE/etc/slurm.conf"
SYSTEM_CONF=/etc/slurm/slurm.conf
PARTITION=debug
ACCOUNT=spinodal
CTLD_PORT=6817
SLURMD_PORT=6818
DBD_PORT=6819
DB_PORT=13306
PMIX_PORTS=12000-12999
CANNOT_RUN=77
# Debian 12 package names: slurm-wlm brings slurmctld, slurmd, the clients and the
# plugins; Slurm's PMIx plugin (srun --mpi=pmix) loads libpmix.so, which only
# libpmix-dev provides (libpmix2 has libpmix.so.2 alone).
PACKAGES=(slurm-wlm slurmdbd munge mariadb-server libpmix-dev)
PROGRAMS=(munged slurmctld slurmd slurmdbd sbatch sacct sacctmgr mariadbd mariadb-install-db)
LIBRARIES=(/usr/lib/x86_64-linux-gnu/pmix2/lib/libpmix.so)

say() { printf 'slurm_cluster: %s\n' "$*" >&2; }
refuse() {
  say "cannot run here: $*"
  exit "$CANNOT_RUN"
}
die() {
  say "$*"
  exit 1
}

missing_programs() {
  local p
  for p in "${PROGRAMS[@]}"; do
    command -v "$p" >/dev/null 2>&1 || PATH="$PATH:/usr/sbin:/sbin" command -v "$p" >/dev/null 2>&1 || echo "$p"
  done
  for p in "${LIBRARIES[@]}"; do [[ -e "$p" ]] || echo "$p"; done
}

install_packages() {
  local missing
  missing="$(missing_programs)"
  [[ -z "$missing" ]] && return 0
  command -v apt-get >/dev/null 2>&1 || refuse "no apt-get to install ${PACKAGES[*]} (missing: ${missing//$'\n'/ })"
  say "installing ${PACKAGES[*]} (missing: ${missing//$'\n'/ })"
  # Package scripts must not start the services themselves: this script starts its own.
  local policy=/usr/sbin/policy-rc.d made_policy=""
  if [[ ! -e "$policy" ]]; then
    printf '#!/bin/sh\nexit 101\n' >"$policy" && chmod +x "$policy" && made_policy=1
  fi
  local log="$STATE.apt.log" ok=""
  export DEBIAN_FRONTEND=noninteractive
  if apt-get install -y --no-install-recommends "${PACKAGES[@]}" >"$log" 2>&1; then
    ok=1
  elif apt-get update >>"$log" 2>&1 && apt-get install -y --no-install-recommends "${PACKAGES[@]}" >>"$log" 2>&1; then
    ok=1
  fi
  [[ -n "$made_policy" ]] && rm -f "$policy"
  [[ -n "$ok" ]] || refuse "apt-get could not install ${PACKAGES[*]} (see $log): $(tail -n 3 "$log" | tr '\n' ' ')"
  rm -f "$log"
  missing="$(missing_programs)"
  [[ -z "$missing" ]] || refuse "still missing after the install: ${missing//$'\n'/ }"
}

# Each daemon writes its pid file where its user may write.
pid_file() {
  case "$1" in
  munged) echo "$STATE/munge/munged.pid" ;;
  mariadbd) echo "$STATE/mysql/mariadbd.pid" ;;
  *) echo "$STATE/run/$1.pid" ;;
  esac
}
pid_of() { [[ -s "$(pid_file "$1")" ]] && cat "$(pid_file "$1")"; }
alive() {
  local pid
  pid="$(pid_of "$1" 2>/dev/null)" || return 1
  [[ -n "$pid" ]] && kill -0 "$pid" 2>/dev/null
}

# wait_for SECONDS DESCRIPTION COMMAND...: until COMMAND succeeds, or fail naming the log.
wait_for() {
  local seconds="$1" what="$2" end
  shift 2
  end=$((SECONDS + seconds))
  while ((SECONDS < end)); do
    "$@" >/dev/null 2>&1 && return 0
    sleep 0.25
  done
  die "$what did not come up within ${seconds} s (logs in $STATE.logs)"
}

fill() { # fill TEMPLATE OUT: the @NAME@ fields of a template
  sed -e "s|@STATE@|$STATE|g" -e "s|@HOST@|$HOST|g" -e "s|@NODE@|$NODE|g" \
    -e "s|@PARTITION@|$PARTITION|g" -e "s|@CTLD_PORT@|$CTLD_PORT|g" \
    -e "s|@SLURMD_PORT@|$SLURMD_PORT|g" -e "s|@DBD_PORT@|$DBD_PORT|g" \
    -e "s|@DB_PORT@|$DB_PORT|g" -e "s|@DB_PASS@|$DB_PASS|g" -e "s|@PMIX_PORTS@|$PMIX_PORTS|g" \
    "$1" >"$2"
  if grep -q '@[A-Z_]*@' "$2"; then die "unfilled field in $2: $(grep -o '@[A-Z_]*@' "$2" | head -1)"; fi
}

start_munge() {
  install -d -m 0755 -o munge -g munge "$STATE/munge"
  dd if=/dev/urandom of="$STATE/munge/munge.key" bs=1024 count=1 status=none
  chown munge:munge "$STATE/munge/munge.key"
  chmod 0400 "$STATE/munge/munge.key"
  # munged refuses a socket directory others can write to: its own, under the state dir.
  runuser -u munge -- munged --key-file="$STATE/munge/munge.key" \
    --socket="$STATE/munge/munge.socket" --pid-file="$STATE/munge/munged.pid" \
    --log-file="$STATE/log/munged.log" --seed-file="$STATE/munge/munged.seed"
  wait_for 10 munged test -S "$STATE/munge/munge.socket"
}

start_database() {
  install -d -m 0700 -o mysql -g mysql "$STATE/mysql"
  mariadb-install-db --no-defaults --datadir="$STATE/mysql" --user=mysql \
    --auth-root-authentication-method=socket --skip-test-db >"$STATE/log/mariadb-install.log" 2>&1 ||
    die "mariadb-install-db failed (see $STATE/log/mariadb-install.log)"
  (mariadbd --no-defaults --user=mysql --datadir="$STATE/mysql" --socket="$STATE/mysql/mysqld.sock" \
    --bind-address=127.0.0.1 --port="$DB_PORT" --pid-file="$(pid_file mariadbd)" \
    --log-error="$STATE/log/mariadbd.log" --innodb-buffer-pool-size=64M --innodb-lock-wait-timeout=900 </dev/null >/dev/null 2>&1 &)
  wait_for 60 mariadbd mariadb --no-defaults -S "$STATE/mysql/mysqld.sock" -u root -e "SELECT 1"
  mariadb --no-defaults -S "$STATE/mysql/mysqld.sock" -u root <<SQL
CREATE USER 'slurm'@'127.0.0.1' IDENTIFIED BY '$DB_PASS';
CREATE USER 'slurm'@'localhost' IDENTIFIED BY '$DB_PASS';
GRANT ALL ON slurm_acct_db.* TO 'slurm'@'127.0.0.1';
GRANT ALL ON slurm_acct_db.* TO 'slurm'@'localhost';
SQL
}

# The cluster, the account and the users who submit (root and the user behind sudo), so
# that sacct shows every job under the account and the executor plugin finds it.
register_accounts() {
  sacctmgr -i add cluster spinodal >/dev/null
  sacctmgr -i add account "$ACCOUNT" Description="local test cluster" Organization=spinodal >/dev/null
  local user
  for user in root ${SUDO_USER:-}; do
    sacctmgr -i add user "$user" DefaultAccount="$ACCOUNT" >/dev/null
  done
}

# /etc/slurm/slurm.conf must be free, or a link of this script's: to this state directory,
# or to one whose cluster is gone. One cluster at a time (the ports are fixed).
check_system_conf() {
  [[ -e "$SYSTEM_CONF" || -L "$SYSTEM_CONF" ]] || return 0
  [[ -L "$SYSTEM_CONF" ]] || refuse "$SYSTEM_CONF exists: this machine has a SLURM of its own"
  local target other pid
  target="$(readlink "$SYSTEM_CONF")"
  [[ "$target" == "$SLURM_CONF" ]] && return 0
  [[ "$target" == */etc/slurm.conf ]] || refuse "$SYSTEM_CONF links to $target: this machine has a SLURM of its own"
  other="${target%/etc/slurm.conf}"
  pid="$(cat "$other/run/slurmctld.pid" 2>/dev/null || true)"
  if [[ -n "$pid" ]] && kill -0 "$pid" 2>/dev/null; then
    die "another cluster runs from $other: stop it first (SPINODAL_SLURM_DIR=$other $0 stop)"
  fi
  rm -f "$SYSTEM_CONF"
}

stop_after_failed_start() {
  local rc=$?
  ((rc == 0)) && return 0
  say "start failed: stopping what was started"
  stop
}

start() {
  [[ "$(id -u)" == 0 ]] || refuse "must be root (the daemons run as root and install packages)"
  if alive slurmctld || alive slurmd; then
    say "already running ($STATE)"
    status
    return 0
  fi
  check_system_conf
  install_packages
  PATH="$PATH:/usr/sbin:/sbin"
  # Leftovers of a start that failed half-way, or of a cluster not stopped by `stop`.
  [[ -d "$STATE" ]] && stop
  # A start that fails half-way stops what it started.
  trap stop_after_failed_start EXIT
  install -d -m 0755 "$STATE" "$STATE/etc" "$STATE/run" "$STATE/log" "$STATE/ctld" "$STATE/spool"
  chmod 1777 "$STATE/log" # munged and mariadbd (their own users) write here too
  HOST="$(hostname -s)"
  getent hosts "$HOST" >/dev/null || die "the host name $HOST does not resolve (add it to /etc/hosts)"
  # This node as slurmd sees it (CPUs, sockets, cores, memory); RealMemory above the
  # detected one would drain the node.
  NODE="$(slurmd -C | head -n 1)"
  [[ "$NODE" == NodeName=* ]] || die "slurmd -C did not describe this node: $NODE"
  DB_PASS="$(od -An -tx1 -N16 /dev/urandom | tr -d ' \n')"
  fill "$TEMPLATES/slurm.conf.in" "$STATE/etc/slurm.conf"
  (umask 077 && fill "$TEMPLATES/slurmdbd.conf.in" "$STATE/etc/slurmdbd.conf")
  chmod 0600 "$STATE/etc/slurmdbd.conf"
  : >"$STATE/etc/plugstack.conf" # no SPANK plugins
  mkdir -p "$(dirname "$SYSTEM_CONF")"
  ln -sfn "$SLURM_CONF" "$SYSTEM_CONF"

  start_munge
  start_database
  slurmdbd
  wait_for 30 slurmdbd sacctmgr -n list cluster
  register_accounts
  slurmctld
  wait_for 30 slurmctld scontrol ping
  slurmd
  wait_for 60 "the node $HOST" bash -c "sinfo -h -n '$HOST' -o %T | grep -qx idle"
  trap - EXIT
  say "up: $(sinfo -h -o '%P %D %c CPUs %m MB %T')"
}

status() {
  local d up=0
  for d in munged mariadbd slurmdbd slurmctld slurmd; do
    if alive "$d"; then
      echo "$d: running (pid $(pid_of "$d"))"
    else
      echo "$d: not running"
      up=1
    fi
  done
  if [[ "$up" == 0 ]]; then
    echo "configuration: $SYSTEM_CONF -> $SLURM_CONF"
    sinfo
    squeue
  fi
  return "$up"
}

stop_daemon() { # stop_daemon NAME: SIGTERM, then SIGKILL after 20 s
  local pid i
  pid="$(pid_of "$1" 2>/dev/null)" || return 0
  [[ -n "$pid" ]] || return 0
  kill "$pid" 2>/dev/null || return 0
  for ((i = 0; i < 80; i++)); do
    kill -0 "$pid" 2>/dev/null || return 0
    sleep 0.25
  done
  say "$1 (pid $pid) did not stop on SIGTERM: killed"
  kill -9 "$pid" 2>/dev/null || true
}

stop() {
  [[ "$(id -u)" == 0 ]] || refuse "must be root"
  [[ -d "$STATE" ]] || {
    say "not running ($STATE does not exist)"
    return 0
  }
  PATH="$PATH:/usr/sbin:/sbin"
  # The jobs first, while slurmctld and slurmd are there to end their processes.
  if alive slurmctld && alive slurmd; then
    local jobs
    mapfile -t jobs < <(squeue -h -o %i 2>/dev/null)
    ((${#jobs[@]} == 0)) || scancel --full "${jobs[@]}" 2>/dev/null || true
    local i
    for ((i = 0; i < 120; i++)); do
      [[ -z "$(squeue -h -o %i 2>/dev/null)" ]] && break
      sleep 0.25
    done
  fi
  # What the cluster ran, kept with the logs.
  if alive slurmdbd; then
    sacct -a -S 2000-01-01 -o JobID,State,Comment%60,Account,Partition,AllocCPUS,NTasks,ReqMem,Timelimit,Elapsed,ExitCode \
      >"$STATE/log/sacct.txt" 2>&1 || true
  fi
  local d
  for d in slurmd slurmctld slurmdbd mariadbd munged; do stop_daemon "$d"; done
  # The logs outlive the cluster (a failed start or test names its cause there).
  [[ "$(readlink "$SYSTEM_CONF" 2>/dev/null)" == "$SLURM_CONF" ]] && rm -f "$SYSTEM_CONF"
  rm -rf "$STATE.logs"
  mv "$STATE/log" "$STATE.logs" 2>/dev/null || true
  rm -rf "$STATE"
  say "stopped (logs kept in $STATE.logs)"
}

case "${1:-}" in
start) start ;;
stop) stop ;;
status) status ;;
*)
  echo "usage: $0 start|stop|status" >&2
  exit 2
  ;;
esac
