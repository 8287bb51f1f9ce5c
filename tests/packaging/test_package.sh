#!/usr/bin/env bash
# A Debian package of the project, as a user gets it:
#   test_package.sh ahrs DIR VERSION           the host package DIR/ahrs_VERSION_*.deb (any
#                                              architecture whose programs run here: natively or
#                                              through binfmt + qemu-user)
#   test_package.sh ahrs-firmware DIR VERSION  the firmware package DIR/ahrs-firmware_VERSION_all.deb
# Checks the control fields (runtime-library dependencies only), the contents, lintian (errors
# and warnings fail; the package's own overrides are its waivers), then installs it with
# `dpkg --root` into a scratch root (maintainer scripts run chrootless, with DPKG_ROOT) whose
# dpkg database is a copy of this machine's, so dependencies are checked against what is
# installed here. There: the installed programs run, the unit names the installed binary and
# passes `systemd-analyze verify`, the user and directories exist; removal leaves only the
# conffile, purge nothing.
set -uo pipefail
package=$1 dir=$2 version=$3
debs=("$dir/${package}_${version}"_*.deb)
deb=${debs[0]}
failures=0 checks=0
fail() {
  echo "FAIL: $*"
  failures=$((failures + 1))
}
ok() {  # ok "what" CONDITION-COMMAND...
  local what=$1
  shift
  checks=$((checks + 1))
  "$@" || fail "$what"
}

