"""The example and the benchmark run as a user runs them (the benchmark on a small batch and
without its peer: its figures are for python/bench.py's full run, not for a test)."""

import json
import subprocess
import sys

from conftest import REPO


def test_the_confusion_example_writes_a_png(tmp_path):
    proc = subprocess.run([sys.executable, str(REPO / "examples/python/confusion.py"),
                           "--out", str(tmp_path), "--per-regime", "4"],
                          capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr
    png = tmp_path / "confusion.png"
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert str(png) in proc.stdout and "over 20 wakes" in proc.stdout


def test_the_benchmark_prints_its_json():
    proc = subprocess.run([sys.executable, str(REPO / "python/bench.py"), "--windows", "64",
                           "--reps", "1", "--no-peer"], capture_output=True, text=True,
                          timeout=600)
    assert proc.returncode == 0, proc.stderr
    out = json.loads(proc.stdout)
    assert out["windows"] == 64
    for key in ("peer_window", "wakes_paper", "wakes_field"):
        assert out[key]["batch_us_per_window"] > 0 and out[key]["single_core_us_per_window"] > 0
