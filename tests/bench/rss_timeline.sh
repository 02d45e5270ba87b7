#!/usr/bin/env bash
# Peak-RSS timeline of one command (issue 15's memory work, docs/harmonic.md "Adaptive bake"):
# samples VmRSS of the command every PERIOD seconds (default 0.25) and prints "t_s rss_MiB" lines
# whenever RSS moved by more than 64 MiB, then the peak and /usr/bin/time's CPU seconds. Pair it
# with the bake's --json phase seconds to see which phase holds the peak.
# Usage: tests/bench/rss_timeline.sh CMD [ARGS...]
set -euo pipefail
period="${PERIOD:-0.25}"
log="$(mktemp)"
/usr/bin/time -v "$@" 2>"$log" >/dev/null &
tpid=$!
sleep 0.05
pid="$(pgrep -P "$tpid" | head -1 || true)"
t0=$(date +%s.%N); last=0; peak=0
while kill -0 "$tpid" 2>/dev/null; do
  if [ -n "$pid" ] && [ -r "/proc/$pid/status" ]; then
    rss=$(awk '/VmRSS/ {print int($2/1024)}' "/proc/$pid/status" 2>/dev/null || echo 0)
    rss=${rss:-0}
    if [ "$rss" -gt "$peak" ]; then peak=$rss; fi
    if [ $((rss - last)) -gt 64 ] || [ $((last - rss)) -gt 64 ]; then
      printf '%6.1f s %6d MiB\n' "$(echo "$(date +%s.%N) - $t0" | bc)" "$rss"; last=$rss
    fi
  fi
  sleep "$period"
done
wait "$tpid" || true
grep -E "User time|System time|Elapsed|Maximum resident|Exit status" "$log"
rm -f "$log"
