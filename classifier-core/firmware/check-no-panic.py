#!/usr/bin/env python3
"""Fails if the firmware ELF can reach a panic.

Every branch to a panic entry point (core::panicking::*, panic_bounds_check, panic_fmt,
slice_index_*, slice_start/end_index_*, str slicing errors, unwrap/expect/assert failures) is
traced back through the inlining chain in the debug info (`addr2line -i`) to the first frame
outside `core`. A call site is allowed only if that frame is in ALLOWED below, with the reason it
cannot panic and why the check cannot be made to see that. Anything else fails, naming the chain.

Usage: check-no-panic.py [ELF]   (default: the ELF that qemu.sh built last)
Needs llvm-objdump (rustup component llvm-tools, or on PATH) and addr2line (binutils).
"""
import os
import re
import shutil
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
DEFAULT_ELF = os.path.join(
    HERE, "../../target/firmware/thumbv7em-none-eabihf/release/classifier-firmware")

PANIC = re.compile(
    r"core::panicking::|panic_bounds_check|panic_fmt|panic_const|slice_index|"
    r"slice_start_index|slice_end_index|slice_error_fail|unwrap_failed|expect_failed|"
    r"assert_failed|rust_begin_unwind|len_mismatch_fail")

# (first frame outside core, reason). Keep this list short and every reason checkable; today it
# is empty.
ALLOWED = []


def tool(name):
    sysroot = subprocess.run(["rustc", "--print", "sysroot"], capture_output=True, text=True,
                             cwd=HERE).stdout.strip()
    host = "x86_64-unknown-linux-gnu"
    candidate = os.path.join(sysroot, "lib/rustlib", host, "bin", name)
    if os.path.exists(candidate):
        return candidate
    found = shutil.which(name)
    if not found:
        sys.exit(f"check-no-panic: {name} not found (rustup component add llvm-tools)")
    return found


def main():
    elf = sys.argv[1] if len(sys.argv) > 1 else DEFAULT_ELF
    if not os.path.exists(elf):
        sys.exit(f"check-no-panic: {elf} does not exist (run qemu.sh first)")
    dis = subprocess.run([tool("llvm-objdump"), "-d", "-C", "--no-show-raw-insn", elf],
                         capture_output=True, text=True, check=True).stdout
    func = None
    sites = []  # (address, caller symbol, panic symbol)
    for line in dis.splitlines():
        m = re.match(r"^[0-9a-f]+ <(.*)>:$", line)
        if m:
            func = m.group(1)
            continue
        m = re.match(r"^\s*([0-9a-f]+):\s+(b|bl|blx|b\.w|beq\.w|bne\.w|b\w\w(\.w)?)\s+"
                     r"0x[0-9a-f]+ <([^+>]*)", line)
        if m and func and PANIC.search(m.group(4)) and not PANIC.search(func):
            sites.append((m.group(1), func, m.group(4)))
    if not sites:
        print(f"check-no-panic: OK, no call to a panic entry point in {os.path.basename(elf)}")
        return
    if "debug_info" not in subprocess.run([tool("llvm-objdump"), "-h", elf],
                                          capture_output=True, text=True).stdout:
        sys.exit("check-no-panic: the ELF has no debug info to trace call sites (profile debug)")
    failures, allowed = [], {}
    for addr, func, target in sites:
        frames = subprocess.run(["addr2line", "-i", "-f", "-C", "-e", elf, "0x" + addr],
                                capture_output=True, text=True, check=True).stdout.splitlines()
        names = frames[0::2]
        outside = next((n for n in names if not n.startswith(("core::", "<core::"))), "?")
        reason = next((r for frame, r in ALLOWED if outside.startswith(frame)), None)
        if reason:
            allowed.setdefault(outside, (reason, []))[1].append(f"{target} at 0x{addr}")
        else:
            chain = " <- ".join(names)
            failures.append(f"  0x{addr} in {func}: {target}\n    inlined from: {chain}")
    for frame, (reason, where) in allowed.items():
        print(f"check-no-panic: allowed in {frame} ({', '.join(where)}): {reason}")
    if failures:
        print("check-no-panic: FAILED, panic paths linked into the firmware:", file=sys.stderr)
        print("\n".join(failures), file=sys.stderr)
        sys.exit(1)
    print("check-no-panic: OK, every panic call site is on the allow-list")


if __name__ == "__main__":
    main()
