"""`classify_array` answers as `classifier file --array` does, field for field and bit for bit,
on the CSVs `sim-publisher signal --channels` writes (wakes below and above, yawed, far, noisy,
with a dead and a stuck channel, columns in another order), whatever the layout of the array
and with the embedded or a loaded library; and it refuses what the CLI refuses, in one line."""

import json

import numpy as np
import pytest

import lateral_line as ll

from conftest import REPO, run

LINE = "lateral-line"
NAMES = ll.channel_names(LINE)
ARRAY_LIB = REPO / "classifier-core/data/array/lateral_line.lib"
FIELD_LIB = REPO / "classifier-core/data/field.lib"

WAKES = [
    {"wake": "vk", "gamma": 0.4, "h": 0.25},
    {"wake": "rvk", "gamma": 0.6, "phase": 0.3, "yaw": 12.0, "h": 0.35, "side": "above"},
    {"wake": "2p", "p": -0.9, "x0": 0.5, "y0": 1.0, "s": 0.8, "warmup": 3.0, "yaw": -15.0,
     "h": 0.5},
    {"wake": "2p", "p": -0.55, "x0": 0.3, "y0": 0.8, "s": 1.0, "warmup": 2.0, "h": 0.3,
     "side": "above"},
    {"wake": "vk", "gamma": 0.8, "yaw": 5.0, "h": 0.3, "noise_snr": 25.0, "noise_seed": 7},
    {"wake": "rvk", "gamma": 0.3, "h": 0.9, "noise_snr": 12.0, "noise_seed": 3},
]


def cli_args(kw: dict) -> list:
    args = ["signal", "--channels", LINE]
    for key, value in kw.items():
        args += [f"--{key.replace('_', '-')}", repr(value) if isinstance(value, float) else str(value)]
    return args


def read_csv(text: str):
    rows = text.strip().splitlines()
    header = rows[0].split(",")
    values = np.array([[float(x) for x in r.split(",")] for r in rows[1:]])
    return header, values


def write_csv(path, header, values):
    lines = [",".join(header)]
    lines += [",".join(repr(float(x)) for x in row) for row in values]
    path.write_text("\n".join(lines) + "\n")


@pytest.fixture(scope="module")
def windows(tmp_path_factory):
    """(file, header, samples) per window: the CLI's CSVs, then a dead channel, a stuck one,
    and the columns reversed."""
    d = tmp_path_factory.mktemp("array_windows")
    out = []
    for i, kw in enumerate(WAKES):
        path = d / f"a{i}.csv"
        path.write_text(run("sim-publisher", *cli_args(kw)).stdout)
        header, values = read_csv(path.read_text())
        assert header[1:] == NAMES
        out.append((path, header, values))
    _, header, values = out[0]
    dead = values.copy()
    dead[:, 1 + NAMES.index("u:0.8:lower")] = 0.0
    stuck = values.copy()
    stuck[100, 1 + NAMES.index("p:0.2:0.5:upper")] = np.nan
    reordered = values[:, [0] + list(range(len(header) - 1, 0, -1))]
    for name, h, v in (("dead", header, dead), ("stuck", header, stuck),
                       ("reordered", [header[0]] + header[:0:-1], reordered)):
        path = d / f"{name}.csv"
        write_csv(path, h, v)
        out.append((path, h, v))
    return out


def cli(files, *flags):
    names = list(map(str, files))
    text = run("classifier", "file", "--array", *flags, *names).stdout.splitlines()
    js = [json.loads(j) for j in run("classifier", "file", "--array", "--json", *flags,
                                     *names).stdout.splitlines()]
    assert len(text) == len(js) == len(files)
    return text, js


def bits(x) -> int:
    return int(np.float32(x).view(np.uint32))


def same_as_json(r, j):
    assert r.label == j["label"] and (r.votes, r.k) == (j["votes"], j["k"])
    assert r.confidence == pytest.approx(j["confidence"], rel=1e-6) and 0 < r.confidence <= 1
    assert bits(r.dist) == bits(j["dist"]) and r.side == j["side"]
    for key in ("h", "yaw", "strength"):
        assert bits(getattr(r, key)) == bits(j[key]), key
        assert [bits(x) for x in getattr(r, f"{key}_interval")] == \
            [bits(x) for x in j[f"{key}_interval"]], key
    assert [f"{n}:{k}" for n, k in r.faults.items()] == j["faults"]
    assert r.lead == j["lead"] and r.fitted and r.error is None


