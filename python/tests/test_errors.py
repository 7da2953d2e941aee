"""Bad input raises: a bad keyword value is a ValueError with the line the binary prints for
the same value (the binary exits 2 with `PROGRAM: LINE (see --help)` or `PROGRAM: LINE`), and
windows the classifier cannot take are refused with the window's index."""

import numpy as np
import pytest

import lateral_line as ll

from conftest import REPO, run

VK = {"wake": "vk", "gamma": 0.4}
TWO_P = {"wake": "2p", "p": -0.9, "x0": 0.5, "y0": 1.0, "s": 0.8}

# (keywords of signal, the same as sim-publisher signal arguments)
SIGNAL_CASES = [
    ({**VK, "gamma": 200.0}, ["--wake", "vk", "--gamma", "200"]),
    ({**VK, "phase": 2000.0}, ["--wake", "vk", "--gamma", "0.4", "--phase", "2000"]),
    ({**TWO_P, "p": -2.0}, ["--wake", "2p", "--p", "-2", "--x0", "0.5", "--y0", "1", "--s", "0.8"]),
    ({**TWO_P, "p": -0.75}, ["--wake", "2p", "--p", "-0.75", "--x0", "0.5", "--y0", "1", "--s", "0.8"]),
    ({**TWO_P, "x0": 4.0}, ["--wake", "2p", "--p", "-0.9", "--x0", "4", "--y0", "1", "--s", "0.8"]),
    ({**TWO_P, "y0": 11.0}, ["--wake", "2p", "--p", "-0.9", "--x0", "0.5", "--y0", "11", "--s", "0.8"]),
    ({**TWO_P, "s": 0.0}, ["--wake", "2p", "--p", "-0.9", "--x0", "0.5", "--y0", "1", "--s", "0"]),
    ({**TWO_P, "gamma": 0.7}, ["--wake", "2p", "--p", "-0.9", "--x0", "0.5", "--y0", "1", "--s", "0.8", "--gamma", "0.7"]),
    ({"wake": "2p", "p": -0.9, "x0": 0.5, "y0": 1.0}, ["--wake", "2p", "--p", "-0.9", "--x0", "0.5", "--y0", "1"]),
    ({"wake": "2p", "x0": 0.5, "y0": 1.0, "s": 0.8}, ["--wake", "2p", "--x0", "0.5", "--y0", "1", "--s", "0.8"]),
    ({**TWO_P, "warmup": -1.0}, ["--wake", "2p", "--p", "-0.9", "--x0", "0.5", "--y0", "1", "--s", "0.8", "--warmup", "-1"]),
    ({"wake": "vk"}, ["--wake", "vk"]),
    ({**VK, "wake": "karman"}, ["--wake", "karman", "--gamma", "0.4"]),
    ({**VK, "samples": 0}, ["--wake", "vk", "--gamma", "0.4", "--samples", "0"]),
    ({**VK, "samples": -1}, ["--wake", "vk", "--gamma", "0.4", "--samples", "-1"]),
    ({**VK, "dt": 2.0}, ["--wake", "vk", "--gamma", "0.4", "--dt", "2"]),
    ({**VK, "dt": 0.0}, ["--wake", "vk", "--gamma", "0.4", "--dt", "0"]),
    ({**VK, "sensor_x": 1.5}, ["--wake", "vk", "--gamma", "0.4", "--sensor-x", "1.5"]),
    ({**VK, "side": "middle"}, ["--wake", "vk", "--gamma", "0.4", "--side", "middle"]),
    ({**VK, "panels": 3}, ["--wake", "vk", "--gamma", "0.4", "--panels", "3"]),
    ({**VK, "panels": 41}, ["--wake", "vk", "--gamma", "0.4", "--panels", "41"]),
    ({**VK, "h": 0.05}, ["--wake", "vk", "--gamma", "0.4", "--h", "0.05"]),
    ({**VK, "noise_snr": 200.0}, ["--wake", "vk", "--gamma", "0.4", "--noise-snr", "200"]),
    ({**VK, "noise_snr": float("nan")}, ["--wake", "vk", "--gamma", "0.4", "--noise-snr", "NaN"]),
    ({**VK, "noise_snr": 20.0, "noise_seed": -1}, ["--wake", "vk", "--gamma", "0.4", "--noise-snr", "20", "--noise-seed", "-1"]),
    # Arrays: the yaw's range, the wake's side, the channels, a wake that reaches the body.
    ({**VK, "yaw": 50.0}, ["--wake", "vk", "--gamma", "0.4", "--yaw", "50"]),
    ({**VK, "side": "Upper", "channels": "lateral-line"}, ["--wake", "vk", "--gamma", "0.4", "--side", "Upper", "--channels", "lateral-line"]),
    ({**VK, "side": "Middle"}, ["--wake", "vk", "--gamma", "0.4", "--side", "Middle"]),
    ({**VK, "channels": "u:0.2:left"}, ["--wake", "vk", "--gamma", "0.4", "--channels", "u:0.2:left"]),
    ({**VK, "channels": "u:1.2:lower"}, ["--wake", "vk", "--gamma", "0.4", "--channels", "u:1.2:lower"]),
    ({**VK, "channels": "v:0.2"}, ["--wake", "vk", "--gamma", "0.4", "--channels", "v:0.2"]),
    ({**VK, "channels": ""}, ["--wake", "vk", "--gamma", "0.4", "--channels", ""]),
    ({**VK, "channels": "p:0.5:0.51:lower"}, ["--wake", "vk", "--gamma", "0.4", "--channels", "p:0.5:0.51:lower"]),
    ({**VK, "yaw": 30.0, "channels": "lateral-line"}, ["--wake", "vk", "--gamma", "0.4", "--yaw", "30", "--channels", "lateral-line"]),
    ({**VK, "yaw": -30.0, "h": 0.25}, ["--wake", "vk", "--gamma", "0.4", "--yaw", "-30", "--h", "0.25"]),
]

