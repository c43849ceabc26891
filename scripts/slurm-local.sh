#!/usr/bin/env bash
# slurm-local.sh - a throwaway single-node Slurm cluster for integration tests.
#
# Usage (as root; Debian 12, no systemd needed):
#   scripts/slurm-local.sh up DIR    install slurm-wlm + munge if missing, start munged,
#                                    slurmctld and slurmd with config, state, pid and log
#                                    files all in DIR; wait until the node is idle.
#   scripts/slurm-local.sh down DIR  cancel leftover jobs, stop the daemons `up DIR`
#                                    started (munged only if `up` started it); DIR is
#                                    left for inspection, the caller removes it.
#   scripts/slurm-local.sh env DIR   print `export SLURM_CONF=DIR/slurm.conf`.
#
# Example:
#   scripts/slurm-local.sh up /tmp/slurm && eval "$(scripts/slurm-local.sh env /tmp/slurm)"
#   sbatch --parsable --array=0-3 --wrap 'echo $SLURM_ARRAY_TASK_ID'; ...
#   scripts/slurm-local.sh down /tmp/slurm; rm -rf /tmp/slurm
#
# Nothing goes to /etc/slurm: daemons get `-f DIR/slurm.conf`, clients need SLURM_CONF
# (see `env`). No accounting, so no sacct: finished jobs stay in `scontrol show job ID`
# for MinJobAge (300 s). Default ports 6817/6818: one such cluster per machine at a time.
set -euo pipefail

log() { echo "slurm-local: $*" >&2; }
die() { log "error: $*"; exit 1; }

cmd=${1:-} dir=${2:-}
[[ $cmd =~ ^(up|down|env)$ && -n $dir ]] || die "usage: $0 up|down|env DIR"
dir=$(realpath -m -- "$dir")
conf=$dir/slurm.conf
export SLURM_CONF=$conf # only for this script's own sinfo/squeue/scancel calls

# pid_of NAME PIDFILE: print the pid in PIDFILE if it is a live process called NAME
# (guards against stale pid files and pid reuse: we never signal anything else).
pid_of() {
	local pid
	[[ -s $2 ]] && pid=$(<"$2") && [[ $pid =~ ^[0-9]+$ ]] || return 1
	[[ $(cat "/proc/$pid/comm" 2>/dev/null) == "$1" ]] || return 1
	[[ $(ps -o stat= -p "$pid" 2>/dev/null) != Z* ]] || return 1 # unreaped zombie = gone
	echo "$pid"
}

# alive NAME PID: the process PID is running and is NAME (not a zombie).
alive() {
	[[ $(cat "/proc/$2/comm" 2>/dev/null) == "$1" ]] || return 1
	[[ $(ps -o stat= -p "$2" 2>/dev/null) != Z* ]]
}

# stop NAME PIDFILE: SIGTERM, wait up to 30 s, then SIGKILL (its children too). The wait
# watches the process, not the pid file: a daemon may remove its pid file before it has
# exited (a slurmctld of an earlier local run once outlived `down`).
stop() {
	local pid i
	if pid=$(pid_of "$1" "$2"); then
		log "stopping $1 (pid $pid)"
		kill -TERM "$pid" 2>/dev/null || true
		for ((i = 0; i < 300; i++)); do alive "$1" "$pid" || break; sleep 0.1; done
		if alive "$1" "$pid"; then
			log "$1 ignored SIGTERM; SIGKILL"
			pkill -KILL -P "$pid" 2>/dev/null || true
			kill -KILL "$pid" 2>/dev/null || true
			sleep 0.5
		fi
	fi
	rm -f "$2"
}

stop_slurm() {
	local i # cancel jobs first so no slurmstepd of ours outlives slurmd
	if pid_of slurmctld "$dir/slurmctld.pid" >/dev/null; then
		scancel --quiet --partition=debug 2>/dev/null || true
		for ((i = 0; i < 20; i++)); do
			[[ -z $(squeue -h -o %i 2>/dev/null) ]] && break; sleep 0.5
		done
	fi
	stop slurmd "$dir/slurmd.pid"
	stop slurmctld "$dir/slurmctld.pid"
}

# fail DAEMON: report which daemon did not come up, show its log, clean up, exit 1.
fail() {
	log "error: $1 did not start${2:+ ($2)}; tail of $dir/$1.log:"
	tail -n 25 "$dir/$1.log" >&2 2>/dev/null || log "(no log file)"
	stop_slurm
	stop munged "$dir/munged.pid"
	exit 1
}