def test_classify_array_equals_classifier_file_array(windows):
    files = [f for f, _, _ in windows]
    text, js = cli(files)
    # The library's column order: the CLI's CSVs as they are, the reordered one put back.
    ordered = []
    for _, header, values in windows:
        cols = [header.index(n) for n in NAMES]
        ordered.append(values[:, cols])
    batch = np.stack(ordered)                                   # (n, WINDOW_LEN, channels)
    runs = {
        "f64 batch, samples x channels": ll.classify_array(batch),
        "f32 batch, channels x samples": ll.classify_array(
            np.ascontiguousarray(batch.transpose(0, 2, 1)).astype(np.float32)),
        "one by one, strided views": [ll.classify_array(w.T) for w in batch],
        "embedded library by name": ll.classify_array(batch, library=ll.Library.lateral_line()),
        "the committed file": ll.classify_array(batch, library=ll.Library.load(ARRAY_LIB)),
        "columns as written, named": [ll.classify_array(v[:, 1:], channels=h[1:])
                                      for _, h, v in windows],
    }
    for how, records in runs.items():
        assert len(records) == len(files), how
        for f, line, j, r in zip(files, text, js, records):
            assert r.line(str(f)) == line, how
            same_as_json(r, j)
    records = runs["f64 batch, samples x channels"]
    # The faults are the ones made, named; the windows get several answers.
    assert records[6].faults == {"u:0.8:lower": "dead"}
    assert records[7].faults == {"p:0.2:0.5:upper": "stuck"}
    assert " faults=u:0.8:lower:dead" in text[6]
    assert len({r.voted for r in records}) >= 3
    assert {r.side for r in records} == {"below", "above"}


@pytest.fixture(scope="module")
def small_library(tmp_path_factory):
    """An array library of three channels, built by the CLI (small: seconds)."""
    path = tmp_path_factory.mktemp("array_lib") / "three.lib"
    run("sim-publisher", "build-library", "--mode", "array", "--channels",
        "u:0.2:lower,u:0.5:lower,u:0.5:upper", "--per-regime", "20", "--out", str(path),
        "--quiet")
    return path


def test_a_loaded_array_library_answers_as_the_cli_with_it(windows, small_library):
    lib = ll.Library.load(small_library)
    assert lib.is_array and lib.feature_set == "array"
    assert lib.channels == ["u:0.2:lower", "u:0.5:lower", "u:0.5:upper"]
    assert len(lib) == len(lib.labels) > 0 and lib.default_k > 0
    # CSVs with exactly the library's channels, in another order.
    files = []
    for i, (_, header, values) in enumerate(windows[:4]):
        names = ["u:0.5:upper", "u:0.2:lower", "u:0.5:lower"]
        cols = [0] + [header.index(n) for n in names]
        path = small_library.parent / f"three{i}.csv"
        write_csv(path, ["t", *names], values[:, cols])
        files.append((path, names, values[:, cols[1:]]))
    text, js = cli([f for f, _, _ in files], "--library", str(small_library))
    for (f, names, v), line, j in zip(files, text, js):
        r = ll.classify_array(v, library=lib, channels=names)
        assert r.line(str(f)) == line
        same_as_json(r, j)
    # The lateral line's CSV is refused by both: other channels than the library's.
    proc = run("classifier", "file", "--array", "--library", str(small_library),
               str(windows[0][0]), check=False)
    assert proc.returncode != 0 and "the library's channels are" in proc.stderr
    with pytest.raises(ValueError, match=r"^channels .*: the library's channels are "
                                         r"u:0.2:lower,u:0.5:lower,u:0.5:upper$"):
        ll.classify_array(windows[0][2][:, 1:4], library=lib, channels=NAMES[:3])
    with pytest.raises(ValueError, match="windows have 10 channels, the library's are"):
        ll.classify_array(windows[0][2][:, 1:], library=lib)


