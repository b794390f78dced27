#!/usr/bin/env bash
# cluster.sh - a private, throw-away, single-node Slurm cluster for tests.
#
# Starts munged, slurmctld and slurmd with every file they use (config, keys,
# sockets, pid files, logs, state and spool directories) inside one directory,
# so an integration test can submit real sbatch jobs and afterwards stop
# everything it started. Nothing under /etc, /run or /var is written, and
# nothing there is read except libraries and system files such as /etc/passwd
# (checked with strace).
#
# Usage (run as root):
#   cluster.sh start DIR        start munged + slurmctld + slurmd, wait until the
#                               node is idle; DIR is created if missing
#   cluster.sh env DIR          print the client environment as `export` lines,
#                               e.g.  eval "$(tests/slurm/cluster.sh env "$DIR")"
#   cluster.sh wait DIR JOBID [TIMEOUT_S]
#                               wait (default 120 s) until the job, or every task
#                               of a job array, has finished; print one line
#                               "ID STATE EXITCODE" per task (e.g. "7_0
#                               COMPLETED 0:0"); fail unless all COMPLETED
#   cluster.sh stop DIR         cancel jobs, stop the three daemons and any job
#                               processes left, wait until they are gone; safe
#                               to call twice or after a start that failed half
#                               way (start also cleans up itself on failure).
#                               Call it before removing DIR: it finds the
#                               daemons through DIR/run.
#   cluster.sh check            smoke test: start a cluster in a mktemp -d dir,
#                               run a 3-task array job and a dependent job,
#                               verify the output, stop it, print timings
#
# Diagnostics go to stderr; stdout carries only what `env` and `wait` print.
# Exit status is 0 on success, non-zero (with the failing daemon's log tail on
# stderr) otherwise. A test typically does:
#   dir=$(mktemp -d); tests/slurm/cluster.sh start "$dir"
#   eval "$(tests/slurm/cluster.sh env "$dir")"     # sets SLURM_CONF
#   jid=$(sbatch --parsable ...); tests/slurm/cluster.sh wait "$dir" "$jid"
#   tests/slurm/cluster.sh stop "$dir"; rm -rf "$dir"
#
# Run it as a program (do not source it). Timeouts can be changed through
# CLUSTER_START_TIMEOUT (s until the node is idle, default 60) and
# CLUSTER_STOP_TIMEOUT (s per daemon before SIGKILL, default 20).
#
# Layout of DIR: slurm.conf, plugstack.conf (empty), munge/ (key, socket,
# seed), run/ (pid files), log/ (slurmctld.log, slurmd.log, and each daemon's
# captured stdout/stderr, NAME.stdout; munged logs only there), state/
# (StateSaveLocation), spool/ (SlurmdSpoolDir). Job output goes wherever the
# job says (sbatch --output), by default the submission directory.
#
# CI setup (Debian 12 bookworm, as root, no systemd needed):
#   apt-get update && DEBIAN_FRONTEND=noninteractive apt-get install -y slurm-wlm munge
# Measured on a 2-core bookworm VM: apt-get update ~2 s, the install ~18 s
# (43 packages, 10 MB download, 46 MB installed; most are plugin -dev
# packages pulled in as recommends). With --no-install-recommends it is 9
# packages, 3.8 MB, ~4 s, and `cluster.sh check` passes as well. Versions:
# slurm-wlm, slurmctld, slurmd, slurm-client, slurm-wlm-basic-plugins
# 22.05.8-4+deb12u3; munge, libmunge2 0.5.15-2+deb12u1.
# Installing starts no daemon here (no init system), and this script uses
# neither /etc/munge/munge.key nor /etc/slurm.
#
# Measured timings (same VM, 20 `check` runs in a row, all passing): start
# 0.2-0.7 s; the array job (3 tasks on 2 CPUs) finishes 1.1-2.2 s after
# submission, the job depending on it 2.2-3.3 s; `sbatch --wait` of a trivial
# job 2.0 s; stop 1.4-2.3 s (mostly waiting for init to reap the daemons); a
# whole `check` 6-8 s. Three clusters in parallel (three `check` at once)
# work too.
#
# Findings that shaped this script (Slurm 22.05.8, munge 0.5.15):
# - munged refuses a socket whose directory is not executable by everyone
#   ("Socket is inaccessible: execute permissions for all required"), which is
#   the case for a `mktemp -d` directory (mode 0700). We pass --force, which
#   turns those ownership/permission checks into warnings; all clients run as
#   root, so the 0700 directory does not get in their way. In --foreground
#   mode munged logs to stderr only (--log-file is not used).
# - Slurm finds munged through AuthInfo=socket=... in slurm.conf; it is used by
#   auth/munge and cred/munge, in the daemons and in the client commands
#   (sbatch, squeue, ...), as strace confirms. Clients therefore need only
#   SLURM_CONF; there is no MUNGE environment variable to set.
# - Root may run jobs: DisableRootJobs defaults to NO, and with SlurmUser=root
#   and SlurmdUser=root nothing else is needed.
# - Without accounting there is no sacct. `sbatch --wait` works (it polls
#   slurmctld; its exit status is the job's), but it polls after 2 s and
#   then every 10 s, so a job that runs for 3 s takes 10 s to be noticed.
#   `cluster.sh wait` polls `scontrol -o show job ID` every 0.5 s instead:
#   a finished job stays in slurmctld's memory for MinJobAge seconds (default
#   300, set to 3600 here), with JobState and ExitCode per array task, which
#   also lets an afterok dependency on a long finished job resolve. (Plain
#   `squeue -h -j ID` prints nothing once a job has finished, and `squeue
#   -t all -j ID` still lists it; an unknown/purged id makes scontrol and
#   squeue fail with "Invalid job id specified".)
# - afterok on a job that failed leaves the dependent job PENDING forever
#   (Reason=DependencyNeverSatisfied); `DependencyParameters=kill_invalid_depend`
#   cancels it instead. In 22.05 this is no longer a SchedulerParameters
#   option: there it is silently ignored.
# - slurmd would use /var/spool/slurmd and /run/slurm*.pid by default; every
#   such path (SlurmdSpoolDir, StateSaveLocation, pid and log files) is set
#   inside DIR, and PlugStackConfig points at an empty file in DIR rather than
#   Debian's /etc/slurm/plugstack.conf. With ProctrackType=proctrack/linuxproc
#   and TaskPlugin=task/none no cgroup.conf or cgroup filesystem is needed.
# - Name resolution is not relied on: the controller and node addresses are
#   127.0.0.1 (SlurmctldHost=host(127.0.0.1), NodeAddr=127.0.0.1) and slurmd
#   is started with -N; it works with the hostname missing from /etc/hosts.
# - The node line comes from `slurmd -C` (real CPU topology and RealMemory);
#   a RealMemory above what slurmd detects would drain the node.
# - The daemons run in the foreground (-D / --foreground) under setsid, with
#   DIR/run as working directory and all output redirected, so they hold
#   neither the caller's pipes nor its directory, and the pid this script
#   records is the daemon's own. A pid is only signalled after checking
#   /proc/PID/comm, so stale pid files are harmless. launch() waits for the
#   exec to happen: right after the fork the comm is still this script's.
# - slurmstepd (one per running job step) is double-forked away from slurmd
#   and rewrites its environment area with its process title, so `stop`
#   recognises this cluster's steps by the slurmd.log file they keep open,
#   and kills them and their children if slurmd could not (e.g. was killed).
# - Dead daemons are reparented to init; in some containers init reaps them
#   only after a second or so, and until then `pgrep slurm` lists them as
#   <defunct>. `stop` waits (up to 3 s) for them to disappear.
# - Ports: SlurmctldPort and SlurmdPort are picked at random among ports that
#   /proc/net/tcp{,6} shows unused, so parallel clusters rarely collide.
# - The scheduler reacts to submissions and completions, but a dependent job
#   may wait for the next periodic pass; sched_interval=1 and bf_interval=1
#   make dependencies resolve within about a second.
# - Harmless log noise: "can not load PMIx library" errors (the mpi/pmix
#   plugin is installed without libpmix), "Could not open ... state file" on
#   a fresh StateSaveLocation, and a few munged "Unauthorized credential for
#   client UID=0" infos during startup.

