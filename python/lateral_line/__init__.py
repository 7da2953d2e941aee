"""Wake classification from an artificial lateral line, from Python.

The simulator (``signal``, ``channel_names``, ``regime``, ``dataset``), the classifier (``Library``,
``classify``) and the live pipeline (``subscribe``) of the lateral-line project, compiled from
the same Rust code as its command-line tools: the same arguments, ranges and error messages as
``sim-publisher`` and ``classifier``, and the same results bit for bit.

Example::

    import lateral_line as ll
    u = ll.signal(wake="vk", gamma=0.4)             # U'(t), 4096 samples at dt = 0.01
    x = ll.signal(wake="vk", gamma=0.4, yaw=10, side="above", channels="lateral-line")
    names = ll.channel_names("lateral-line")        # x[:, c] is channel names[c]
    print(ll.classify(u).label)                      # vK
    print(ll.classify_array(x).line("x"))            # label, side, h, yaw, strength
    signals, labels, params = ll.dataset(per_regime=10, seed=1)
    records = ll.classify(signals, library=ll.Library.paper())
    for r in ll.subscribe(prefix=ll.demo_prefix(), timeout=5):  # a running `inspector demo`
        print(r.window_index, r.label, r.truth)
"""

import os
from typing import Any, List, Tuple, Union

import numpy as np

from . import _native
from ._native import (
    ArrayRecord,
    DT,
    K_MAX,
    WINDOW_LEN,
    Library,
    LiveResult,
    Record,
    Subscription,
    channel_names,
    regime,
    signal,
    subscribe,
)

__all__ = [
    "ArrayRecord",
    "DT",
    "K_MAX",
    "WINDOW_LEN",
    "Library",
    "LiveResult",
    "Record",
    "Subscription",
    "channel_names",
    "classify",
    "classify_array",
    "dataset",
    "demo_prefix",
    "regime",
    "signal",
    "subscribe",
]


def classify(windows: Any, library: "Library | None" = None, k: "int | None" = None,
             sensor_x: "float | None" = None,
             threads: "int | None" = None) -> Union[Record, List[Record]]:
    """Classifies one window (1-D, WINDOW_LEN samples) or a batch (2-D, one window per row).

    Returns a ``Record`` for one window, a list of them for a batch. ``windows`` is best a
    C-contiguous float32 or float64 numpy array (classified without a copy); anything else is
    converted with ``numpy.asarray(windows, dtype=float64)`` first. ``library`` defaults to
    ``Library.default()``, ``k`` (0..=15, 0 or None: the library's k) as ``classifier file
    --k``, ``sensor_x`` (default 0.5) must be the library's sensor position. A batch runs
    without the GIL on all cores, or on ``threads`` threads (1: the calling thread only).
    Raises ValueError for a window of the wrong shape, with non-finite samples, or a bad ``k``.
    """
    if not isinstance(windows, np.ndarray):
        windows = np.asarray(windows, dtype=np.float64)
    return _native.classify(windows, library=library, k=k, sensor_x=sensor_x, threads=threads)


def classify_array(windows: Any, library: "Library | None" = None,
                   channels: "str | List[str] | None" = None) -> Union[ArrayRecord, List[ArrayRecord]]:
    """Classifies and locates the wake in one window of a lateral line, or in a batch.

    One window is 2-D: ``(WINDOW_LEN, channels)`` as ``signal(channels=...)`` gives it, or
    ``(channels, WINDOW_LEN)``; a batch adds a leading axis (``dataset(envelope="array")``
    gives ``(n, WINDOW_LEN, channels)``). Returns an ``ArrayRecord`` for one window, a list
    for a batch: the answers of ``classifier file --array`` for the same samples (rounded to
    float32). ``library`` defaults to ``Library.lateral_line()`` and must be an array library;
    ``channels`` names the columns (a comma-separated str, "lateral-line", or a list), matched
    to the library's channels by name; without it the columns are the library's
    (``library.channels``) in its order. Raises ValueError for a single-sensor library, other
    channels than the library's, or a window of the wrong shape. A faulty channel (constant,
    NaN/Inf, clipped) is left out and named in ``faults``.
    """
    if not isinstance(windows, np.ndarray):
        windows = np.asarray(windows, dtype=np.float64)
    return _native.classify_array(windows, library=library, channels=channels)


def dataset(*, envelope: "str | None" = None, per_regime: "int | None" = None,
            seed: "int | None" = None, samples: "int | None" = None,
            sensor_x: "float | None" = None, panels: "int | None" = None,
            channels: "str | None" = None,
            quiet: bool = False) -> Tuple[np.ndarray, np.ndarray, List[dict]]:
    """Labelled realizations of the benchmark protocol, as ``sim-publisher dataset`` draws them.

    ``per_regime`` (default 36) wakes of each label vK, rvK, E1, O1, O2 drawn with ``seed``
    (default 0) from ``envelope`` ("paper", the default, "field", or "array": either side,
    yawed, far, with the sensor noise floor, measured on ``channels``, default
    "lateral-line"). Returns ``(signals, labels, params)``: a float64 array of shape
    (5 * per_regime, samples), or (5 * per_regime, samples, channels) for "array", the labels
    as a numpy array of str, and one dict per row with the wake's parameters under the keyword
    names of ``signal`` (so ``signal(**params)`` less ``id``, ``label`` and the None values
    gives the row again) plus ``id`` and ``label``. Shows the CLI's progress bar on stderr
    when it is a terminal, unless ``quiet``.
    """
    signals, labels, params = _native.dataset(envelope=envelope, per_regime=per_regime,
                                              seed=seed, samples=samples, sensor_x=sensor_x,
                                              panels=panels, channels=channels, quiet=quiet)
    return signals, np.asarray(labels), params


# Where iceoryx2 keeps a domain's files, and the prefix of the private domain an
# `inspector demo` makes for itself: `iox2_lldemo<pid>_` (inspector/src/procs.rs; the test
# test_live.py::test_subscribe_finds_a_running_demo holds this to the real demo).
_IOX2_ROOTS = ("/dev/shm", "/tmp/iceoryx2/nodes", "/tmp/iceoryx2/services", "/tmp")
_DEMO_PREFIX = "iox2_lldemo"


def demo_prefix() -> str:
    """The iceoryx2 prefix of the private domain of the ``inspector demo`` running on this
    machine, for ``subscribe(prefix=...)`` (the demo prints it as ``join with
    LATERAL_LINE_IOX2_PREFIX=...`` except in its terminal UI).

    Raises LookupError when no demo runs, or when several do (naming their prefixes).
    """
    found = set()
    for root in _IOX2_ROOTS:
        try:
            names = os.listdir(root)
        except OSError:
            continue
        for name in names:
            pid, sep, _ = name[len(_DEMO_PREFIX):].partition("_")
            if name.startswith(_DEMO_PREFIX) and sep and pid.isdigit() \
                    and os.path.exists(f"/proc/{pid}"):
                found.add(f"{_DEMO_PREFIX}{pid}_")
    if len(found) != 1:
        raise LookupError("no inspector demo is running" if not found else
                          f"several inspector demos are running: {', '.join(sorted(found))}")
    return found.pop()