def test_a_window_without_features_is_unknown_with_the_clis_reason(tmp_path):
    zero = np.zeros((ll.WINDOW_LEN, len(NAMES)))
    r = ll.classify_array(zero)
    assert r.label == "unknown" and not r.fitted and r.h is None and r.dist is None
    assert r.faults == {} and r.voted is None
    path = tmp_path / "zero.csv"
    write_csv(path, ["t", *NAMES], np.column_stack([np.arange(ll.WINDOW_LEN) * ll.DT, zero]))
    proc = run("classifier", "file", "--array", str(path), check=False)
    assert proc.returncode == 1 and proc.stderr.splitlines()[0] == r.line(str(path))
    assert r.error == "every channel is faulty"


def test_the_wrong_kind_of_library_is_refused_in_one_line(tmp_path):
    window = np.zeros((ll.WINDOW_LEN, len(NAMES)))
    for lib, origin in ((ll.Library.default(), "embedded field library"),
                        (ll.Library.load(FIELD_LIB), str(FIELD_LIB))):
        with pytest.raises(ValueError) as e:
            ll.classify_array(window, library=lib)
        assert str(e.value) == (f"{origin}: a single-sensor library; classify_array needs an "
                                "array library (build-library --mode array)")
    with pytest.raises(ValueError, match=r"^embedded array library: an array library; classify "
                                         r"needs a single-sensor library"):
        ll.classify(np.zeros(ll.WINDOW_LEN), library=ll.Library.lateral_line())
    # The CLI refuses the single-sensor file the same way (exit 2).
    proc = run("classifier", "file", "--array", "--library", str(FIELD_LIB), "x.csv",
               check=False)
    assert proc.returncode == 2 and "a single-sensor library; --array needs" in proc.stderr
    # A damaged array library: one line naming the file and the cause.
    bad = tmp_path / "bad.lib"
    data = bytearray(ARRAY_LIB.read_bytes())
    data[len(data) // 2] ^= 0xFF
    bad.write_bytes(bytes(data))
    with pytest.raises(ValueError, match=rf"^{bad} is not a usable library: library corrupt: CRC "):
        ll.Library.load(bad)
    with pytest.raises(OSError):
        ll.Library.load(tmp_path / "missing.lib")


@pytest.mark.parametrize("windows, error, match", [
    (np.zeros(ll.WINDOW_LEN), ValueError, r"must have shape \(channels, 4096\)"),
    (np.zeros((10, 100)), ValueError, r"must have shape"),
    (np.zeros((2, 3, 10, 4096)), ValueError, r"must have shape"),
    (np.zeros((4096, 4096)), ValueError, r"must have shape"),
    (np.zeros((4096, 9)), ValueError, r"^windows have 9 channels, the library's are u:0.2:lower,"),
    (np.zeros((4096, 10), dtype=np.int32), TypeError, r"float32 or float64"),
])
def test_bad_windows_are_refused_in_one_line(windows, error, match):
    with pytest.raises(error, match=match) as e:
        ll.classify_array(windows)
    assert "\n" not in str(e.value)


def test_bad_channel_names_are_refused_in_one_line():
    window = np.zeros((ll.WINDOW_LEN, len(NAMES)))
    with pytest.raises(ValueError, match=r"^channels: channel 'v:0.2' is not"):
        ll.classify_array(window, channels="v:0.2," + ",".join(NAMES[1:]))
    with pytest.raises(ValueError, match=r"^channels names 3 columns, the windows have 10$"):
        ll.classify_array(window, channels=NAMES[:3])
    swapped = NAMES[:-1] + ["u:0.3:upper"]
    with pytest.raises(ValueError, match=r"the library's channels are"):
        ll.classify_array(window, channels=swapped)
    with pytest.raises(TypeError, match="channels must be a str or a sequence of str"):
        ll.classify_array(window, channels=3)
    # "lateral-line" names the default line, in its order.
    assert ll.classify_array(window, channels=LINE).error == "every channel is faulty"