# Lists of pids are deliberately left unquoted to split them into words.
# shellcheck disable=SC2086,SC2046

set -euo pipefail

PROG=${0##*/}
SELF=$(readlink -f "$0")
START_TIMEOUT=${CLUSTER_START_TIMEOUT:-60}   # seconds to wait for an idle node
STOP_TIMEOUT=${CLUSTER_STOP_TIMEOUT:-20}     # seconds per daemon before SIGKILL
DAEMONS_STOP_ORDER=(slurmd slurmctld munged)

log() { echo "$PROG: $*" >&2; }
die() { echo "$PROG: error: $*" >&2; exit 1; }

usage() {
    sed -n '/^# Usage/,/^# Diagnostics/p' "$SELF" | sed '$d; s/^# \{0,1\}//' >&2
    exit 2
}

# ---------------------------------------------------------------- helpers

now() { date +%s.%N; }
# Whole seconds on a clock that only goes forward, for deadlines (bash's SECONDS follows the
# wall clock, which a virtual machine may step).
mono() { local up; read -r up _ </proc/uptime; echo "${up%.*}"; }
elapsed() { awk -v a="$1" -v b="$(now)" 'BEGIN { printf "%.1f", b - a }'; }

# Absolute, physical path of directory $1 (which must exist).
abspath() { (cd "$1" && pwd -P); }

# Set the global path variables for cluster directory $1.
layout() {
    D=$1
    CONF=$D/slurm.conf
    MUNGE_DIR=$D/munge
    MUNGE_SOCKET=$MUNGE_DIR/munge.socket
    RUN_DIR=$D/run          # pid files (ours: NAME.pid, the daemons' own: NAME.daemon.pid)
    LOG_DIR=$D/log
    STATE_DIR=$D/state      # StateSaveLocation
    SPOOL_DIR=$D/spool      # SlurmdSpoolDir
}

# The log file of daemon $1. munged in the foreground logs only to stderr,
# which launch() captures in log/munged.stdout.
log_file() {
    case $1 in
        munged) echo "$LOG_DIR/munged.stdout" ;;
        *) echo "$LOG_DIR/$1.log" ;;
    esac
}

