#!/usr/bin/env bash
# Start, stop and inspect a real single-node SLURM cluster on this machine (Debian 12, no
# systemd, root): munged, MariaDB, slurmdbd, slurmctld and slurmd on localhost. For tests and CI.
#
#   local-slurm.sh start    install (never remove) the Debian packages, write the configs, start
#                           the daemons that are not running, wait until the node is idle and
#                           sacct answers. Idempotent.
#   local-slurm.sh stop     stop exactly the daemons this script started, by their recorded PIDs.
#   local-slurm.sh status   show each recorded daemon and `sinfo`. Exit 0 if all recorded daemons
#                           run, 1 if one does not, 3 if none is recorded.
#
# Environment overrides (defaults in brackets):
#   LOCAL_SLURM_STATE_DIR  state, logs and pid files [/var/lib/local-slurm]
#   LOCAL_SLURM_CLUSTER    ClusterName [chuteflow]
#   LOCAL_SLURM_TIMEOUT    seconds to wait for each daemon / for readiness [60]
# See workflow/cluster/README.md for the traps this avoids.
set -euo pipefail

STATE_DIR="${LOCAL_SLURM_STATE_DIR:-/var/lib/local-slurm}"
CONF_DIR=/etc/slurm  # the default every SLURM command reads
CLUSTER="${LOCAL_SLURM_CLUSTER:-chuteflow}"
TIMEOUT="${LOCAL_SLURM_TIMEOUT:-60}"
PID_DIR="$STATE_DIR/pids"
LOG_DIR="$STATE_DIR/log"
DB_NAME=slurm_acct_db
DB_USER=slurm
MYSQL_SOCK=/run/mysqld/mysqld.sock
MUNGE_SOCK=/run/munge/munge.socket.2
PACKAGES=(munge mariadb-server slurmdbd slurmctld slurmd slurm-client)
# Stop order; start order is the reverse.
DAEMONS=(slurmd slurmctld slurmdbd mariadbd munged)
STARTED=0

say() { printf 'local-slurm: %s\n' "$*"; }
die() { printf 'local-slurm: ERROR: %s\n' "$*" >&2; exit 1; }

# die with the last lines of a log file.
die_log() {
    local msg="$1" log="$2"
    if [[ -r "$log" ]]; then
        printf 'local-slurm: ERROR: %s (log: %s)\n--- last lines of %s ---\n' "$msg" "$log" "$log" >&2
        tail -n 15 "$log" >&2 || true
        printf -- '---\n' >&2
    else
        printf 'local-slurm: ERROR: %s (no log at %s)\n' "$msg" "$log" >&2
    fi
    exit 1
}

# pid_alive PID NAME: PID exists, is not a zombie, and /proc/PID/comm is NAME.
pid_alive() {
    local pid="$1" name="$2" comm state
    [[ "$pid" =~ ^[0-9]+$ ]] || return 1
    comm="$(cat "/proc/$pid/comm" 2>/dev/null)" || return 1
    [[ "$comm" == "$name" ]] || return 1
    state="$(awk '/^State:/ {print $2}' "/proc/$pid/status" 2>/dev/null)" || return 1
    [[ "$state" != Z && "$state" != X ]]
}

# recorded_pid NAME: the PID this script recorded for NAME, or nothing.
recorded_pid() {
    local f="$PID_DIR/$1.pid"
    [[ -r "$f" ]] && tr -dc '0-9' <"$f"
    return 0
}

# ours_running NAME: this script started NAME and it still runs.
ours_running() {
    local pid
    pid="$(recorded_pid "$1")"
    [[ -n "$pid" ]] && pid_alive "$pid" "$1"
}

# foreign_pids NAME...: PIDs of running processes whose comm is one of NAME (detection only; we
# never signal these).
foreign_pids() {
    local p comm n
    for p in /proc/[0-9]*; do
        comm="$(cat "$p/comm" 2>/dev/null)" || continue
        for n in "$@"; do
            if [[ "$comm" == "$n" ]] && pid_alive "${p#/proc/}" "$n"; then
                printf '%s\n' "${p#/proc/}"
            fi
        done
    done
}

