#!/usr/bin/env bash
# Runs one command under /usr/bin/time -v and kills it (its own pid, SIGKILL) when its resident
# memory passes CAP_MIB (the shared machine's 5 GB rule for one process): a measurement that may
# not fit is tried without risking the others' work. The command's stdout is left alone; on
# stderr "killed at N MiB" or time's summary (peak RSS, CPU, wall). Exit 137 when killed, else
# the command's.
# Usage: tests/bench/rss_capped.sh CAP_MIB CMD [ARGS...]
set -uo pipefail
cap="$1"; shift
log="$(mktemp)"
/usr/bin/time -v "$@" 2>"$log" &
tpid=$!
sleep 0.2
child=$(pgrep -P "$tpid" | head -1)
killed=0
while kill -0 "$tpid" 2>/dev/null; do
  if [ -n "$child" ] && [ -r "/proc/$child/status" ]; then
    rss=$(awk '/VmRSS/ {print int($2 / 1024)}' "/proc/$child/status")
    if [ -n "$rss" ] && [ "$rss" -gt "$cap" ]; then kill -9 "$child"; killed=$rss; break; fi
  fi
  sleep 0.2
done
wait "$tpid"; rc=$?
if [ "$killed" != 0 ]; then echo "killed at $killed MiB (cap $cap)" >&2; rm -f "$log"; exit 137; fi
grep -v "^\s" "$log" | head -5 >&2
grep -E "Maximum resident|Elapsed|User time|System time|Exit status" "$log" >&2
rm -f "$log"
exit $rc
