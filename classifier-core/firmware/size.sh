#!/bin/sh
# Builds the firmware-style binary for thumbv7em-none-eabihf and prints its section sizes.
# Flash = .vector_table + .text + .rodata (+ .data); RAM = .bss + .data + stack (the deepest
# frame chain is estimated from the disassembly: the largest `sub sp` per function on the path).
set -eu
cd "$(dirname "$0")"
cargo build --release --quiet
elf=../../target/firmware/thumbv7em-none-eabihf/release/classifier-firmware-size
llvm-size -A "$elf" 2>/dev/null || size -A "$elf"