# Print the tail of a daemon's log file to stderr, or of its captured
# stdout/stderr if it died before opening the log file (e.g. a config error).
show_log() {
    local name=$1 lines=${2:-40} f
    f=$(log_file "$name")
    [[ -s $f ]] || f=$LOG_DIR/$name.stdout
    if [[ -s $f ]]; then
        echo "---- last $lines lines of $f ----" >&2
        tail -n "$lines" "$f" >&2
    else
        echo "---- $name wrote no log ($f) ----" >&2
    fi
}

# True if pid $1 is a live process (zombies count as dead).
pid_alive() {
    local stat
    [[ $1 =~ ^[0-9]+$ ]] || return 1
    read -r stat 2>/dev/null <"/proc/$1/stat" || return 1
    stat=${stat##*) }
    [[ ${stat%% *} != Z ]]
}

# True if pid $1 is a live process whose comm is $2.
pid_is() {
    local comm
    [[ $1 =~ ^[0-9]+$ ]] || return 1
    read -r comm 2>/dev/null <"/proc/$1/comm" || return 1
    [[ $comm == "$2" ]] && pid_alive "$1"
}

# Pids of daemon $1 recorded in DIR (by us and by the daemon itself), live only.
daemon_pids() {
    local name=$1 f pid
    for f in "$RUN_DIR/$name.pid" "$RUN_DIR/$name.daemon.pid"; do
        [[ -r $f ]] || continue
        read -r pid <"$f" || true
        if pid_is "${pid:-}" "$name"; then echo "$pid"; fi
    done | sort -u
}

# Start daemon $1 in the background, in its own session, with DIR/run as its
# working directory (so it does not pin the caller's), and record its pid.
# Returns once the background subshell has exec'd into the daemon (until then
# its comm is that of this script or setsid, and pid_is would say "dead").
launch() {
    local name=$1 pid deadline; shift
    (cd "$RUN_DIR" && exec setsid "$@" </dev/null >"$LOG_DIR/$name.stdout" 2>&1) &
    pid=$!
    echo "$pid" >"$RUN_DIR/$name.pid"
    deadline=$(( $(mono) + 10 ))
    until pid_is "$pid" "$name"; do
        # Our own child: once it exits it stays a zombie until waited for.
        if ! pid_alive "$pid"; then
            show_log "$name"
            die "$name exited at once (logs above; cluster dir $D)"
        fi
        (( $(mono) < deadline )) || die "$name did not start within 10s (pid $pid)"
        sleep 0.02
    done
}

# Fail with the log of daemon $1 unless it is still running.
require_running() {
    local name=$1
    if [[ -z $(daemon_pids "$name") ]]; then
        show_log "$name"
        die "$name exited during startup (logs above; cluster dir $D)"
    fi
}

# Wait up to $2 seconds until command "${@:4}" succeeds, failing early if
# daemon $1 dies; $3 says what is awaited, for the error message.
wait_for() {
    local name=$1 timeout=$2 what=$3; shift 3
    local deadline=$(( $(mono) + timeout ))
    until "$@" >/dev/null 2>&1; do
        require_running "$name"
        if (( $(mono) >= deadline )); then
            show_log "$name"
            die "$name: timed out after ${timeout}s waiting for $what (logs above; cluster dir $D)"
        fi
        sleep 0.2
    done
}

# Local TCP ports in use (any state), from /proc/net/tcp and tcp6.
used_ports() {
    local f sl local_addr rest
    for f in /proc/net/tcp /proc/net/tcp6; do
        [[ -r $f ]] || continue
        while read -r sl local_addr rest; do
            [[ $sl == sl ]] || echo $((16#${local_addr##*:}))
        done <"$f"
    done
}

# Print $1 distinct random TCP ports in 20000-59999 that are not in use.
free_ports() {
    local want=$1 used port picked=" " n=0 tries=0
    used=" $(used_ports | tr '\n' ' ') "
    while ((n < want)); do
        ((++tries < 1000)) || die "could not find $want free TCP ports"
        port=$((20000 + (RANDOM * 32768 + RANDOM) % 40000))
        [[ $used == *" $port "* || $picked == *" $port "* ]] && continue
        picked+="$port "
        n=$((n + 1))
    done
    echo "${picked# }"
}

# Read "KEY=VALUE" words of `slurmd -C` into NODE_* variables, with a fallback
# to nproc and /proc/meminfo if slurmd -C fails.
detect_node() {
    local line word
    NODE_HW="" NODE_CPUS=""
    line=$(SLURM_CONF=/dev/null timeout 20 slurmd -C 2>/dev/null | head -n 1) || true
    for word in $line; do
        case $word in
            NodeName=*) ;;
            CPUs=*) NODE_CPUS=${word#*=}; NODE_HW+=" $word" ;;
            Boards=* | SocketsPerBoard=* | CoresPerSocket=* | ThreadsPerCore=* | RealMemory=*)
                NODE_HW+=" $word" ;;
        esac
    done
    if [[ -z $NODE_CPUS || $NODE_HW != *RealMemory=* ]]; then
        log "slurmd -C gave no usable output ('$line'); using nproc and /proc/meminfo"
        NODE_CPUS=$(nproc)
        NODE_HW=" CPUs=$NODE_CPUS RealMemory=$(awk '/^MemTotal:/ { print int($2 / 1024) }' /proc/meminfo)"
    fi
}

write_conf() {
    local ctld_port=$1 slurmd_port=$2
    cat >"$CONF" <<EOF
# Generated by $PROG for a private test cluster; all paths are inside $D.
ClusterName=ccmttest
SlurmctldHost=$NODE_NAME(127.0.0.1)
SlurmctldPort=$ctld_port
SlurmdPort=$slurmd_port
SlurmUser=root
SlurmdUser=root

AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$MUNGE_SOCKET

StateSaveLocation=$STATE_DIR
SlurmdSpoolDir=$SPOOL_DIR
SlurmctldPidFile=$RUN_DIR/slurmctld.daemon.pid
SlurmdPidFile=$RUN_DIR/slurmd.daemon.pid
SlurmctldLogFile=$LOG_DIR/slurmctld.log
SlurmdLogFile=$LOG_DIR/slurmd.log
SlurmctldDebug=info
SlurmdDebug=info

# No cgroups, no accounting, no mail, no SPANK plugins from /etc/slurm.
PlugStackConfig=$D/plugstack.conf
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
MailProg=/bin/true
MpiDefault=none
SwitchType=switch/none

SchedulerType=sched/backfill
# Frequent scheduling passes so that dependent jobs start within a second.
SchedulerParameters=sched_interval=1,bf_interval=1
# A job whose dependency can never be met (afterok on a failed job) is
# cancelled instead of pending forever (DependencyNeverSatisfied).
DependencyParameters=kill_invalid_depend
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
# Keep finished jobs visible to scontrol/squeue -t all for an hour.
MinJobAge=3600
ReturnToService=2
SlurmdTimeout=60
InactiveLimit=0
KillWait=5

NodeName=$NODE_NAME NodeAddr=127.0.0.1$NODE_HW State=UNKNOWN
PartitionName=test Nodes=$NODE_NAME Default=YES MaxTime=INFINITE State=UP OverSubscribe=NO
EOF
}

node_state() { sinfo -h -N -n "$NODE_NAME" -o %T 2>/dev/null; }
node_idle() { [[ $(node_state) == idle ]]; }
munge_ok() { munge -n -S "$MUNGE_SOCKET" | unmunge -S "$MUNGE_SOCKET"; }

# ---------------------------------------------------------------- commands

cmd_start() {
    local dir=$1 t0 name ports ctld_port slurmd_port
    t0=$(now)
    ((EUID == 0)) || die "must run as root (the cluster runs jobs as root)"
    for name in munged munge unmunge slurmctld slurmd sinfo scontrol setsid; do
        command -v "$name" >/dev/null ||
            die "$name not found; install: apt-get install -y slurm-wlm munge"
    done
    mkdir -p "$dir"
    layout "$(abspath "$dir")"
    # slurm.conf has no quoting: a path with blanks, '#' or '=' cannot be used.
    [[ $D =~ ^[A-Za-z0-9/._+:@,-]+$ ]] ||
        die "cluster dir '$D' contains characters slurm.conf cannot hold; use e.g. mktemp -d"
    for name in "${DAEMONS_STOP_ORDER[@]}"; do
        [[ -z $(daemon_pids "$name") ]] ||
            die "$name of a cluster in $D is still running; run: $0 stop $D"
    done
    # If anything below fails, stop what was started (the logs stay in DIR).
    trap 'if (($? != 0)); then log "start failed; stopping what was started"; (cmd_stop "$D") || true; fi' EXIT
    # Start from a clean slate: remove what an earlier start here left behind.
    rm -rf "$MUNGE_DIR" "$RUN_DIR" "$LOG_DIR" "$STATE_DIR" "$SPOOL_DIR" "$CONF" "$D/plugstack.conf"
    mkdir -p "$RUN_DIR" "$LOG_DIR" "$STATE_DIR" "$SPOOL_DIR"
    mkdir -m 0755 "$MUNGE_DIR"
    export SLURM_CONF=$CONF

    # munged: fresh 1 KiB key, everything inside DIR/munge.
    (umask 077 && dd if=/dev/urandom of="$MUNGE_DIR/munge.key" bs=1024 count=1 status=none)
    chmod 0400 "$MUNGE_DIR/munge.key"
    launch munged munged --foreground --force \
        --socket="$MUNGE_SOCKET" --key-file="$MUNGE_DIR/munge.key" \
        --pid-file="$RUN_DIR/munged.daemon.pid" --seed-file="$MUNGE_DIR/munged.seed"
    wait_for munged 15 "a credential to round-trip through $MUNGE_SOCKET" munge_ok

    NODE_NAME=$(hostname -s)
    detect_node
    ports=$(free_ports 2)
    read -r ctld_port slurmd_port <<<"$ports"
    write_conf "$ctld_port" "$slurmd_port"
    : >"$D/plugstack.conf"

    launch slurmctld slurmctld -D -f "$CONF"
    wait_for slurmctld 30 "scontrol ping to answer" scontrol ping
    launch slurmd slurmd -D -f "$CONF" -N "$NODE_NAME"
    wait_for slurmd "$START_TIMEOUT" "node $NODE_NAME to become idle" node_idle
    require_running slurmctld
    trap - EXIT
    log "cluster up in $(elapsed "$t0")s: node $NODE_NAME ($NODE_CPUS CPUs) idle," \
        "ports $ctld_port/$slurmd_port, SLURM_CONF=$CONF"
}

cmd_env() {
    layout "$(abspath "$1")"
    [[ -r $CONF ]] || die "no cluster config at $CONF (run: $0 start $D)"
    printf 'export SLURM_CONF=%q\n' "$CONF"
}

# States in which a job record will not change any more.
FINAL_STATES='COMPLETED|FAILED|CANCELLED|TIMEOUT|NODE_FAIL|PREEMPTED|BOOT_FAIL|DEADLINE|OUT_OF_MEMORY'

# Print "ID STATE EXITCODE" for each record of job $1 (one per array task, or
# per not yet started range of tasks), from `scontrol -o show job`; on failure
# print scontrol's error message instead and return 1.
job_records() {
    local out line id state code
    out=$(scontrol -o show job "$1" 2>&1) || { echo "$out"; return 1; }
    while read -r line; do
        [[ $line =~ ^JobId=([0-9]+) ]] || continue
        id=${BASH_REMATCH[1]}
        if [[ $line =~ \ ArrayJobId=([0-9]+)\ ArrayTaskId=([^ ]+) ]]; then
            id=${BASH_REMATCH[1]}_${BASH_REMATCH[2]}
        fi
        [[ $line =~ \ JobState=([A-Z_]+) ]] && state=${BASH_REMATCH[1]} || state=UNKNOWN
        [[ $line =~ \ ExitCode=([^ ]+) ]] && code=${BASH_REMATCH[1]} || code='?'
        echo "$id $state $code"
    done <<<"$out"
}

# Poll (every 0.5 s) until every record of the job is in a final state. The
# records come from slurmctld's memory (no accounting), where finished jobs
# stay for MinJobAge (3600 s here). Transient errors are retried; a job id
# slurmctld does not know fails at once.
cmd_wait() {
    local jobid=$2 timeout=${3:-120} deadline records
    layout "$(abspath "$1")"
    export SLURM_CONF=$CONF
    deadline=$(( $(mono) + timeout ))
    while :; do
        if records=$(job_records "$jobid"); then
            [[ -n $records ]] && ! grep -qvE " ($FINAL_STATES) " <<<"$records" && break
        elif [[ $records == *"Invalid job id"* ]]; then
            die "job $jobid is unknown to slurmctld (never submitted, or purged after MinJobAge)"
        fi
        if (( $(mono) >= deadline )); then
            die "job $jobid not finished after ${timeout}s: ${records//$'\n'/, }"
        fi
        sleep 0.5
    done
    echo "$records"
    grep -qv ' COMPLETED ' <<<"$records" && die "job $jobid did not complete successfully"
    return 0
}

# "PID PPID" of every process.
proc_table() {
    local f stat
    for f in /proc/[0-9]*/stat; do
        read -r stat 2>/dev/null <"$f" || continue
        set -- ${stat##*) }                 # fields after "pid (comm) "
        echo "${stat%% *} $2"
    done
}

# The given pids and all their descendants, one per line.
descendants() {
    (($# > 0)) || return 0
    proc_table | awk -v roots="$*" '
        { parent[$1] = $2 }
        END {
            n = split(roots, r, " "); for (i = 1; i <= n; i++) keep[r[i]] = 1
            do { changed = 0
                 for (p in parent) if (!(p in keep) && (parent[p] in keep)) { keep[p] = 1; changed = 1 }
            } while (changed)
            for (p in keep) print p
        }'
}

# "PID:COMM" for the given pids and their descendants (e.g. slurmctld's
# slurmscriptd), so they can be killed later without hitting a reused pid.
tree_with_comm() {
    local p comm
    for p in $(descendants "$@"); do
        if read -r comm 2>/dev/null <"/proc/$p/comm"; then echo "$p:$comm"; fi
    done
}

# SIGKILL every still-live "PID:COMM" entry of $@ whose comm is unchanged.
kill_tree() {
    local e
    for e in "$@"; do
        if pid_is "${e%%:*}" "${e#*:}"; then kill -KILL "${e%%:*}" 2>/dev/null || true; fi
    done
}

# Send SIGTERM to daemon $1, SIGKILL after STOP_TIMEOUT, wait until it is
# gone, then SIGKILL whatever children it left behind.
stop_daemon() {
    local name=$1 pids tree deadline
    pids=$(daemon_pids "$name")
    [[ -n $pids ]] || return 0
    tree=$(tree_with_comm $pids)
    kill -TERM $pids 2>/dev/null || true
    deadline=$(( $(mono) + STOP_TIMEOUT ))
    while [[ -n $(daemon_pids "$name") ]]; do
        if (( $(mono) >= deadline )); then
            log "$name did not stop within ${STOP_TIMEOUT}s; sending SIGKILL"
            kill -KILL $(daemon_pids "$name") 2>/dev/null || true
            sleep 0.5
            [[ -z $(daemon_pids "$name") ]] || die "$name ($pids) survived SIGKILL"
            break
        fi
        sleep 0.1
    done
    kill_tree $tree
    STOPPED+=" $tree"
}

# Live slurmstepd processes of this cluster, plus all their descendants (the
# job's processes), as "PID:COMM". slurmstepd is double-forked (its parent is
# init) and overwrites its environment with its process title, so it is
# recognised by the SlurmdLogFile it keeps open.
stepd_tree() {
    local p fd roots=""
    for p in /proc/[0-9]*; do
        p=${p#/proc/}
        pid_is "$p" slurmstepd || continue
        for fd in /proc/"$p"/fd/*; do
            if [[ $(readlink "$fd" 2>/dev/null) == "$LOG_DIR/slurmd.log" ]]; then
                roots+=" $p"
                break
            fi
        done
    done
    [[ -z $roots ]] || tree_with_comm $roots
}

cmd_stop() {
    local dir=$1 deadline name left i e busy
    if [[ ! -d $dir ]]; then
        log "$dir does not exist; nothing to stop"
        return 0
    fi
    layout "$(abspath "$dir")"
    export SLURM_CONF=$CONF
    STOPPED=""
    # Cancel jobs first so that slurmd cleans up their steps and processes
    # (only worth waiting for while slurmd is alive to do it).
    if [[ -n $(daemon_pids slurmctld) && -r $CONF ]] &&
        [[ -n $(timeout 10 squeue -h -o %i 2>/dev/null) ]]; then
        timeout 10 scancel --partition=test 2>/dev/null || true
        deadline=$(( $(mono) + 10 ))
        while [[ -n $(daemon_pids slurmd) ]] && (( $(mono) < deadline )) &&
            [[ -n $(timeout 10 squeue -h -o %i 2>/dev/null) ]]; do
            sleep 0.3
        done
    fi
    for name in "${DAEMONS_STOP_ORDER[@]}"; do
        if [[ $name == munged ]]; then
            # Job steps that outlived slurmd (e.g. it was killed) go before munged.
            left=$(stepd_tree)
            if [[ -n $left ]]; then
                log "killing leftover job step processes: ${left//$'\n'/ }"
                kill_tree $left
                STOPPED+=" $left"
            fi
        fi
        stop_daemon "$name"
    done
    rm -f "$MUNGE_SOCKET" "$MUNGE_SOCKET.lock"
    # Dead processes were reparented to init; give it a moment to reap them so
    # that a `pgrep slurm` right after stop does not list <defunct> entries.
    for ((i = 0; i < 30; i++)); do
        busy=0
        for e in $STOPPED; do
            if [[ -e /proc/${e%%:*} ]]; then busy=1; fi
        done
        ((busy)) || break
        sleep 0.1
    done
    log "cluster in $D stopped"
}

cmd_check() {
    local tmp t0 t_start t_array t_dep t_wait t_stop jid jid2 out expected name
    tmp=$(mktemp -d)
    # shellcheck disable=SC2064
    trap "'$BASH' '$SELF' stop '$tmp' || true; rm -rf '$tmp'" EXIT
    t0=$(now)
    "$BASH" "$SELF" start "$tmp"
    t_start=$(elapsed "$t0")
    eval "$("$BASH" "$SELF" env "$tmp")"

    # A 3-task array job, each task writing the file "$SLURM_ARRAY_TASK_ID",
    # and a job depending on it that concatenates the three files; both are
    # waited for by polling (the `wait` subcommand).
    out=$tmp/out
    mkdir "$out"
    t0=$(now)
    jid=$(sbatch --parsable --array=0-2 --job-name=smoke-array \
        --output="$out/array-%A_%a.log" \
        --wrap "echo task \$SLURM_ARRAY_TASK_ID >'$out'/\$SLURM_ARRAY_TASK_ID")
    jid2=$(sbatch --parsable --dependency=afterok:"$jid" --job-name=smoke-cat \
        --output="$out/cat-%j.log" \
        --wrap "cat '$out'/0 '$out'/1 '$out'/2 >'$out'/all")
    "$BASH" "$SELF" wait "$tmp" "$jid" 60 >/dev/null
    t_array=$(elapsed "$t0")
    "$BASH" "$SELF" wait "$tmp" "$jid2" 60 >/dev/null
    t_dep=$(elapsed "$t0")
    expected=$'task 0\ntask 1\ntask 2'
    if [[ $(cat "$out/all" 2>/dev/null) != "$expected" ]]; then
        head -n 20 "$out"/* >&2 || true
        die "check failed: unexpected content of $out/all"
    fi

    # sbatch --wait works without accounting too (its exit status is the job's).
    t0=$(now)
    sbatch --wait --quiet --output=/dev/null --wrap true
    t_wait=$(elapsed "$t0")

    t0=$(now)
    "$BASH" "$SELF" stop "$tmp"
    t_stop=$(elapsed "$t0")
    layout "$tmp"
    for name in "${DAEMONS_STOP_ORDER[@]}"; do
        [[ -z $(daemon_pids "$name") ]] || die "check failed: $name still running after stop"
    done
    [[ -z $(stepd_tree) ]] || die "check failed: job processes left after stop: $(stepd_tree)"
    trap - EXIT
    rm -rf "$tmp"
    log "check OK: start ${t_start}s; array job $jid done after ${t_array}s," \
        "dependent job $jid2 after ${t_dep}s; sbatch --wait of a trivial job ${t_wait}s;" \
        "stop ${t_stop}s"
}

# ---------------------------------------------------------------- main

main() {
    local cmd=${1:-}
    case $cmd in
        start | stop | env) (($# == 2)) || usage ;;
        wait) (($# == 3 || $# == 4)) || usage ;;
        check) (($# == 1)) || usage ;;
        *) usage ;;
    esac
    shift
    "cmd_$cmd" "$@"
}

main "$@"