install_if_missing() {
	local b missing=()
	for b in slurmctld slurmd sbatch munged; do command -v "$b" >/dev/null || missing+=("$b"); done
	((${#missing[@]})) || return 0
	log "missing ${missing[*]}: installing slurm-wlm munge"
	export DEBIAN_FRONTEND=noninteractive
	local apt=(apt-get install -y -q --no-install-recommends slurm-wlm munge) t0=$SECONDS
	"${apt[@]}" || { log "install failed, retrying after apt-get update"; apt-get update -q && "${apt[@]}"; }
	log "installed in $((SECONDS - t0)) s"
}

start_munge() {
	if munge -n </dev/null 2>/dev/null | unmunge >/dev/null 2>&1; then
		pid_of munged "$dir/munged.pid" >/dev/null || rm -f "$dir/munged.pid"
		log "munged already running; reusing it"
		return 0
	fi
	local key=/etc/munge/munge.key
	if [[ ! -s $key ]]; then
		log "creating $key"
		install -d -o munge -g munge -m 0700 /etc/munge
		dd if=/dev/urandom of="$key" bs=1024 count=1 status=none
	fi
	chown munge:munge "$key" && chmod 0400 "$key"
	# /run is a fresh tmpfs and no systemd-tmpfiles creates munged's socket/pid dir.
	install -d -o munge -g munge -m 0755 /run/munge
	install -d -o munge -g munge -m 0700 /var/lib/munge /var/log/munge
	runuser -u munge -- munged # daemonizes; writes /run/munge/munged.pid
	local i
	for ((i = 0; i < 50; i++)); do # 10 s
		if munge -n </dev/null 2>/dev/null | unmunge >/dev/null 2>&1; then
			cp /run/munge/munged.pid "$dir/munged.pid" # marks "started by up": down stops it
			log "started munged (pid $(<"$dir/munged.pid"))"
			return 0
		fi
		sleep 0.2
	done
	die "munged did not start; tail of /var/log/munge/munged.log:
$(tail -n 25 /var/log/munge/munged.log 2>/dev/null)"
}

write_conf() {
	local host node_line node mem
	host=$(hostname -s)
	# First line of `slurmd -C` is this machine's node line (CPUs, sockets, cores, memory).
	node_line=$(slurmd -C | head -n1)
	[[ $node_line == NodeName=* ]] || die "unexpected 'slurmd -C' output: $node_line"
	node=${node_line%% *} node=${node#NodeName=}
	# Declare 90% of RealMemory: free memory fluctuates, and a node reporting less
	# than declared is drained ("Low RealMemory").
	mem=$(sed -n 's/.*RealMemory=\([0-9]*\).*/\1/p' <<<"$node_line")
	node_line=${node_line/RealMemory=$mem/RealMemory=$((mem * 9 / 10))}
	mkdir -p "$dir/state" "$dir/spool"
	cat >"$conf" <<-CONF
		# Written by scripts/slurm-local.sh
		ClusterName=local
		# The explicit address means neither daemon needs \$(hostname) to resolve.
		SlurmctldHost=$host(127.0.0.1)
		SlurmUser=root
		SlurmdUser=root
		AuthType=auth/munge
		# No cgroups: the cgroup plugins need a cgroup.conf and a cgroup tree slurmd may
		# manage (normally systemd's job), which a container/CI box need not offer.
		# linuxproc tracks a job's processes through the /proc parent tree instead, and
		# task/none does no CPU binding or confinement.
		ProctrackType=proctrack/linuxproc
		TaskPlugin=task/none
		# No slurmdbd, so nothing would store per-job usage: don't gather it either.
		# Without accounting sacct fails; read job states with scontrol show job.
		JobAcctGatherType=jobacct_gather/none
		AccountingStorageType=accounting_storage/none
		JobCompType=jobcomp/none
		# No mail on this machine; the default /usr/bin/mail is absent and logs an error.
		MailProg=/bin/true
		# Keep finished jobs (COMPLETED/FAILED, exit code) in scontrol show job for 5 min.
		MinJobAge=300
		SchedulerType=sched/backfill
		SelectType=select/cons_tres
		SelectTypeParameters=CR_Core
		MpiDefault=none
		# A node that was down comes back by itself once slurmd registers.
		ReturnToService=2
		MaxArraySize=1001 # array indices 0..1000
		StateSaveLocation=$dir/state
		SlurmdSpoolDir=$dir/spool
		SlurmctldPidFile=$dir/slurmctld.pid
		SlurmdPidFile=$dir/slurmd.pid
		SlurmctldLogFile=$dir/slurmctld.log
		SlurmdLogFile=$dir/slurmd.log
		SlurmctldDebug=info
		SlurmdDebug=info
		$node_line NodeAddr=127.0.0.1 State=UNKNOWN
		PartitionName=debug Nodes=$node Default=YES MaxTime=INFINITE State=UP
	CONF
	echo "$node"
}

# wait_started NAME: wait (10 s) for the daemon's pid file to name a live process.
wait_started() {
	local i; for ((i = 0; i < 100; i++)); do pid_of "$1" "$dir/$1.pid" >/dev/null && return 0; sleep 0.1; done
	fail "$1" "no live process in $dir/$1.pid"
}

up() {
	[[ $EUID -eq 0 ]] || die "must run as root"
	mkdir -p "$dir"
	stop_slurm # leftovers of an earlier `up DIR`
	install_if_missing
	start_munge
	local node state i
	node=$(write_conf)
	# -c: start with empty state, ignoring any saved by an earlier run in DIR.
	slurmctld -f "$conf" -c || fail slurmctld "exit status $?"
	wait_started slurmctld
	# -N: run as the node named in slurm.conf even if it differs from the hostname.
	slurmd -f "$conf" -N "$node" || fail slurmd "exit status $?"
	wait_started slurmd
	for ((i = 0; i < 60; i++)); do
		state=$(sinfo -h -n "$node" -o %T 2>/dev/null || true)
		[[ $state == idle ]] && { log "node $node is idle; cluster up ($conf)"; return 0; }
		pid_of slurmctld "$dir/slurmctld.pid" >/dev/null || fail slurmctld "exited"
		pid_of slurmd "$dir/slurmd.pid" >/dev/null || fail slurmd "exited"
		sleep 1
	done
	tail -n 25 "$dir/slurmctld.log" >&2 || true
	fail slurmd "node $node still '${state:-unknown}' after 60 s"
}

down() {
	stop_slurm
	stop munged "$dir/munged.pid" # no-op unless `up` started munged
}

case $cmd in
up) up ;;
down) down ;;
env) printf 'export SLURM_CONF=%q\n' "$conf" ;;
esac
