#!/usr/bin/env bash
# Classifies CSV windows on an emulated Cortex-M4F and prints what `classifier file` prints.
#
#   qemu.sh [--library paper|enhanced|field|FILE] FILE.csv...   the lines of `classifier file`
#   qemu.sh --bits [--library L] FILE.csv...    each line followed by `bits NAME ...` (exact f32 bits)
#   qemu.sh --bench [--library L] [FILE.csv...] one JSON line of costs on the streaming path
#                                               (default windows: windows/*.csv)
#   qemu.sh --array [--bits|--bench] [--library FILE] FILE.csv...
#                                               the same for the array classifier: the lines of
#                                               `classifier file --array` (default library: the
#                                               embedded lateral line; bench windows:
#                                               windows/array/*.csv)
#
# Builds the firmware of this directory with the library and the windows embedded (build.rs),
# then runs it under `qemu-system-arm -M mps2-an386` with semihosting. Without --library both
# this and `classifier file` use classifier-core's `default_library::DEFAULT` (with --array, the
# array library `classifier file --array` embeds). FIRMWARE_MEMORY picks the memory layout
# (memory/*.x; default mps2-an386). Exit status: 0 if every window was classified, 1 if one was
# not (its error is on stderr), 2 for bad arguments.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)

die() { echo "qemu.sh: $*" >&2; exit 2; }
abs() { case "$1" in /*) printf '%s' "$1" ;; *) printf '%s/%s' "$PWD" "$1" ;; esac; }

mode=text
array=0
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
    --array) array=1; shift ;;
    -h|--help) sed -n '2,19p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    --) shift; files+=("$@"); break ;;
    -*) die "unknown option $1 (see --help)" ;;
    *) files+=("$1"); shift ;;
  esac
done
if [ "$mode" = bench ]; then
  # Relative to this directory, so the window names the image embeds (and so its flash figure)
  # do not depend on where the repository is checked out.
  if [ ${#files[@]} -eq 0 ]; then
    if [ "$array" = 1 ]; then files=("$here"/windows/array/*.csv); else files=("$here"/windows/*.csv); fi
    relative_to="$here/"
  fi
fi
[ ${#files[@]} -gt 0 ] || die "no CSV files given (see --help)"
case "$array:$library" in
  *:|0:paper|0:enhanced|0:field) ;;
  1:paper|1:enhanced|1:field) die "--array needs an array library file, not $library" ;;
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
# Array windows are 160 KiB each: with the library they overflow the STM32F4's 1 MiB of flash, so
# the array image runs on the board's full 4 MiB (the bench's figures, without the windows, are
# what must fit the part; `FIRMWARE_ARRAY=1 FIRMWARE_MEMORY=stm32f4 cargo build --release` links
# it for the part without windows).
if [ "$array" = 1 ]; then export FIRMWARE_MEMORY=${FIRMWARE_MEMORY:-mps2-an386-full}; fi
env FIRMWARE_WINDOWS="$list" FIRMWARE_MODE="$mode" FIRMWARE_ARRAY="$array" \
  ${library:+FIRMWARE_LIBRARY="$library"} cargo build --release --quiet
elf="$target/thumbv7em-none-eabihf/release/classifier-firmware"
icount=()
[ "$mode" = bench ] && icount=(-icount shift=0,align=off,sleep=off)
exec timeout 600 qemu-system-arm -M mps2-an386 -cpu cortex-m4 "${icount[@]}" \
  -display none -monitor none -serial none \
  -semihosting-config enable=on,target=native -kernel "$elf"