# wait_for SECONDS CMD...: retry CMD every 0.25 s until it succeeds or SECONDS pass.
wait_for() {
    local limit="$1"; shift
    local end=$((SECONDS + limit))
    until "$@" >/dev/null 2>&1; do
        ((SECONDS < end)) || return 1
        sleep 0.25
    done
}

# record_from_pidfile NAME PIDFILE LOG: wait for the daemon's own pid file, check the PID, record it.
record_from_pidfile() {
    local name="$1" pidfile="$2" log="$3" pid=""
    local end=$((SECONDS + TIMEOUT))
    while ((SECONDS < end)); do
        if [[ -r "$pidfile" ]]; then
            pid="$(tr -dc '0-9' <"$pidfile")"
            if [[ -n "$pid" ]] && pid_alive "$pid" "$name"; then
                printf '%s\n' "$pid" >"$PID_DIR/$name.pid"
                return 0
            fi
        fi
        sleep 0.2
    done
    die_log "$name did not start (no live pid in $pidfile after ${TIMEOUT}s)" "$log"
}

need_root() {
    [[ "$(id -u)" -eq 0 ]] || die "'$1' must run as root (try: sudo $0 $1)"
}

# ---------------------------------------------------------------------------------------------
install_packages() {
    local missing=() p
    for p in "${PACKAGES[@]}"; do
        dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q 'install ok installed' || missing+=("$p")
    done
    ((${#missing[@]})) || return 0
    mkdir -p "$LOG_DIR"
    local log="$LOG_DIR/apt.log"
    say "installing ${missing[*]} (apt log: $log)"
    # Install only; never purge/autoremove: libmunge2 and libpmix2 are shared with openmpi users.
    export DEBIAN_FRONTEND=noninteractive
    apt-get update >>"$log" 2>&1 || die_log "apt-get update failed" "$log"
    apt-get install -y --no-install-recommends "${missing[@]}" >>"$log" 2>&1 \
        || die_log "apt-get install ${missing[*]} failed" "$log"
}

prepare_dirs() {
    mkdir -p "$PID_DIR" "$LOG_DIR" "$STATE_DIR/ctld" "$STATE_DIR/slurmd" "$CONF_DIR"
    chmod 755 "$STATE_DIR"
    install -d -o munge -g munge -m 0755 /run/munge
    install -d -o mysql -g mysql -m 0755 /run/mysqld
    install -d -m 0755 /run/slurm
    # munged refuses a log dir it cannot write or that is group/world-writable.
    install -d -o munge -g munge -m 0700 /var/log/munge /var/lib/munge
}

# write_if_changed FILE MODE: write stdin to FILE (atomically) unless FILE already has that content.
write_if_changed() {
    local file="$1" mode="$2" tmp
    tmp="$(mktemp "$file.XXXXXX")"
    cat >"$tmp"
    chmod "$mode" "$tmp"
    if [[ -f "$file" ]] && cmp -s "$tmp" "$file"; then
        rm -f "$tmp"
        chmod "$mode" "$file"
        return 1
    fi
    mv -f "$tmp" "$file"
    return 0
}

write_configs() {
    local node cdef mem realmem line changed=0
    node="$(hostname -s)"
    # slurmd -C prints "NodeName=... CPUs=... RealMemory=N ..." then "UpTime=...".
    cdef="$(slurmd -C 2>/dev/null | head -n 1)" || true
    [[ "$cdef" == NodeName=* ]] || die "'slurmd -C' printed no node line: '$cdef'"
    mem="$(sed -n 's/.*RealMemory=\([0-9]*\).*/\1/p' <<<"$cdef")"
    [[ -n "$mem" ]] || die "no RealMemory in 'slurmd -C' output: '$cdef'"
    # 90 %: a configured value above what slurmd detects gets the node refused.
    realmem=$((mem * 9 / 10))
    line="$(sed -e "s/^NodeName=[^ ]*/NodeName=$node NodeAddr=127.0.0.1/" \
        -e "s/RealMemory=[0-9]*/RealMemory=$realmem/" <<<"$cdef")"

    if write_if_changed "$CONF_DIR/slurm.conf" 644 <<EOF; then changed=1; fi
# Written by workflow/cluster/local-slurm.sh; rewritten on every start.
ClusterName=$CLUSTER
SlurmctldHost=$node
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
MpiDefault=none
StateSaveLocation=$STATE_DIR/ctld
SlurmdSpoolDir=$STATE_DIR/slurmd
SlurmctldPidFile=/run/slurm/slurmctld.pid
SlurmdPidFile=/run/slurm/slurmd.pid
SlurmctldLogFile=$LOG_DIR/slurmctld.log
SlurmdLogFile=$LOG_DIR/slurmd.log
SlurmctldDebug=info
SlurmdDebug=info
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_Core_Memory
DefMemPerCPU=1000
ReturnToService=2
MinJobAge=300
AccountingStorageType=accounting_storage/slurmdbd
AccountingStorageHost=localhost
JobAcctGatherType=jobacct_gather/linux
JobCompType=jobcomp/none
$line
PartitionName=debug Nodes=$node Default=YES MaxTime=INFINITE State=UP
EOF

    local passfile="$STATE_DIR/db.pass"
    if [[ ! -s "$passfile" ]]; then
        (umask 077; head -c 18 /dev/urandom | base64 | tr -dc 'A-Za-z0-9' >"$passfile")
    fi
    DB_PASS="$(cat "$passfile")"
    # slurmdbd refuses a slurmdbd.conf that is not mode 600.
    if write_if_changed "$CONF_DIR/slurmdbd.conf" 600 <<EOF; then changed=1; fi
# Written by workflow/cluster/local-slurm.sh; rewritten on every start.
AuthType=auth/munge
DbdHost=localhost
DbdAddr=127.0.0.1
SlurmUser=root
PidFile=/run/slurm/slurmdbd.pid
LogFile=$LOG_DIR/slurmdbd.log
DebugLevel=info
StorageType=accounting_storage/mysql
StorageHost=localhost
StorageLoc=$DB_NAME
StorageUser=$DB_USER
StoragePass=$DB_PASS
EOF
    if ((changed)) && { ours_running slurmctld || ours_running slurmd || ours_running slurmdbd; }; then
        say "config changed while daemons run: 'stop' then 'start' to apply it"
    fi
    NODE="$node"
}

munge_ok() { munge -n 2>/dev/null | unmunge >/dev/null 2>&1; }

start_munged() {
    if ours_running munged; then return 0; fi
    rm -f "$PID_DIR/munged.pid"
    if [[ -n "$(foreign_pids munged)" ]]; then
        wait_for 5 munge_ok || die "a munged not started by this script runs but does not answer on $MUNGE_SOCK"
        say "munged: using the one already running (not ours, will not stop it)"
        return 0
    fi
    if [[ ! -s /etc/munge/munge.key ]]; then
        say "creating /etc/munge/munge.key"
        mungekey --create --keyfile=/etc/munge/munge.key >/dev/null
        chown munge:munge /etc/munge/munge.key
        chmod 400 /etc/munge/munge.key
    fi
    rm -f /run/munge/munged.pid
    runuser -u munge -- munged >/dev/null 2>>"$LOG_DIR/munged.start.log" \
        || die_log "munged failed to start" /var/log/munge/munged.log
    record_from_pidfile munged /run/munge/munged.pid /var/log/munge/munged.log
    wait_for "$TIMEOUT" munge_ok || die_log "munged runs but munge/unmunge fails" /var/log/munge/munged.log
    say "munged started (pid $(recorded_pid munged))"
    STARTED=$((STARTED + 1))
}

mysql_ok() { mariadb-admin --socket="$MYSQL_SOCK" ping; }

start_mariadb() {
    local log="$LOG_DIR/mariadb.log"
    if ours_running mariadbd; then return 0; fi
    rm -f "$PID_DIR/mariadbd.pid"
    if [[ -n "$(foreign_pids mariadbd mysqld)" ]]; then
        wait_for 10 mysql_ok || die "a MariaDB not started by this script runs but does not answer on $MYSQL_SOCK"
        say "mariadbd: using the one already running (not ours, will not stop it)"
        return 0
    fi
    if [[ ! -d /var/lib/mysql/mysql ]]; then
        say "initialising /var/lib/mysql"
        mariadb-install-db --user=mysql --datadir=/var/lib/mysql >>"$log" 2>&1 \
            || die_log "mariadb-install-db failed" "$log"
    fi
    rm -f /run/mysqld/mysqld.pid
    # No systemd: detach it ourselves. Socket only, no TCP.
    setsid nohup mariadbd --user=mysql --skip-networking --socket="$MYSQL_SOCK" \
        --pid-file=/run/mysqld/mysqld.pid --log-error="$log" </dev/null >>"$log" 2>&1 &
    record_from_pidfile mariadbd /run/mysqld/mysqld.pid "$log"
    wait_for "$TIMEOUT" mysql_ok || die_log "mariadbd does not answer on $MYSQL_SOCK" "$log"
    say "mariadbd started (pid $(recorded_pid mariadbd))"
    STARTED=$((STARTED + 1))
}

setup_database() {
    mariadb --socket="$MYSQL_SOCK" -u root >>"$LOG_DIR/mariadb.log" 2>&1 <<EOF \
        || die_log "creating database $DB_NAME / user $DB_USER failed" "$LOG_DIR/mariadb.log"
CREATE DATABASE IF NOT EXISTS $DB_NAME;
CREATE USER IF NOT EXISTS '$DB_USER'@'localhost' IDENTIFIED BY '$DB_PASS';
ALTER USER '$DB_USER'@'localhost' IDENTIFIED BY '$DB_PASS';
GRANT ALL ON $DB_NAME.* TO '$DB_USER'@'localhost';
FLUSH PRIVILEGES;
EOF
}

# start_slurm_daemon NAME PIDFILE CMD...
start_slurm_daemon() {
    local name="$1" pidfile="$2"; shift 2
    local log="$LOG_DIR/$name.log" others
    if ours_running "$name"; then return 0; fi
    rm -f "$PID_DIR/$name.pid"
    others="$(foreign_pids "$name" | tr '\n' ' ')"
    [[ -z "$others" ]] || die "a $name not started by this script runs (pid ${others% }); stop it first"
    rm -f "$pidfile"
    "$@" >>"$LOG_DIR/$name.start.log" 2>&1 || die_log "$name failed to start" "$log"
    record_from_pidfile "$name" "$pidfile" "$log"
    say "$name started (pid $(recorded_pid "$name"))"
    STARTED=$((STARTED + 1))
}

node_idle() {
    local st
    st="$(sinfo -h -N -n "$NODE" -o %T 2>/dev/null | head -n 1)"
    [[ "$st" == idle || "$st" == mixed || "$st" == allocated ]]
}

# wait_ready CMD...: like wait_for with TIMEOUT, but fail at once, naming the daemon and its log,
# if a slurm daemon this script started has exited meanwhile.
wait_ready() {
    local end=$((SECONDS + TIMEOUT)) d
    until "$@" >/dev/null 2>&1; do
        for d in slurmdbd slurmctld slurmd; do
            [[ -z "$(recorded_pid "$d")" ]] || ours_running "$d" \
                || die_log "$d (pid $(recorded_pid "$d")) exited during start" "$LOG_DIR/$d.log"
        done
        ((SECONDS < end)) || return 1
        sleep 0.25
    done
}

cmd_start() {
    need_root start
    local t0=$SECONDS
    install_packages
    prepare_dirs
    write_configs
    start_munged
    start_mariadb
    setup_database
    start_slurm_daemon slurmdbd /run/slurm/slurmdbd.pid slurmdbd
    wait_for "$TIMEOUT" sacctmgr -n -P show cluster \
        || die_log "slurmdbd does not answer (sacctmgr show cluster)" "$LOG_DIR/slurmdbd.log"
    start_slurm_daemon slurmctld /run/slurm/slurmctld.pid slurmctld
    start_slurm_daemon slurmd /run/slurm/slurmd.pid slurmd -N "$NODE"
    wait_ready node_idle \
        || die_log "node $NODE not idle after ${TIMEOUT}s: $(sinfo -h -N -o '%N %T %E' 2>&1 | head -n 3)" \
            "$LOG_DIR/slurmctld.log"
    wait_ready sacct -n -X \
        || die_log "sacct does not answer after ${TIMEOUT}s" "$LOG_DIR/slurmdbd.log"
    local how="ready in $((SECONDS - t0)) s"
    ((STARTED)) || how="already running"
    say "$how: cluster $CLUSTER, node $NODE idle, partition debug (logs: $LOG_DIR)"
}

# stop_one NAME: TERM the recorded PID if it still is NAME, wait ~10 s, then KILL that PID only.
stop_one() {
    local name="$1" pid i
    pid="$(recorded_pid "$name")"
    [[ -n "$pid" ]] || { rm -f "$PID_DIR/$name.pid"; return 0; }
    if ! pid_alive "$pid" "$name"; then
        say "$name (pid $pid) was not running; pid file removed"
        rm -f "$PID_DIR/$name.pid"
        return 0
    fi
    kill -TERM "$pid" 2>/dev/null || die "cannot signal $name (pid $pid): not root? (try: sudo $0 stop)"
    for ((i = 0; i < 50; i++)); do
        pid_alive "$pid" "$name" || break
        sleep 0.2
    done
    if pid_alive "$pid" "$name"; then
        say "$name (pid $pid) ignored TERM for 10 s; sending KILL"
        kill -KILL "$pid" 2>/dev/null || true
        for ((i = 0; i < 25; i++)); do
            pid_alive "$pid" "$name" || break
            sleep 0.2
        done
        pid_alive "$pid" "$name" && die "$name (pid $pid) survived KILL"
    fi
    rm -f "$PID_DIR/$name.pid"
    say "$name stopped (pid $pid)"
}

cmd_stop() {
    local d any=0
    for d in "${DAEMONS[@]}"; do
        [[ -e "$PID_DIR/$d.pid" ]] && any=1
    done
    if ((!any)); then
        say "nothing to stop (no pid files in $PID_DIR)"
        return 0
    fi
    for d in "${DAEMONS[@]}"; do
        stop_one "$d"
    done
}

cmd_status() {
    local d pid recorded=0 down=0
    for d in "${DAEMONS[@]}"; do
        pid="$(recorded_pid "$d")"
        [[ -n "$pid" ]] || continue
        recorded=$((recorded + 1))
        if pid_alive "$pid" "$d"; then
            printf '%-10s running (pid %s)\n' "$d" "$pid"
        else
            printf '%-10s not running (recorded pid %s)\n' "$d" "$pid"
            down=$((down + 1))
        fi
    done
    if ((recorded == 0)); then
        say "not running: no daemons recorded in $PID_DIR"
        return 3
    fi
    if ours_running slurmctld && command -v sinfo >/dev/null; then
        timeout 15 sinfo 2>&1 || true
    fi
    ((down == 0)) || return 1
}

usage() {
    sed -n '2,16s/^# \{0,1\}//p' "$0"
}

case "${1:-}" in
    start) cmd_start ;;
    stop) cmd_stop ;;
    status) cmd_status ;;
    -h | --help | help) usage ;;
    *) usage >&2; exit 2 ;;
esac
