#!/usr/bin/env python3
"""Times the numpy/scipy equivalent of one classifier window, as a peer for benches/window.rs.

Same work as `total classify_window`: mean removal, real FFT of 4096 samples, single-sided
amplitudes, Gaussian least squares over 0 < f <= 5 (scipy.optimize.curve_fit from the same
log-parabola start), brute-force kNN (k = 5) over 130 library entries. Prints one JSON object
with median and spread per stage in microseconds. Needs numpy and scipy; exits 0 with a message
when they are missing. Run: python3 classifier-core/benches/numpy_peer.py
"""
import json
import sys
import time

try:
    import numpy as np
    from scipy.optimize import curve_fit
except ImportError as e:  # optional peer
    print(json.dumps({"skipped": f"numpy/scipy not installed ({e})"}))
    sys.exit(0)

N, DT, F_MAX = 4096, 0.01, 5.0
rng = np.random.default_rng(1)
n = np.arange(N)
ph = 2 * np.pi * 0.87 * n * DT
window = (0.2 * (0.5 + 0.5 * np.cos(ph)) ** 6 - 0.05 * np.cos(ph)
          + 0.002 * rng.uniform(-1, 1, N)).astype(np.float32)
library = np.column_stack([rng.uniform(0.3, 2.0, 130), rng.uniform(0.01, 0.5, 130),
                           rng.uniform(0.005, 0.3, 130)]).astype(np.float32)
labels = np.arange(130) % 5
df = 1.0 / (N * DT)
last = int(np.floor(F_MAX / df))
freqs = np.arange(1, last + 1) * df


def gauss(f, mu, a, sigma):
    return a * np.exp(-(f - mu) ** 2 / (2 * sigma ** 2))


def spectrum(w):
    x = np.fft.rfft(w - w.mean())
    amp = 2 * np.abs(x) / N
    amp[0] /= 2
    amp[-1] /= 2
    return amp


def fit(amp):
    band = amp[1:last + 1]
    p = int(np.argmax(band))
    c = min(max(p, 1), len(band) - 2)
    ym, y0, yp = np.log(np.maximum(band[c - 1:c + 2], band[p] * 1e-12))
    cc, b = 0.5 * (yp + ym) - y0, 0.5 * (yp - ym)
    off = -b / (2 * cc)
    start = [(c + 1 + off) * df, np.exp(y0 - 0.25 * b * b / cc), np.sqrt(-0.5 / cc) * df]
    popt, _ = curve_fit(gauss, freqs, band, p0=start)
    return popt


def knn(v, k=5):
    d = np.sqrt(((library - v) ** 2).sum(axis=1))
    idx = np.argsort(d, kind="stable")[:k]
    return np.bincount(labels[idx], minlength=5).argmax()


def timed(f, reps=2000):
    ts = []
    for _ in range(reps):
        t0 = time.perf_counter()
        f()
        ts.append((time.perf_counter() - t0) * 1e6)
    ts.sort()
    return {"median_us": ts[len(ts) // 2], "p10_us": ts[len(ts) // 10], "p90_us": ts[9 * len(ts) // 10]}


amp = spectrum(window)
v = fit(amp)
print(json.dumps({
    "spectrum": timed(lambda: spectrum(window)),
    "fit": timed(lambda: fit(amp), 500),
    "knn_130": timed(lambda: knn(v)),
    "total": timed(lambda: knn(fit(spectrum(window))), 500),
    "fit_result": [float(x) for x in v],
}))
