"""The module gives the binaries' results bit for bit: `signal` and `dataset` the samples
`sim-publisher signal` prints, `classify` the numbers `classifier file` prints, for the same
windows, with every embedded library and a library file."""

import json

import numpy as np
import pytest

import lateral_line as ll

from conftest import REPO, run

# Wakes of both envelopes (the field one adds distance and noise), drawn once by the module and
# re-simulated by the CLI from their parameters.
PAPER = ll.dataset(per_regime=1, seed=12)
FIELD = ll.dataset(envelope="field", per_regime=1, seed=11)


def wake_params():
    for signals, labels, params in (PAPER, FIELD):
        for row, label, p in zip(signals, labels, params):
            assert p["label"] == label
            kw = {k: v for k, v in p.items() if k not in ("id", "label") and v is not None}
            yield row, kw


def cli_args(kw: dict) -> list:
    args = ["signal"]
    for key, value in kw.items():
        args += [f"--{key.replace('_', '-')}", repr(value) if isinstance(value, float) else str(value)]
    return args


def read_u(csv_text: str) -> np.ndarray:
    rows = csv_text.strip().splitlines()
    assert rows[0] == "t,u"
    return np.array([float(r.split(",")[1]) for r in rows[1:]])


@pytest.fixture(scope="module")
def windows(tmp_path_factory):
    """CSV windows written by `sim-publisher signal`, with the module's own signals."""
    d = tmp_path_factory.mktemp("windows")
    files, ours = [], []
    for i, (row, kw) in enumerate(wake_params()):
        text = run("sim-publisher", *cli_args(kw)).stdout
        path = d / f"w{i:02}.csv"
        path.write_text(text)
        files.append(path)
        ours.append((row, ll.signal(**kw), read_u(text)))
    # A window without a spectrum fit (all zeros): answered unknown with no numbers.
    zero = d / "zero.csv"
    zero.write_text("t,u\n" + "".join(f"{i * 0.01!r},0\n" for i in range(ll.WINDOW_LEN)))
    files.append(zero)
    return files, ours


def test_signal_and_dataset_equal_the_cli_samples(windows):
    _, ours = windows
    assert len(ours) == 10
    for from_dataset, from_signal, from_cli in ours:
        assert from_signal.dtype == np.float64 and from_signal.shape == (ll.WINDOW_LEN,)
        # The CLI prints shortest round-trip f64 digits: equal text means equal bits.
        assert np.array_equal(from_signal, from_cli)
        assert np.array_equal(from_dataset, from_cli)


def test_defaults_are_the_clis():
    text = run("sim-publisher", "signal", "--wake", "rvk", "--gamma", "0.35").stdout
    assert np.array_equal(ll.signal(wake="rvk", gamma=0.35), read_u(text))


def as_f32(text) -> np.float32:
    return np.float32(float(text))


def bits(x) -> int:
    return int(np.float32(x).view(np.uint32))


def cli_lines(files, *flags):
    text = run("classifier", "file", *flags, *map(str, files)).stdout.splitlines()
    js = run("classifier", "file", "--json", *flags, *map(str, files)).stdout.splitlines()
    assert len(text) == len(js) == len(files)
    return text, [json.loads(j) for j in js]


LIBRARIES = {
    "default": ([], ll.Library.default),
    "paper": (["--feature-set", "paper"], ll.Library.paper),
    "enhanced": (["--feature-set", "enhanced"], ll.Library.enhanced),
    "field file": (["--library", str(REPO / "classifier-core/data/field.lib")],
                   lambda: ll.Library.load(REPO / "classifier-core/data/field.lib")),
}


@pytest.mark.parametrize("name", LIBRARIES)
def test_classify_equals_classifier_file_bit_for_bit(windows, name):
    files, _ = windows
    flags, library = LIBRARIES[name]
    lib = library()
    text, js = cli_lines(files, *flags)
    # The windows as classifier file reads them: u parsed to f32 (here through f64, the same
    # f32 for these shortest round-trip digits), in one C-contiguous batch.
    batch32 = np.stack([read_u(f.read_text()) for f in files]).astype(np.float32)
    batch64 = np.stack([read_u(f.read_text()) for f in files])
    runs = {
        "f32 batch": ll.classify(batch32, library=lib),
        "f64 batch": ll.classify(batch64, library=lib),
        "f32 one thread": ll.classify(batch32, library=lib, threads=1),
        "f32 two threads": ll.classify(batch32, library=lib, threads=2),
        "one by one": [ll.classify(w, library=lib) for w in batch32],
    }
    for how, records in runs.items():
        assert len(records) == len(files), how
        for f, line, j, r in zip(files, text, js, records):
            assert r.line(str(f)) == line, how
            assert r.label == j["label"], how
            assert (r.votes, r.k) == (j["votes"], j["k"]), how
            if j["dist"] is None:
                assert not r.fitted and r.features is None and r.mu is None
                continue
            assert bits(r.distance) == bits(as_f32(j["dist"])), how
            for ours, theirs in ((r.mu, j["mu"]), (r.a, j["a"]), (r.sigma, j["sigma"])):
                assert bits(ours) == bits(as_f32(theirs)), how
            assert [bits(x) for x in r.features] == [bits(as_f32(x)) for x in j["features"]], how
            assert r.feature_set == j["feature_set"]
            assert bits(r.sign_statistic) == bits(as_f32(j["sign_statistic"]))
            assert r.nearest_index == j["nearest_index"] and r.rejected == j["rejected"]
            assert sum(r.class_votes.values()) == r.k
    # The windows are of several kinds: the comparison covers more than one answer.
    assert len({r.label for r in runs["f32 batch"]}) >= 3


@pytest.mark.parametrize("k", [1, 3, 7])
def test_k_is_classifier_files_k(windows, k):
    files, _ = windows
    text, _ = cli_lines(files, "--feature-set", "paper", "--k", str(k))
    batch = np.stack([read_u(f.read_text()) for f in files]).astype(np.float32)
    records = ll.classify(batch, library=ll.Library.paper(), k=k)
    assert [r.line(str(f)) for f, r in zip(files, records)] == text
    assert all(r.k == k for r in records if r.fitted)
