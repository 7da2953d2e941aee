#!/usr/bin/env python3
"""Times ``lateral_line.classify`` on a batch of windows against its two peers, in one run,
and prints one JSON object.

- ``batch``: ``classify(batch, library=L)``, all cores (rayon, no GIL), per window;
- ``single_core``: ``classify(batch, library=L, threads=1)``: the same call on the calling
  thread only, which is a plain loop over the Rust ``classify_window_with`` (one spectrum
  scratch, float32 rows classified in place): the single-core rate of the Rust classifier;
- ``numpy_peer``: ``classifier-core/benches/numpy_peer.py`` (NumPy FFT, SciPy ``curve_fit``,
  brute-force kNN over 130 paper-feature entries): its own ``total`` per window on its own
  window, and its functions timed here on the wakes of the batch.

Two batches of ``--windows`` float32 C-contiguous rows: ``peer_window``, the peer's own window
repeated (the same work on both sides: one window, paper features, 130 entries), and
``wakes``, 100 distinct field-envelope wakes (``dataset(envelope="field", per_regime=20)``)
tiled. Each timing is the median of ``--reps`` runs, the batch and single-core runs
interleaved so that load from elsewhere hits both alike.
The ratios are only meaningful with idle cores: ``cpu_count`` and ``load_average`` are in
the JSON. Run: ``python3 python/bench.py`` (after ``pip install ./python``).
"""

import argparse
import contextlib
import io
import json
import os
import runpy
import statistics
import sys
import time
from pathlib import Path

import numpy as np

# Run as `python3 python/bench.py`, Python puts python/ first on the path, whose lateral_line/
# is the source without the compiled extension: import the installed package instead.
sys.path = [p for p in sys.path if Path(p or ".").resolve() != Path(__file__).resolve().parent]
import lateral_line as ll  # noqa: E402

PEER = Path(__file__).resolve().parents[1] / "classifier-core" / "benches" / "numpy_peer.py"
GOALS = {"batch_over_single_core": 1.6, "batch_over_numpy_peer": 20.0}


def tiled(windows: np.ndarray, n: int) -> np.ndarray:
    reps = -(-n // len(windows))
    return np.ascontiguousarray(np.tile(windows, (reps, 1))[:n], dtype=np.float32)


def per_window_us(seconds: list, n: int) -> float:
    return statistics.median(seconds) / n * 1e6


def time_library(batch: np.ndarray, library: "ll.Library", reps: int) -> dict:
    ll.classify(batch[:64], library=library)  # warm the pool and the caches
    parallel, serial, cpu, serial_cpu = [], [], [], []
    for _ in range(reps):
        t0, c0 = time.perf_counter(), time.process_time()
        ll.classify(batch, library=library)
        parallel.append(time.perf_counter() - t0)
        cpu.append(time.process_time() - c0)
        t0, c0 = time.perf_counter(), time.process_time()
        ll.classify(batch, library=library, threads=1)
        serial.append(time.perf_counter() - t0)
        serial_cpu.append(time.process_time() - c0)
    n = len(batch)
    batch_us, single_us = per_window_us(parallel, n), per_window_us(serial, n)
    return {
        "library": repr(library),
        "batch_us_per_window": batch_us,
        "single_core_us_per_window": single_us,
        "batch_windows_per_s": 1e6 / batch_us,
        "single_core_windows_per_s": 1e6 / single_us,
        "batch_over_single_core": single_us / batch_us,
        # CPU time of all the batch's threads: equal to single_core_us_per_window when the
        # parallel run costs no extra work, whatever the load.
        "batch_cpu_us_per_window": per_window_us(cpu, n),
        "single_core_cpu_us_per_window": per_window_us(serial_cpu, n),
    }


def numpy_peer() -> "tuple[dict, dict]":
    """The peer script's own JSON, and its functions (spectrum, fit, knn, window)."""
    printed = io.StringIO()
    with contextlib.redirect_stdout(printed):
        peer = runpy.run_path(str(PEER), run_name="numpy_peer")
    return json.loads(printed.getvalue()), peer


def peer_on(peer: dict, windows: np.ndarray) -> dict:
    """The peer's whole window (spectrum, fit, kNN) on each of `windows`, per window."""
    times, failed = [], 0
    c0 = time.process_time()
    for w in windows:
        t0 = time.perf_counter()
        try:
            peer["knn"](peer["fit"](peer["spectrum"](w)))
        except Exception:  # curve_fit gives up on some windows; the time still counts
            failed += 1
        times.append((time.perf_counter() - t0) * 1e6)
    cpu_us = (time.process_time() - c0) / len(windows) * 1e6
    return {"median_us": statistics.median(times), "cpu_us_per_window": cpu_us,
            "windows": len(windows), "fit_failed": failed}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--windows", type=int, default=10_000, help="batch size (default 10000)")
    ap.add_argument("--reps", type=int, default=5, help="timed runs per figure (default 5)")
    ap.add_argument("--no-peer", action="store_true", help="skip the NumPy/SciPy peer")
    args = ap.parse_args()
    wakes, _, _ = ll.dataset(envelope="field", per_regime=20, seed=2024)
    paper, field = ll.Library.paper(), ll.Library.default()
    peer_json, peer = ({}, None) if args.no_peer else numpy_peer()
    same = tiled(np.asarray(peer["window"])[None] if peer else wakes[:1], args.windows)
    batch = tiled(wakes, args.windows)
    out = {
        "what": {
            "batch": "classify(batch, library=L): all cores, microseconds per window",
            "single_core": "classify(batch, library=L, threads=1): the Rust classify_window_with "
                           "in a loop on one thread, microseconds per window",
            "numpy_peer": "classifier-core/benches/numpy_peer.py: NumPy FFT + SciPy curve_fit + "
                          "kNN over 130 paper-feature entries, its 'total' per window",
            "batch_over_numpy_peer": "the peer's microseconds per window over batch's",
            "peer_window": "the peer's own window repeated, paper library (130 entries)",
            "wakes_paper / wakes_field": "100 field-envelope wakes tiled, paper library (130 "
                                         "entries) / the default field library (2000 entries)",
            "*_cpu_us_per_window": "CPU time (all threads of the process) per window: what the "
                                   "work costs when other processes share the cores",
        },
        "windows": len(batch),
        "reps": args.reps,
        "cpu_count": os.cpu_count(),
        "load_average_before": os.getloadavg(),
        "goals": GOALS,
        "peer_window": time_library(same, paper, args.reps),
        "wakes_paper": time_library(batch, paper, args.reps),
        "wakes_field": time_library(batch, field, args.reps),
    }
    if peer:
        out["numpy_peer"] = {"own_window": peer_json["total"], "stages": peer_json,
                             "wakes": peer_on(peer, wakes)}
        for key, peer_us in (("peer_window", peer_json["total"]["median_us"]),
                             ("wakes_paper", out["numpy_peer"]["wakes"]["median_us"])):
            out[key]["numpy_peer_us_per_window"] = peer_us
            out[key]["batch_over_numpy_peer"] = peer_us / out[key]["batch_us_per_window"]
    out["load_average_after"] = os.getloadavg()
    print(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()
