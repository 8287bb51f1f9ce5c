#!/usr/bin/env bash
# can-utils on a real vcan0 (label `can`): the standard tools the project's CAN features are
# checked with work on this kernel's (or user-mode Linux's) SocketCAN.
#   1. frames sent with cansend come out of `candump -L` exactly (standard, extended, remote,
#      empty, 8 data bytes);
#   2. a candump-format log played with canplayer reaches vcan0 in order, with its timing;
#   3. cangen bursts are received completely by a filtered candump.
here=$(cd "$(dirname "$0")" && pwd)
source "$here/lib.sh"
require_vcan
workdir

# 1. cansend -> candump -L
frames=(123#DEADBEEF 1ABCDEF0#55 7FF#R 000# 100#0011223344556677)
timeout 10 candump -L -n ${#frames[@]} "$can_iface" >"$work/dump1.log" &
dump_pid=$!
sleep 0.3
for f in "${frames[@]}"; do cansend "$can_iface" "$f" || fail "cansend $f"; done
wait "$dump_pid" || fail "candump did not see ${#frames[@]} frames within 10 s: $(cat "$work/dump1.log")"
got=$(awk '{print $3}' "$work/dump1.log" | tr '\n' ' ')
want="${frames[*]} "
[[ $got == "$want" ]] || fail "candump saw '$got', sent '$want'"
awk -v i="$can_iface" '$2 != i || $1 !~ /^\([0-9]+\.[0-9][0-9][0-9][0-9][0-9][0-9]\)$/ { exit 1 }' "$work/dump1.log" ||
  fail "candump -L lines are not '(seconds.micro) $can_iface id#data': $(cat "$work/dump1.log")"
echo "ok 1: cansend -> candump -L, ${#frames[@]} frames"

# 2. canplayer of a log spanning 0.6 s; the log names another interface, mapped onto ours.
{
  echo "(1000.000000) can7 100#0102030405060708"
  echo "(1000.200000) can7 101#11"
  echo "(1000.400000) can7 12345678#2233"
  echo "(1000.600000) can7 102#"
} >"$work/play.log"
timeout 10 candump -L -n 4 "$can_iface" >"$work/dump2.log" &
dump_pid=$!
sleep 0.3
t0=$(date +%s.%N)
timeout 10 canplayer -I "$work/play.log" "$can_iface=can7" || fail "canplayer failed"
t1=$(date +%s.%N)
wait "$dump_pid" || fail "candump did not see the 4 replayed frames: $(cat "$work/dump2.log")"
got=$(awk '{print $3}' "$work/dump2.log" | tr '\n' ' ')
[[ $got == "100#0102030405060708 101#11 12345678#2233 102# " ]] || fail "replayed frames: '$got'"
span=$(awk 'NR==1 {gsub(/[()]/, "", $1); a=$1} END {gsub(/[()]/, "", $1); printf "%.3f", $1 - a}' \
  "$work/dump2.log")
awk -v s="$span" 'BEGIN { exit !(s >= 0.5 && s <= 2.0) }' ||
  fail "replay took $span s between first and last frame, the log spans 0.6 s"
echo "ok 2: canplayer -> vcan0, 4 frames in order, spread over $span s (log: 0.6 s)"

# 3. cangen burst on 0x7FF, 1 ms gap: a filtered candump receives every frame.
n=500
timeout 20 candump -L -n "$n" "$can_iface,7FF:7FF" >"$work/dump3.log" &
dump_pid=$!
sleep 0.3
timeout 20 cangen "$can_iface" -I 7FF -L 8 -D i -g 1 -n "$n" || fail "cangen failed"
wait "$dump_pid" || fail "candump received $(wc -l <"$work/dump3.log") of $n cangen frames"
count=$(grep -c ' 7FF#' "$work/dump3.log")
((count == n)) || fail "received $count of $n frames on 0x7FF"
echo "ok 3: cangen $n frames at 1 ms, all received by a filtered candump"