REGIME_CASES = [
    ((2.0, 0.5, 1.0, {}), ["--p", "2", "--x0", "0.5", "--y0", "1"]),
    ((-0.9, 4.0, 1.0, {}), ["--p", "-0.9", "--x0", "4", "--y0", "1"]),
    ((-0.9, 0.5, -11.0, {}), ["--p", "-0.9", "--x0", "0.5", "--y0", "-11"]),
    ((-0.9, 0.5, 1.0, {"gamma": 0.5}), ["--p", "-0.9", "--x0", "0.5", "--y0", "1", "--gamma", "0.5"]),
    ((-0.9, 0.5, 1.0, {"gamma": 0.6}), ["--p", "-0.9", "--x0", "0.5", "--y0", "1", "--gamma", "0.6"]),
]

DATASET_CASES = [
    ({"per_regime": 0}, ["--per-regime", "0"]),
    ({"per_regime": 10001}, ["--per-regime", "10001"]),
    ({"envelope": "ocean"}, ["--envelope", "ocean"]),
    ({"panels": 42 + 1}, ["--panels", "43"]),
    ({"seed": -1}, ["--seed=-1"]),
    ({"per_regime": 10000, "samples": 1 << 20}, ["--per-regime", "10000", "--samples", "1048576"]),
    ({"channels": "lateral-line"}, ["--channels", "lateral-line"]),
    ({"envelope": "field", "channels": "u:0.5:lower"}, ["--envelope", "field", "--channels", "u:0.5:lower"]),
    ({"envelope": "array", "channels": "u:0.5:middle"}, ["--envelope", "array", "--channels", "u:0.5:middle"]),
    ({"envelope": "array", "channels": "p:0.3:0.3:upper"}, ["--envelope", "array", "--channels", "p:0.3:0.3:upper"]),
]


