"""Arrays from Python: `signal(channels=...)` gives the columns `sim-publisher signal
--channels ...` prints, bit for bit (yawed, above, far, 2S and 2P, velocity and canal channels,
the sensor-floor noise), named by `channel_names`; `dataset(envelope="array")` gives the sets
`sim-publisher dataset --envelope array` writes, each row `signal(**params)` again."""

import numpy as np
import pytest

import lateral_line as ll

from conftest import run

TWO_P = {"wake": "2p", "p": -0.9, "x0": 0.5, "y0": 1.0, "s": 0.8, "warmup": 3.0}

# (keywords of signal, with `channels` or without: the single-sensor column off the paper
# geometry); fewer samples where the window's length does not matter, to keep the CLI cheap.
CASES = [
    {"wake": "vk", "gamma": 0.4, "channels": "lateral-line"},
    {"wake": "rvk", "gamma": 0.35, "phase": 0.3, "yaw": 12.0, "h": 0.4, "side": "above",
     "channels": "u:0.2:upper,p:0.1:0.3:upper,u:0.7:lower", "samples": 600},
    {**TWO_P, "yaw": -18.0, "h": 0.9, "channels": "lateral-line", "samples": 800},
    {"wake": "vk", "gamma": 0.4, "yaw": 5.0, "h": 0.3, "channels": "lateral-line",
     "noise_snr": 20.0, "noise_seed": 7, "samples": 500},
    {"wake": "vk", "gamma": 0.4, "side": "above", "noise_snr": 30.0, "samples": 400},
    {**TWO_P, "yaw": 8.0, "sensor_x": 0.3, "side": "upper", "samples": 300},
]


def cli_args(kw: dict) -> list:
    args = ["signal"]
    for key, value in kw.items():
        args += [f"--{key.replace('_', '-')}", repr(value) if isinstance(value, float) else str(value)]
    return args


def read_csv(text: str):
    rows = text.strip().splitlines()
    header = rows[0].split(",")
    values = np.array([[float(x) for x in r.split(",")] for r in rows[1:]])
    return header, values


@pytest.mark.parametrize("kw", CASES, ids=[" ".join(cli_args(k)[1:]) for k in CASES])
def test_signal_equals_the_cli_columns_bit_for_bit(kw):
    header, values = read_csv(run("sim-publisher", *cli_args(kw)).stdout)
    ours = ll.signal(**kw)
    assert header[0] == "t" and ours.dtype == np.float64
    if "channels" in kw:
        assert header[1:] == ll.channel_names(kw["channels"])
        assert ours.shape == (values.shape[0], len(header) - 1)
        assert ours.flags.c_contiguous
    else:
        assert header == ["t", "u"] and ours.shape == (values.shape[0],)
        ours = ours[:, None]
    assert np.array_equal(ours, values[:, 1:])
    assert np.all(np.std(ours, axis=0) > 0)  # every column carries a signal


def test_channel_names_are_as_written_and_the_lateral_lines():
    assert ll.channel_names(" u:0.20:lower, p:0.1:0.3:upper") == ["u:0.20:lower", "p:0.1:0.3:upper"]
    names = ll.channel_names("lateral-line")
    assert len(names) == 10 and names[3] == "p:0.2:0.5:lower" and names[5] == "u:0.2:upper"


def test_array_dataset_rows_are_signals_and_the_clis_set(tmp_path):
    channels = "u:0.5:lower,p:0.2:0.5:upper"
    signals, labels, params = ll.dataset(envelope="array", per_regime=1, seed=5, samples=512,
                                         channels=channels, quiet=True)
    assert signals.shape == (5, 512, 2) and list(labels) == ["vK", "rvK", "E1", "O1", "O2"]
    # Each row again from its parameters, noise floor included.
    for row, p in zip(signals, params):
        assert p["channels"] == channels and p["noise_snr"] is not None
        kw = {k: v for k, v in p.items() if k not in ("id", "label") and v is not None}
        assert np.array_equal(ll.signal(**kw, samples=512), row), p
    # And the CLI's set: one CSV row per realization and channel.
    csv = tmp_path / "set.csv"
    run("sim-publisher", "dataset", "--envelope", "array", "--per-regime", "1", "--seed", "5",
        "--samples", "512", "--channels", channels, "--out", str(tmp_path / "set.bin"),
        "--csv", str(csv), "--quiet")
    rows = csv.read_text().strip().splitlines()[1:]
    assert len(rows) == 5 * 2
    for i, line in enumerate(rows):
        cells = line.split(",")
        r, c = divmod(i, 2)
        assert cells[1] == labels[r] and cells[15] == ll.channel_names(channels)[c]
        assert float(cells[11]) == params[r]["h"] and cells[12] == params[r]["side"]
        assert float(cells[13]) == params[r]["yaw"]
        assert np.array_equal(np.array([float(x) for x in cells[16:]]), signals[r, :, c])


def test_array_dataset_defaults_to_the_lateral_line():
    signals, _, params = ll.dataset(envelope="array", per_regime=1, seed=3, samples=64,
                                    quiet=True)
    assert signals.shape == (5, 64, 10)
    assert params[0]["channels"].split(",") == ll.channel_names("lateral-line")
