# Shared helpers for the shell tests of tests/integration (sourced, not run).
#   fail MSG...          print and exit 1
#   skip MSG...          print and exit 77 (CTest SKIP_RETURN_CODE)
#   require_vcan         vcan0 must exist and be up; a skip outside the CAN runner, a failure inside
#   wait_for SECONDS CMD...   run CMD every 0.1 s until it succeeds; fail after SECONDS
#   workdir              a fresh temporary directory, removed at exit, in $work
# Every background process a test starts goes through `bg_start`, which records its pid, and all
# of them are ended at exit.

set -uo pipefail

can_iface=${AHRS_TEST_CAN_IFACE:-vcan0}
_bg_pids=()

fail() {
  echo "FAIL: $*" >&2
  exit 1
}

skip() {
  echo "SKIP: $*" >&2
  exit 77
}

require_vcan() {
  if ! ip link show dev "$can_iface" >/dev/null 2>&1; then
    if [[ ${AHRS_VCAN_REQUIRED:-0} == 1 ]]; then
      fail "$can_iface is missing although the CAN runner set it up"
    fi
    skip "$can_iface is missing: this kernel has no vcan; the CTest test can_tests_on_vcan runs" \
         "this test inside user-mode Linux"
  fi
  ip link show dev "$can_iface" | grep -q '[<,]UP[,>]' || fail "$can_iface exists but is down"
}

wait_for() {
  local limit=$1
  shift
  local deadline=$((SECONDS + limit))
  until "$@"; do
    ((SECONDS < deadline)) || return 1
    sleep 0.1
  done
}

bg_start() {
  "$@" &
  _bg_pids+=($!)
}

_cleanup() {
  local p
  for p in "${_bg_pids[@]}"; do
    kill "$p" 2>/dev/null
  done
  for p in "${_bg_pids[@]}"; do
    wait "$p" 2>/dev/null
  done
  [[ -n ${work:-} && -d $work ]] && rm -rf "$work"
}
trap _cleanup EXIT

workdir() {
  work=$(mktemp -d "${TMPDIR:-/tmp}/ahrs-it.XXXXXX") || fail "mktemp"
}
