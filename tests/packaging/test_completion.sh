#!/usr/bin/env bash
# The bash completion (packaging/completion/ahrs) offers what the program accepts: it is sourced
# into this shell and asked as bash would ask it (COMP_WORDS, COMP_CWORD, then _ahrs), for the
# subcommands, the options of a subcommand, the choices of an option and files.
#   test_completion.sh AHRS_BINARY COMPLETION_FILE
set -uo pipefail
ahrs=$1
# shellcheck source=/dev/null
source "$2"
failures=0 checks=0

# complete WORD... : what _ahrs offers for the command line "ahrs WORD...", the last word being
# the one under the cursor (may be empty), one per line, sorted.
complete_line() {
  COMP_WORDS=("$ahrs" "$@")
  COMP_CWORD=$((${#COMP_WORDS[@]} - 1))
  _ahrs
  printf '%s\n' "${COMPREPLY[@]}" | sed '/^$/d' | sort
}

expect() {  # expect "description" "expected words" WORD...
  local what=$1 want got
  want=$(tr ' ' '\n' <<<"$2" | sed '/^$/d' | sort)
  shift 2
  got=$(complete_line "$@")
  checks=$((checks + 1))
  if [[ $got != "$want" ]]; then
    echo "FAIL: $what: 'ahrs $*<TAB>'"
    echo "  expected: $(echo $want)"
    echo "  got:      $(echo $got)"
    failures=$((failures + 1))
  fi
}

# Option names as --help lists them, read here independently of the completion (awk).
help_options() {
  "$ahrs" "$@" --help | awk '/^Options:/{o=1;next} /^[^ ]/{o=0} o && /^  -/{print $1}' |
    tr ',' '\n' | sort -u | tr '\n' ' '
}

expect "subcommands" "version run record replay estimate eval plot calibrate board" ""
expect "subcommand prefix" "record replay" re
expect "nested subcommands" "accel mag gyro show record" calibrate ""
expect "every option of replay" "$(help_options replay)" replay -
expect "every option of calibrate gyro" "$(help_options calibrate gyro)" calibrate gyro -
expect "option prefix" "--filter" run --fil
expect "option prefix, nested" "--max-accel-mag-p2p --max-p2p --max-variance" calibrate gyro --max
expect "choices of --filter" "mekf paper gyro" replay --filter ""
expect "choices of --frame" "ned enu" run --frame ""
expect "choices of --udp-format, prefix" "binary" run --udp-format b
expect "short option of a nested flag" "-j" eval -j
expect "network interfaces for --can" "lo" run --can l
expect "no value after a flag" "$(help_options run | tr ' ' '\n' | grep '^--st' | tr '\n' ' ')" \
  run --wait --st

dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
touch "$dir/flight.log" "$dir/board.toml"
expect "files for the log of replay" "$dir/flight.log" replay "$dir/fl"
expect "files for --calibration" "$dir/board.toml" replay --calibration "$dir/bo"

if ((failures)); then
  echo "$failures of $checks completion checks failed"
  exit 1
fi
echo "bash completion: $checks checks passed"
