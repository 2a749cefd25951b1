#!/usr/bin/env bash
# Run one short measurement with this machine's background runs paused, so that its wall clock means
# something on a 2-core machine that also runs a campaign (docs/validation/README.md).
#
# Usage: bench/quiet_run.sh CMD [ARGS...]
#   Pauses (SIGSTOP) the processes whose command line matches QUIET_PATTERN (default: the campaign's
#   `runout-worker` processes and `runout run` children of bench scripts; not runoutd itself, whose clients
#   time out after 30 s without a reply), runs CMD, killed after QUIET_MAX seconds (default 150, at most
#   300), then resumes them (SIGCONT) whatever happens. One caller at a time (flock on QUIET_LOCK, default
#   /tmp/runout-quiet.lock): a second caller waits its turn. Other processes (builds, tests) are not
#   paused: the load average it prints says whether the sitting was quiet.
set -u
pattern="${QUIET_PATTERN:-runout-worker|/runout run}"
max="${QUIET_MAX:-150}"
((max > 300)) && max=300
exec 9>"${QUIET_LOCK:-/tmp/runout-quiet.lock}"
flock 9
pids=$(pgrep -f "${pattern}" | grep -vx "$$" | tr '\n' ' ')
resume() { [[ -n "${pids// /}" ]] && kill -CONT ${pids} 2>/dev/null; }
trap resume EXIT INT TERM
[[ -n "${pids// /}" ]] && kill -STOP ${pids} 2>/dev/null
sleep 1
echo "quiet_run: paused [${pids}] at $(date -u +%H:%M:%S), load $(cut -d' ' -f1-3 /proc/loadavg)" >&2
timeout "${max}" "$@"
rc=$?
echo "quiet_run: done at $(date -u +%H:%M:%S), rc ${rc}" >&2
exit "${rc}"
