#!/usr/bin/env bash
# Runs every cargo-fuzz target of classifier-core for SECS seconds each (default 30).
#
#   fuzz/run.sh [SECS] [TARGET...]
#
# Needs a nightly toolchain (`rustup toolchain install nightly`) and cargo-fuzz
# (`cargo install cargo-fuzz`). Without them it prints why it skips and exits 0, so CI on a
# machine with only the pinned stable toolchain stays green; with them, a crash fails the run
# (exit 1) and libFuzzer's reproducer is left in fuzz/artifacts/TARGET/. The corpus grows in
# fuzz/corpus/TARGET/ (ignored by git) from the committed seeds in fuzz/seeds/TARGET/.
set -u
cd "$(dirname "$0")"

secs="${1:-30}"
shift $(( $# > 0 ? 1 : 0 ))
targets=("$@")
if [ ${#targets[@]} -eq 0 ]; then
    targets=(library_decode classify_window window_stream)
fi

if ! cargo +nightly --version >/dev/null 2>&1; then
    echo "fuzz/run.sh: SKIP: no nightly toolchain (cargo-fuzz needs one: rustup toolchain install nightly)"
    exit 0
fi
if ! cargo +nightly fuzz --version >/dev/null 2>&1; then
    echo "fuzz/run.sh: SKIP: cargo-fuzz is not installed (cargo install cargo-fuzz)"
    exit 0
fi

# Inputs of classify_window are 16 KiB (4096 f32); the others need less.
max_len() {
    case "$1" in
        classify_window) echo 16384 ;;
        library_decode) echo 40000 ;;
        *) echo 8192 ;;
    esac
}

# FUZZ_FEATURES="a b": cargo features for the fuzz crate (none are defined today; the place to
# add a switch that steers around a reported, not yet fixed bug so a run can look past it).
features=()
[ -n "${FUZZ_FEATURES:-}" ] && features=(--features "$FUZZ_FEATURES")

failed=()
for t in "${targets[@]}"; do
    echo "fuzz/run.sh: $t for ${secs}s"
    mkdir -p "corpus/$t"
    seeds=()
    [ -d "seeds/$t" ] && seeds=("seeds/$t")
    if ! cargo +nightly fuzz run "${features[@]}" "$t" "corpus/$t" "${seeds[@]}" -- \
        -max_total_time="$secs" -max_len="$(max_len "$t")" -print_final_stats=1; then
        failed+=("$t")
    fi
done

if [ ${#failed[@]} -gt 0 ]; then
    echo "fuzz/run.sh: FAILED: ${failed[*]} (reproducers in fuzz/artifacts/)"
    exit 1
fi
echo "fuzz/run.sh: all targets ran ${secs}s without a crash"