[[ ${#debs[@]} == 1 && -r $deb ]] || {
  echo "FAIL: no package $deb (ctest -L package in the build tree makes it)"
  exit 1
}
field() { dpkg-deb -f "$deb" "$1"; }
arch=$(field Architecture)
echo "$(basename "$deb"): $(stat -c %s "$deb") bytes, Installed-Size $(field Installed-Size) KiB"
echo "Depends: $(field Depends)"
ok "Package is $package" test "$(field Package)" = "$package"
ok "Version is $version" test "$(field Version)" = "$version"

# Runtime libraries only: every alternative of every dependency is a library package.
while read -r dep; do
  [[ -z $dep ]] && continue
  name=${dep%% *}
  name=${name%%:*}
  checks=$((checks + 1))
  [[ $name =~ ^(lib[a-z0-9.+-]+|zlib1g)$ && $name != *-dev ]] ||
    fail "dependency '$dep' is not a runtime library"
done < <(field Depends | tr ',|' '\n\n' | sed 's/^ *//')

contents=$(dpkg-deb -c "$deb" | awk '{print $6}' | sed 's|^\./|/|')
if [[ $package == ahrs ]]; then
  want=(/usr/bin/ahrs /usr/lib/systemd/system/ahrs.service /usr/lib/sysusers.d/ahrs.conf
    /usr/lib/tmpfiles.d/ahrs.conf /etc/ahrs/ahrs.toml /usr/share/man/man1/ahrs.1.gz
    /usr/share/bash-completion/completions/ahrs /usr/share/ahrs/plot_attitude.py
    /usr/share/doc/ahrs/copyright /usr/share/doc/ahrs/changelog.gz /usr/share/doc/ahrs/host.md)
  ok "Depends names the C++ runtime" grep -q libstdc++6 <<<"$(field Depends)"
else
  want=(/usr/bin/ahrs-flash /usr/share/man/man1/ahrs-flash.1.gz
    /usr/share/ahrs-firmware/ahrs-fw.{elf,bin,hex,map,size.txt}
    /usr/share/doc/ahrs-firmware/copyright /usr/share/doc/ahrs-firmware/changelog.gz)
  ok "Architecture all" test "$arch" = all
fi
for path in "${want[@]}"; do
  checks=$((checks + 1))
  grep -qxF "$path" <<<"$contents" || fail "the package lacks $path"
done
conffiles=$(dpkg-deb --ctrl-tarfile "$deb" | tar -xO ./conffiles 2>/dev/null)
if [[ $package == ahrs ]]; then
  ok "/etc/ahrs/ahrs.toml is the one conffile" test "$conffiles" = /etc/ahrs/ahrs.toml
fi

# lintian: errors and warnings fail the test; info tags are shown. The waivers are the
# package's own overrides (/usr/share/lintian/overrides/<package>, each with its reason).
if command -v lintian >/dev/null; then
  checks=$((checks + 1))
  if ! lintian --fail-on error,warning --display-info "$deb"; then
    fail "lintian"
  fi
  waivers=$(dpkg-deb --fsys-tarfile "$deb" |
    tar -xO "./usr/share/lintian/overrides/$package" 2>/dev/null | grep -c "^$package:")
  echo "lintian: clean, with ${waivers:-0} waivers"
else
  fail "lintian is not installed (scripts/setup --package)"
fi

# --- install into a scratch root ---------------------------------------------------------------
root=$(mktemp -d)
trap 'rm -rf "$root"' EXIT
admin=$root/var/lib/dpkg
mkdir -p "$admin"/{info,updates,triggers} "$root/etc"
cp /var/lib/dpkg/status "$admin/status"
cp /var/lib/dpkg/arch "$admin/arch" 2>/dev/null || true
touch "$admin/available"
# Empty file lists: dpkg wants one per installed package, and none of their files are here.
for list in /var/lib/dpkg/info/*.list; do : >"$admin/info/${list##*/}"; done
# The account files, as on a fresh system (root, and the group the service user joins).
printf 'root:x:0:0:root:/root:/bin/bash\n' >"$root/etc/passwd"
printf 'root:x:0:\ndialout:x:20:\n' >"$root/etc/group"
printf 'root:*:19000:0:99999:7:::\n' >"$root/etc/shadow"
printf 'root:*::\ndialout:*::\n' >"$root/etc/gshadow"
for f in passwd group shadow gshadow; do cp "$root/etc/$f" "$root/etc/$f-"; done
: >"$root/etc/.pwd.lock"
mkdir -p "$root/var/log"
# systemd's own units, for systemd-analyze verify in the root (the unit's dependencies).
mkdir -p "$root/usr/lib/systemd"
cp -a /usr/lib/systemd/system "$root/usr/lib/systemd/"
snapshot() { (cd "$root" && find . -path ./var/lib/dpkg -prune -o -print | sort); }
before=$(snapshot)
dpkg_root=(dpkg --root="$root" --force-script-chrootless --log=/dev/null)

checks=$((checks + 1))
if ! "${dpkg_root[@]}" -i "$deb"; then
  fail "dpkg --root -i $deb"
  echo "$failures of $checks package checks failed"
  exit 1
fi

if [[ $package == ahrs ]]; then
  bin=$root/usr/bin/ahrs
  ok "ahrs version prints $version" test "$("$bin" version)" = "ahrs $version"
  help=$("$bin" --help)
  ok "ahrs --help runs from the installed path" grep -q '^Subcommands:' <<<"$help"
  unit=$root/usr/lib/systemd/system/ahrs.service
  exec_start=$(sed -n 's/^ExecStart=//p' "$unit")
  echo "ExecStart=$exec_start"
  ok "the unit runs the installed binary" test "${exec_start%% *}" = /usr/bin/ahrs
  ok "the unit's --config is the installed conffile" \
    grep -q -- "--config /etc/ahrs/ahrs.toml$" <<<"$exec_start"
  checks=$((checks + 1))
  systemd-analyze verify --root="$root" --man=no ahrs.service || fail "systemd-analyze verify"
  ok "user ahrs created" grep -q '^ahrs:' "$root/etc/passwd"
  ok "ahrs is in dialout" grep -qE '^dialout:[^:]*:20:(.*,)?ahrs(,|$)' "$root/etc/group"
  uid=$(awk -F: '$1 == "ahrs" {print $3}' "$root/etc/passwd")
  ok "/var/log/ahrs owned by ahrs, mode 750" \
    test "$(stat -c '%u %a' "$root/var/log/ahrs" 2>/dev/null)" = "$uid 750"
  echo "# changed by the operator" >>"$root/etc/ahrs/ahrs.toml"
  leftover_allowed=$'./etc/ahrs\n./etc/ahrs/ahrs.toml'
else
  export AHRS_FIRMWARE_DIR=$root/usr/share/ahrs-firmware
  ok "ahrs-flash runs from the installed path" \
    grep -qx "st-flash --reset write $AHRS_FIRMWARE_DIR/ahrs-fw.bin 0x08000000" \
    <<<"$("$root/usr/bin/ahrs-flash" --dry-run st-flash)"
  ok "the installed ELF is an ARM image" \
    grep -q 'ELF 32-bit LSB executable, ARM' <<<"$(file "$AHRS_FIRMWARE_DIR/ahrs-fw.elf")"
  leftover_allowed=""
fi

checks=$((checks + 1))
"${dpkg_root[@]}" -r "$package" || fail "dpkg --root -r $package"
left=$(comm -13 <(echo "$before") <(snapshot))
checks=$((checks + 1))
[[ $left == "$leftover_allowed" ]] || fail "after removal, left behind: $(echo $left)"
if [[ $package == ahrs ]]; then
  ok "the operator's conffile kept" grep -q "changed by the operator" "$root/etc/ahrs/ahrs.toml"
fi
checks=$((checks + 1))
"${dpkg_root[@]}" -P "$package" || fail "dpkg --root -P $package"
left=$(comm -13 <(echo "$before") <(snapshot))
checks=$((checks + 1))
[[ -z $left ]] || fail "after purge, left behind: $(echo $left)"

if ((failures)); then
  echo "$failures of $checks package checks failed"
  exit 1
fi
echo "$(basename "$deb"): $checks checks passed"
