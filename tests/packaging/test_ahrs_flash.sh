#!/usr/bin/env bash
# ahrs-flash (packaging/ahrs-flash) runs each route's real tool with the right arguments, and
# fails clearly on a bad command line. No board is attached here, so each real tool must get as
# far as looking for its probe or device: that proves the arguments and config files are right.
#   test_ahrs_flash.sh AHRS_FLASH MAN_PAGE
set -uo pipefail
flash=$1 man=$2
failures=0 checks=0
images=$(mktemp -d)
trap 'rm -rf "$images"' EXIT
printf 'ELF' >"$images/ahrs-fw.elf"
printf 'BIN' >"$images/ahrs-fw.bin"

check() {  # check "what" EXPECTED_RC_REGEX "pattern in output" CMD...
  local what=$1 want_rc=$2 pattern=$3 out rc
  shift 3
  out=$(timeout -s KILL 30 "$@" 2>&1)
  rc=$?
  checks=$((checks + 1))
  if [[ ! $rc =~ ^($want_rc)$ ]] || ! grep -qE -- "$pattern" <<<"$out"; then
    echo "FAIL: $what: exit $rc (want $want_rc), output:"
    sed 's/^/    /' <<<"$out" | head -20
    echo "  wanted /$pattern/"
    failures=$((failures + 1))
  fi
}

f=("$flash" --image-dir "$images")
check "openocd route" 0 \
  "^openocd -f interface/stlink.cfg -f target/stm32f4x.cfg -c program $images/ahrs-fw.elf verify reset exit$" \
  "${f[@]}" --dry-run openocd
check "openocd, other probe" 0 "^openocd -f interface/cmsis-dap.cfg " \
  "${f[@]}" --dry-run openocd interface/cmsis-dap.cfg
check "st-flash route" 0 "^st-flash --reset write $images/ahrs-fw.bin 0x08000000$" \
  "${f[@]}" --dry-run st-flash
check "uart route" 0 "^stm32flash -b 115200 -w $images/ahrs-fw.bin -v -g 0x08000000 /dev/ttyUSB0$" \
  "${f[@]}" --dry-run uart /dev/ttyUSB0
check "uart route, baud" 0 "^stm32flash -b 57600 " "${f[@]}" --dry-run uart /dev/ttyUSB0 57600

# The real tools, without hardware: each must reach the point of looking for the probe/device.
if command -v openocd >/dev/null; then
  check "real openocd: configs found, no probe" 1 "open failed|No device found|unable to open" \
    "${f[@]}" openocd
fi
if command -v st-flash >/dev/null; then
  check "real st-flash: no ST-Link" '[1-9][0-9]*' "Couldn't find any ST-Link" "${f[@]}" st-flash
fi
check "uart on something that is not a serial device" 2 "is not a serial device" \
  "${f[@]}" uart "$images/ahrs-fw.bin"

check "no method" 2 "^usage: ahrs-flash" "$flash"
check "unknown method" 2 "unknown method 'jtag'" "${f[@]}" jtag
check "unknown option" 2 "unknown option --force" "$flash" --force st-flash
check "missing image" 2 "no firmware image $images/none/ahrs-fw.bin" \
  "$flash" --image-dir "$images/none" st-flash
check "bad baud" 2 "baud rate 'fast' is not a number" "${f[@]}" uart /dev/ttyUSB0 fast
check "uart without device" 2 "uart needs the serial device" "${f[@]}" uart

# The man page names every method and option of the usage.
for word in openocd st-flash uart --image-dir --dry-run --help; do
  checks=$((checks + 1))
  if ! sed 's/\\-/-/g' "$man" | grep -qw -- "$word"; then
    echo "FAIL: ahrs-flash(1) does not mention $word"
    failures=$((failures + 1))
  fi
done

if ((failures)); then
  echo "$failures of $checks ahrs-flash checks failed"
  exit 1
fi
echo "ahrs-flash: $checks checks passed"
