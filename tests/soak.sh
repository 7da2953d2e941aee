#!/usr/bin/env bash
# Soak test (not in CI): runs sim-publisher stream -> classifier run -> inspector --plain for
# MINUTES minutes in a private iceoryx2 domain, prints each process's RSS every 10 s, then stops
# them with SIGTERM and prints the final accounting (publisher, classifier and inspector summaries)
# and any iceoryx2 files left behind.
#
# Usage: tests/soak.sh MINUTES [RATE]   (RATE: multiples of real time, default 100)
set -euo pipefail
minutes=${1:?usage: tests/soak.sh MINUTES [RATE]}
rate=${2:-100}
[[ $minutes =~ ^[0-9]+$ ]] && (( minutes > 0 )) || { echo "soak.sh: MINUTES must be a positive integer" >&2; exit 2; }
cd "$(dirname "$0")/.."
cargo build --release -q -p sim-publisher -p classifier-node -p inspector --bins
bin=target/release
prefix="iox2_soak$$_"
export LATERAL_LINE_IOX2_PREFIX=$prefix
ns="lateral-line/soak-$$"
dir=$(mktemp -d)
trap 'kill -TERM $ip $cp $pp 2>/dev/null || true; rm -rf "$dir"' EXIT

"$bin/inspector" --plain --services "$ns" >"$dir/inspector.out" 2>"$dir/inspector.err" & ip=$!
sleep 0.5
"$bin/classifier" run --quiet --services "$ns" >"$dir/classifier.out" 2>&1 & cp=$!
sleep 1
"$bin/sim-publisher" stream --quiet --rate "$rate" --services "$ns" >"$dir/publisher.out" 2>&1 & pp=$!

rss_kib() { awk '/^VmRSS:/ { print $2 }' "/proc/$1/status" 2>/dev/null || echo "-"; }
printf '%8s %14s %14s %14s\n' "t_s" "publisher_KiB" "classifier_KiB" "inspector_KiB"
end=$(( $(date +%s) + minutes * 60 ))
t0=$(date +%s)
while (( $(date +%s) < end )); do
  printf '%8d %14s %14s %14s\n' "$(( $(date +%s) - t0 ))" "$(rss_kib $pp)" "$(rss_kib $cp)" "$(rss_kib $ip)"
  sleep 10
done

kill -TERM "$pp"; wait "$pp" || true
sleep 2
kill -TERM "$cp"; wait "$cp" || true
kill -TERM "$ip"; wait "$ip" || true
echo "--- accounting"
echo "publisher:  $(grep '^sent' "$dir/publisher.out")"
echo "classifier: $(grep '^published' "$dir/classifier.out")"
echo "inspector:  $(grep '^summary' "$dir/inspector.out")"
left=$(ls /dev/shm /tmp/iceoryx2 2>/dev/null | grep "^$prefix" | grep -v 'global_mgmt$' || true)
echo "iceoryx2 files left: ${left:-none}"
rm -f /dev/shm/"$prefix"*global_mgmt