def cli_message(*args: str) -> str:
    """The error line of `sim-publisher ARGS`, which must fail with exit code 2."""
    proc = run("sim-publisher", *args, check=False)
    assert proc.returncode == 2, (args, proc.returncode, proc.stderr)
    line = proc.stderr.strip()
    assert "\n" not in line, line
    return line.removeprefix("sim-publisher: ").removesuffix(" (see --help)")


@pytest.mark.parametrize("kw,args", SIGNAL_CASES, ids=[" ".join(a) for _, a in SIGNAL_CASES])
def test_signal_refuses_what_the_cli_refuses_with_its_message(kw, args):
    with pytest.raises(ValueError) as e:
        ll.signal(**kw)
    assert str(e.value) == cli_message("signal", *args)


@pytest.mark.parametrize("call,args", REGIME_CASES, ids=[" ".join(a) for _, a in REGIME_CASES])
def test_regime_refuses_what_the_cli_refuses_with_its_message(call, args):
    p, x0, y0, kw = call
    with pytest.raises(ValueError) as e:
        ll.regime(p, x0, y0, **kw)
    assert str(e.value) == cli_message("regime", *args)


@pytest.mark.parametrize("kw,args", DATASET_CASES, ids=[" ".join(a) for _, a in DATASET_CASES])
def test_dataset_refuses_what_the_cli_refuses_with_its_message(kw, args, tmp_path):
    with pytest.raises(ValueError) as e:
        ll.dataset(**kw)
    assert str(e.value) == cli_message("dataset", *args, "--out", str(tmp_path / "set.bin"))


def test_regime_answers_as_the_cli():
    for p, x0, y0 in [(-0.9, 0.5, 1.0), (-0.55, 2.0, 0.3), (0.0, 0.1, 4.0), (-0.803, -1.0, -2.0)]:
        args = ["regime", "--p", repr(p), "--x0", repr(x0), "--y0", repr(y0)]
        assert ll.regime(p, x0, y0) == run("sim-publisher", *args).stdout.strip()


def window():
    return ll.signal(wake="vk", gamma=0.4).astype(np.float32)


def test_k_out_of_range_is_the_classifiers_message(tmp_path):
    csv = tmp_path / "w.csv"
    csv.write_text(run("sim-publisher", "signal", "--wake", "vk", "--gamma", "0.4").stdout)
    proc = run("classifier", "file", "--k", "16", str(csv), check=False)
    assert proc.returncode == 2
    with pytest.raises(ValueError) as e:
        ll.classify(window(), k=16)
    assert "classifier: " + str(e.value) + " (see --help)" == proc.stderr.strip()


def test_windows_the_classifier_cannot_take_are_refused():
    w = window()
    with pytest.raises(ValueError, match=r"shape \(4096,\) or \(n, 4096\)"):
        ll.classify(w[:-1])
    with pytest.raises(ValueError, match="shape"):
        ll.classify(np.stack([w, w])[None])
    with pytest.raises(ValueError, match="C-contiguous"):
        ll.classify(np.stack([w, w]).T.copy().T)
    with pytest.raises(TypeError, match="float32 or float64"):
        ll.classify(w.astype(np.float16))
    bad = np.stack([w, w, w])
    bad[2, 100] = np.nan
    with pytest.raises(ValueError, match="^window 2: no features: no spectrum"):
        ll.classify(bad)
    with pytest.raises(ValueError, match="threads"):
        ll.classify(w, threads=0)
    with pytest.raises(ValueError, match="sensor at x/c = 0.5, this sensor is at x/c = 0.2"):
        ll.classify(w, sensor_x=0.2)


def test_library_files_that_are_not_libraries_are_refused(tmp_path):
    with pytest.raises(OSError, match="cannot read"):
        ll.Library.load(tmp_path / "missing.lib")
    junk = tmp_path / "junk.lib"
    junk.write_bytes(b"not a library")
    with pytest.raises(ValueError, match="is not a usable library"):
        ll.Library.load(junk)
    lib = ll.Library.load(REPO / "classifier-core/data/paper.lib")
    assert (len(lib), lib.feature_set, lib.dim) == (len(ll.Library.paper()), "paper", 3)
