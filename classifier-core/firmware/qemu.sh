#!/usr/bin/env bash
# Classifies CSV windows on an emulated Cortex-M4F and prints what `classifier file` prints.
#
#   qemu.sh [--library paper|enhanced|field|FILE] FILE.csv...   the lines of `classifier file`
#   qemu.sh --bits [--library L] FILE.csv...    each line followed by `bits NAME ...` (exact f32 bits)
#   qemu.sh --bench [--library L] [FILE.csv...] one JSON line of costs on the streaming path
#                                               (default windows: windows/*.csv)
#
# Builds the firmware of this directory with the library and the windows embedded (build.rs),
# then runs it under `qemu-system-arm -M mps2-an386` with semihosting. Without --library both
# this and `classifier file` use classifier-core's `default_library::DEFAULT`. Exit status: 0 if
# every window was classified, 1 if one was not (its error is on stderr), 2 for bad arguments.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)

die() { echo "qemu.sh: $*" >&2; exit 2; }
abs() { case "$1" in /*) printf '%s' "$1" ;; *) printf '%s/%s' "$PWD" "$1" ;; esac; }

mode=text
library=
files=()
relative_to=
while [ $# -gt 0 ]; do
  case "$1" in
    --library) [ $# -ge 2 ] || die "--library needs a value (paper, enhanced, field or a file)"
               library=$2; shift 2 ;;
    --library=*) library=${1#--library=}; shift ;;
    --bits) mode=bits; shift ;;
    --bench) mode=bench; shift ;;
    -h|--help) sed -n '2,12p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    --) shift; files+=("$@"); break ;;
    -*) die "unknown option $1 (see --help)" ;;
    *) files+=("$1"); shift ;;
  esac
done
if [ "$mode" = bench ]; then
  # Relative to this directory, so the window names the image embeds (and so its flash figure)
  # do not depend on where the repository is checked out.
  [ ${#files[@]} -gt 0 ] || { files=("$here"/windows/*.csv); relative_to="$here/"; }
fi
[ ${#files[@]} -gt 0 ] || die "no CSV files given (see --help)"
case "$library" in
  ''|paper|enhanced|field) ;;
  *) [ -f "$library" ] || die "library file $library does not exist"; library=$(abs "$library") ;;
esac
command -v qemu-system-arm >/dev/null || die "qemu-system-arm not found (apt-get install qemu-system-arm)"

target="$here/../../target/firmware"
mkdir -p "$target"
# One build and run at a time: the ELF and the window list are shared.
exec 9>"$target/qemu.lock"
flock 9
list="$target/qemu-windows.txt"
: > "$list"
for f in "${files[@]}"; do
  printf '%s\t%s\n' "$(abs "$f")" "${f#"$relative_to"}" >> "$list"
done

cd "$here"
env FIRMWARE_WINDOWS="$list" FIRMWARE_MODE="$mode" ${library:+FIRMWARE_LIBRARY="$library"} \
  cargo build --release --quiet
elf="$target/thumbv7em-none-eabihf/release/classifier-firmware"
icount=()
[ "$mode" = bench ] && icount=(-icount shift=0,align=off,sleep=off)
exec timeout 600 qemu-system-arm -M mps2-an386 -cpu cortex-m4 "${icount[@]}" \
  -display none -monitor none -serial none \
  -semihosting-config enable=on,target=native -kernel "$elf"
