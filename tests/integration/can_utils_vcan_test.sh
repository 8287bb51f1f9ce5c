#!/usr/bin/env bash
# can-utils on a real vcan0 (label `can`): the standard tools the project's CAN features are
# checked with work on this kernel's (or user-mode Linux's) SocketCAN.
#   1. frames sent with cansend come out of `candump -L` exactly (standard, extended, remote
#      with and without a DLC, empty, 8 data bytes);
#   2. a candump-format log played with canplayer reaches vcan0 in order, with its timing;
#   3. cangen bursts are received completely by a filtered candump.
here=$(cd "$(dirname "$0")" && pwd)
source "$here/lib.sh"
require_vcan
workdir

# start_dump FILE [FILTER]: candump -L in the background, returned once it demonstrably receives
# (a sync frame 7AA#5A sent every 0.2 s shows up; a fixed sleep is not enough on a loaded machine).
start_dump() {
  local file=$1 spec=$can_iface
  [[ -n ${2:-} ]] && spec="$can_iface,$2,7AA:7FF"
  timeout 60 candump -L "$spec" >"$file" &
  dump_pid=$!
  _bg_pids+=("$dump_pid")
  local i
  for i in $(seq 50); do
    cansend "$can_iface" 7AA#5A
    sleep 0.2
    grep -q ' 7AA#5A$' "$file" && return 0
  done
  fail "candump did not receive within 10 s"
}
# frames_of FILE: the frames after the sync frames, one per line
frames_of() { awk '$3 != "7AA#5A" {print $3}' "$1"; }
# wait_lines FILE N: until FILE has N frames after the sync frames (10 s), then stop candump
_have_lines() { test "$(frames_of "$1" | wc -l)" -ge "$2"; }
wait_lines() {
  wait_for 20 _have_lines "$1" "$2"
  local ok=$?
  kill "$dump_pid" 2>/dev/null
  wait "$dump_pid" 2>/dev/null
  return $ok
}

# 1. cansend -> candump -L
# (456#R3: candump writes a remote frame's DLC after the R; ahrs's candump writer does the same.)
frames=(123#DEADBEEF 1ABCDEF0#55 7FF#R 456#R3 000# 100#0011223344556677)
start_dump "$work/dump1.log"
for f in "${frames[@]}"; do cansend "$can_iface" "$f" || fail "cansend $f"; done
wait_lines "$work/dump1.log" ${#frames[@]} ||
  fail "candump did not see ${#frames[@]} frames within 20 s: $(cat "$work/dump1.log")"
got=$(frames_of "$work/dump1.log" | tr '\n' ' ')
want="${frames[*]} "
[[ $got == "$want" ]] || fail "candump saw '$got', sent '$want'"
awk -v i="$can_iface" '$2 != i || $1 !~ /^\([0-9]+\.[0-9][0-9][0-9][0-9][0-9][0-9]\)$/ { exit 1 }' \
  "$work/dump1.log" || fail "candump -L lines are not '(seconds.micro) $can_iface id#data'"
echo "ok 1: cansend -> candump -L, ${#frames[@]} frames"

# 2. canplayer of a log spanning 0.6 s; the log names another interface, mapped onto ours.
{
  echo "(1000.000000) can7 100#0102030405060708"
  echo "(1000.200000) can7 101#11"
  echo "(1000.400000) can7 12345678#2233"
  echo "(1000.600000) can7 102#"
} >"$work/play.log"
start_dump "$work/dump2.log"
timeout 10 canplayer -I "$work/play.log" "$can_iface=can7" || fail "canplayer failed"
wait_lines "$work/dump2.log" 4 || fail "candump did not see the 4 replayed frames: $(cat "$work/dump2.log")"
awk '$3 != "7AA#5A"' "$work/dump2.log" >"$work/dump2.frames"
got=$(frames_of "$work/dump2.log" | tr '\n' ' ')
[[ $got == "100#0102030405060708 101#11 12345678#2233 102# " ]] || fail "replayed frames: '$got'"
span=$(awk 'NR==1 {gsub(/[()]/, "", $1); a=$1} END {gsub(/[()]/, "", $1); printf "%.3f", $1 - a}' \
  "$work/dump2.frames")
awk -v s="$span" 'BEGIN { exit !(s >= 0.5 && s <= 2.0) }' ||
  fail "replay took $span s between first and last frame, the log spans 0.6 s"
echo "ok 2: canplayer -> vcan0, 4 frames in order, spread over $span s (log: 0.6 s)"

# 3. cangen burst on 0x7FF, 1 ms gap: a filtered candump receives every frame.
n=500
start_dump "$work/dump3.log" 7FF:7FF
timeout 20 cangen "$can_iface" -I 7FF -L 8 -D i -g 1 -n "$n" || fail "cangen failed"
wait_lines "$work/dump3.log" "$n" || fail "candump received $(grep -c ' 7FF#' "$work/dump3.log") of $n cangen frames"
count=$(grep -c ' 7FF#' "$work/dump3.log")
((count == n)) || fail "received $count of $n frames on 0x7FF"
echo "ok 3: cangen $n frames at 1 ms, all received by a filtered candump"
