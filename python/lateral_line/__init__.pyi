"""Wake classification from an artificial lateral line: simulator, classifier, live pipeline.

Keyword names, ranges and error messages are those of ``sim-publisher`` and ``classifier``
(``noise_snr`` is ``--noise-snr``); results are theirs bit for bit.
"""

from os import PathLike
from types import TracebackType
from typing import Dict, Iterator, List, Optional, Tuple, Union

import numpy as np
import numpy.typing as npt

WINDOW_LEN: int
"""Samples in one classifier window (4096)."""
DT: float
"""Sampling interval of a classifier window (0.01 convective units)."""
K_MAX: int
"""Largest k of the kNN vote (15)."""

def signal(
    *,
    wake: str,
    gamma: Optional[float] = None,
    phase: Optional[float] = None,
    p: Optional[float] = None,
    x0: Optional[float] = None,
    y0: Optional[float] = None,
    s: Optional[float] = None,
    warmup: Optional[float] = None,
    samples: Optional[int] = None,
    dt: Optional[float] = None,
    sensor_x: Optional[float] = None,
    side: Optional[str] = None,
    yaw: Optional[float] = None,
    channels: Optional[str] = None,
    panels: Optional[int] = None,
    h: Optional[float] = None,
    noise_snr: Optional[float] = None,
    noise_seed: Optional[int] = None,
) -> npt.NDArray[np.float64]:
    """One wake passing the body: the values ``sim-publisher signal`` prints.

    Without ``channels``, U'(t) of the single sensor; with ``channels``, every channel of an
    array: velocity ``u:X:SIDE`` (U' at x/c = X on SIDE, lower or upper) and canal pressure
    ``p:X1:X2:SIDE`` (Cp' between the pores X1 and X2), or "lateral-line" (the default line:
    u at 0.2, 0.5, 0.8 and the canals between them, on both flanks).

    Args:
        wake: "vk" or "rvk" (a 2S street) or "2p".
        gamma: 2S: the strength |Gamma| in (0, 100] (required); 2P: the strength ratio in
            (0, 1/2] (default 3/7).
        phase: 2S: the near-row vortex's x/L at t = 0, [-1000, 1000] (default 0).
        p: 2P: the vertical impulse P, one of the protocol's set (0, -0.55, ..., -0.95).
        x0: 2P: the initial X, [-pi, pi].
        y0: 2P: the initial Y, [-10, 10].
        s: 2P: the total strength S, (0, 10].
        warmup: 2P: time before the window, [0, 1000] (default 0).
        samples: samples in the window, 1..=2^20 (default 4096).
        dt: sampling interval, (0, 1] (default 0.01).
        sensor_x: the single sensor's position x/c, [0, 1] (default 0.5; unused with
            ``channels``).
        side: the wake's side of the chord line, "below" (default) or "above" (its mirror);
            without ``channels``, "lower" or "upper" instead put the single sensor on that
            surface (wake below). Without them the sensor is on the wake's side.
        yaw: the wake's yaw about the mid-chord point, degrees counter-clockwise, [-45, 45]
            (default 0; the wake must stay clear of the body: h >= 0.1 + 0.5 |sin yaw| chords).
        channels: a comma-separated channel list or "lateral-line" (default: the single
            sensor). Column names: ``channel_names(channels)``.
        panels: panel count, even, 4..=1000 (default 40).
        h: closest-vortex distance from the chord line in the wake's own frame (before
            ``side`` and ``yaw``), in units of L, [0.1, 5] (default 0.2).
        noise_snr: sensor noise at this SNR in dB, [-40, 120] (default: none). Without
            ``channels``, white noise against the window's U' standard deviation; with them,
            the sensor floor: per channel, independent, against that channel's deviation for
            the reference wake (a vK street of |Gamma| = 0.4 at h = 0.2 L on its side).
        noise_seed: seed of the sensor noise (default 0).

    Returns:
        float64 array: ``samples`` values without ``channels``; with them, shape
        (samples, channels), column c the channel ``channel_names(channels)[c]``. Keywords
        the CLI gains later are added here with defaults, so calls keep working.

    Raises:
        ValueError: a value the CLI refuses, with its message (e.g. ``invalid value '200'
            for '--gamma <GAMMA>': 200 is outside (0, 100]``, an unknown side, a channel
            whose two pores are the same point, a wake that reaches the body).
        RuntimeError: the simulation failed (non-finite samples).
    """

def channel_names(channels: str) -> List[str]:
    """The column names of ``signal(channels=channels)``, in column order: the channels as
    written, or the default line's for "lateral-line".

    Raises ValueError for a list the CLI refuses, with its message.
    """

def regime(p: float, x0: float, y0: float, *, gamma: Optional[float] = None) -> str:
    """The 2P regime of the initial separation (x0, y0): "E1", "O1", "O2" or "other".

    As ``sim-publisher regime``: ``p`` in [-1, 1], ``x0`` in [-pi, pi], ``y0`` in [-10, 10],
    ``gamma`` the strength ratio in (0, 1/2) (default 3/7). Raises ValueError for a value the
    CLI refuses, with its message.
    """

def dataset(
    *,
    envelope: Optional[str] = None,
    per_regime: Optional[int] = None,
    seed: Optional[int] = None,
    samples: Optional[int] = None,
    sensor_x: Optional[float] = None,
    panels: Optional[int] = None,
    channels: Optional[str] = None,
    quiet: bool = False,
) -> Tuple[npt.NDArray[np.float64], npt.NDArray[np.str_], List[Dict[str, object]]]:
    """Labelled realizations, as ``sim-publisher dataset`` draws and simulates them.

    Args:
        envelope: "paper" (the benchmark protocol, default), "field" (wakes at any
            distance 0.1-0.5 L, wider strengths, 15-30 dB sensor noise) or "array" (h in
            [0.1, 1] L, yaw in [-20, 20] degrees, either side, a 10-40 dB sensor floor,
            measured on ``channels``).
        per_regime: wakes per label (vK, rvK, E1, O1, O2), 1..=10^4 (default 36).
        seed: seed of the draws (default 0).
        samples: samples per window, 1..=2^20 (default 4096).
        sensor_x: sensor position x/c, [0, 1] (default 0.5).
        panels: panel count, even, 4..=1000 (default 40).
        channels: "array" only: a channel list or "lateral-line" (the default), as
            ``signal``'s.
        quiet: hide the progress bar (shown on stderr when it is a terminal, as the CLI's).

    Returns:
        ``(signals, labels, params)``: float64 array (5 * per_regime, samples), for "array"
        (5 * per_regime, samples, channels), the true labels, and per row a dict of the wake
        under ``signal``'s keyword names (``wake``, ``gamma``, ``phase`` or ``p``, ``x0``,
        ``y0``, ``s``; ``warmup``, ``h``, ``noise_snr``, ``noise_seed``; for "array" also
        ``side``, ``yaw`` and ``channels``) plus ``id`` and ``label``: ``signal(**params)``
        without ``id``, ``label`` and the None values gives the row again (with the set's
        ``samples`` and ``panels``).
    """

class Library:
    """A classifier library: feature vectors and labels of simulated wakes."""

    @staticmethod
    def default() -> "Library":
        """The library the binaries use when none is named (the field set)."""
    @staticmethod
    def paper() -> "Library":
        """The paper's (mu, a, sigma) library."""
    @staticmethod
    def enhanced() -> "Library":
        """The enhanced-feature library."""
    @staticmethod
    def field() -> "Library":
        """The field-envelope library (the default)."""
    @staticmethod
    def lateral_line() -> "Library":
        """The array library of the default lateral line (``classify_array``'s default, the
        one ``classifier file --array`` uses when none is named)."""
    @staticmethod
    def load(path: Union[str, "PathLike[str]"]) -> "Library":
        """A library file written by ``sim-publisher build-library``: single-sensor (for
        ``classify``) or ``--mode array`` (for ``classify_array``), told by its format version.

        Raises OSError when it cannot be read, ValueError when it is no valid library.
        """
    @property
    def is_array(self) -> bool:
        """Whether this is an array library (``classify_array``) rather than a single-sensor
        one (``classify``); each function refuses the other kind in one line."""
    @property
    def channels(self) -> List[str]:
        """An array library's channels in its column order (empty for a single sensor)."""
    @property
    def feature_set(self) -> str:
        """Feature set of the entries: "paper", "enhanced", "field" or "array"."""
    @property
    def dim(self) -> int:
        """Features per entry."""
    @property
    def default_k(self) -> int:
        """The k ``classify`` (or ``classify_array``) uses when given none."""
    @property
    def sensor_x(self) -> float:
        """Sensor position x/c the entries were simulated at (ValueError for an array
        library, whose channels name their positions)."""
    @property
    def reject_distance(self) -> float:
        """Nearest-entry distance beyond which a window is answered "unknown" (inf: never)."""
    @property
    def labels(self) -> List[str]:
        """Labels of the entries, in table order."""
    def __len__(self) -> int: ...

class Record:
    """The classification of one window (``classifier file``'s numbers)."""

    @property
    def label(self) -> str:
        """"vK", "rvK", "E1", "O1", "O2" or "unknown"."""
    @property
    def votes(self) -> int:
        """Neighbours that voted for the winning class (0 without a fit)."""
    @property
    def k(self) -> int:
        """Neighbours consulted (0 without a fit)."""
    @property
    def class_votes(self) -> Dict[str, int]:
        """Votes per class "2S", "E1", "O1", "O2" (empty without a fit)."""
    @property
    def distance(self) -> Optional[float]:
        """Distance to the nearest library entry in scaled features (None without a fit)."""
    @property
    def nearest_index(self) -> Optional[int]:
        """Index of the nearest library entry (None without a fit)."""
    @property
    def rejected(self) -> bool:
        """The label is "unknown": no library wake is near, or no fit."""
    @property
    def fitted(self) -> bool:
        """Whether the spectrum had a Gaussian fit (False: "unknown", no numbers)."""
    @property
    def mu(self) -> Optional[float]:
        """Centre frequency of the Gaussian fitted to the spectrum."""
    @property
    def a(self) -> Optional[float]:
        """Amplitude of the fitted Gaussian."""
    @property
    def sigma(self) -> Optional[float]:
        """Width of the fitted Gaussian."""
    @property
    def sign_statistic(self) -> Optional[float]:
        """Skewness of U' over the window (the vK/rvK sign rule's statistic)."""
    @property
    def features(self) -> Optional[List[float]]:
        """The feature vector the kNN compared (the library's set), unscaled."""
    @property
    def feature_set(self) -> Optional[str]:
        """The feature set of ``features``."""
    def line(self, name: str) -> str:
        """The line ``classifier file`` prints for this window under the file name ``name``."""

def classify(windows: object, library: Optional[Library] = None, k: Optional[int] = None,
             sensor_x: Optional[float] = None,
             threads: Optional[int] = None) -> Union[Record, List[Record]]:
    """Classifies one window (1-D, WINDOW_LEN samples at DT) or a batch (2-D, one per row).

    Args:
        windows: best a C-contiguous float32 (classified in place) or float64 (rounded to
            float32 one window at a time) numpy array; anything else goes through
            ``numpy.asarray(windows, dtype=float64)``.
        library: the library to compare with (default ``Library.default()``).
        k: neighbours, 0..=15 (None or 0: the library's k), as ``classifier file --k``.
        sensor_x: the recording sensor's x/c (default 0.5); must be the library's.
        threads: None: all cores without the GIL; n: a pool of n threads; 1: the calling
            thread only.

    Returns:
        A ``Record`` for one window, a list of them for a batch.

    Raises:
        ValueError: wrong shape, not C-contiguous, non-finite samples (naming the window),
            bad ``k``, or a library for another sensor position.
        TypeError: an array of another dtype.
    """

class ArrayRecord:
    """The answer for one window of a lateral line (``classifier file --array``'s fields).

    A window without features (every channel faulty, or no spectrum fit on the lead channel,
    which ``classifier file --array`` reports as a failed file) is "unknown" with ``fitted``
    False, ``error`` saying why, and None for every number.
    """

    @property
    def label(self) -> str:
        """"vK", "rvK", "E1", "O1", "O2" or "unknown"."""
    @property
    def voted(self) -> Optional[str]:
        """The label the regime model (or the vote) chose, answered or not (None without features)."""
    @property
    def confidence(self) -> Optional[float]:
        """How sure the classifier is of `voted`: the regime model's probability (None without features)."""
    @property
    def fitted(self) -> bool:
        """Whether the window had features."""
    @property
    def error(self) -> Optional[str]:
        """Why the window has no features (None when it has)."""
    @property
    def votes(self) -> int:
        """Neighbours that voted the label (0 without features)."""
    @property
    def k(self) -> int:
        """Neighbours consulted (0 without features)."""
    @property
    def dist(self) -> Optional[float]:
        """Distance to the nearest library entry, scaled features."""
    @property
    def side(self) -> Optional[str]:
        """"below" or "above" the body."""
    @property
    def h(self) -> Optional[float]:
        """Distance h / L of the wake's centre line from the body's."""
    @property
    def h_interval(self) -> Optional[Tuple[float, float]]:
        """Nominal 90% interval of ``h``, (lo, hi)."""
    @property
    def yaw(self) -> Optional[float]:
        """Yaw of the wake to the body, degrees."""
    @property
    def yaw_interval(self) -> Optional[Tuple[float, float]]:
        """Nominal 90% interval of ``yaw``."""
    @property
    def strength(self) -> Optional[float]:
        """|Gamma| of a 2S street (vK, rvK), S of a 2P wake (E1, O1, O2)."""
    @property
    def strength_interval(self) -> Optional[Tuple[float, float]]:
        """Nominal 90% interval of ``strength``."""
    @property
    def faults(self) -> Dict[str, str]:
        """Channels left out, by name: "dead", "stuck" (NaN/Inf) or "saturated"."""
    @property
    def lead(self) -> Optional[str]:
        """The channel the regime features were read from."""
    def line(self, name: str) -> str:
        """The line ``classifier file --array`` prints for this window under the file name
        ``name`` (for a window without features, the line it prints on stderr)."""

def classify_array(windows: object, library: Optional[Library] = None,
                   channels: Union[str, List[str], None] = None) -> Union[ArrayRecord, List[ArrayRecord]]:
    """Classifies and locates the wake in one window of a lateral line, or in a batch.

    Args:
        windows: one window, ``(WINDOW_LEN, channels)`` as ``signal(channels=...)`` gives it
            or ``(channels, WINDOW_LEN)``; a batch adds a leading axis (``dataset(envelope=
            "array")`` gives ``(n, WINDOW_LEN, channels)``). float32 or float64 (rounded to
            float32, as the CLI parses a sample); anything else goes through
            ``numpy.asarray(windows, dtype=float64)``.
        library: an array library (default ``Library.lateral_line()``).
        channels: the columns' names (comma-separated str, "lateral-line", or a list),
            matched to the library's by name in any order; None: ``library.channels`` in order.

    Returns:
        An ``ArrayRecord`` for one window, a list of them for a batch (all cores, no GIL).

    Raises:
        ValueError: a single-sensor library, other channels than the library's, a wrong shape.
        TypeError: an array of another dtype, ``channels`` not str or list of str.
    """

class LiveResult:
    """One window's result from a running ``classifier run``."""

    @property
    def label(self) -> Optional[str]:
        """The answer; "unknown" when no library wake is near; None when not classified."""
    @property
    def truth(self) -> Optional[str]:
        """The true label the stream sent with the samples (None if unknown)."""
    @property
    def status(self) -> List[str]:
        """Status flags: "non-finite", "gap", "mixed-wakes", "classify-failed",
        "stream-restarted", "unknown"."""
    @property
    def result_seq(self) -> int:
        """Results the classifier published before this one."""
    @property
    def window_index(self) -> int:
        """Index of the window in its stream."""
    @property
    def wake_id(self) -> int:
        """The wake of the window's last sample."""
    @property
    def stream_id(self) -> int:
        """Random per stream run (changes when the publisher restarts)."""
    @property
    def distance(self) -> float:
        """Distance to the nearest library entry (NaN without a label)."""
    @property
    def fit(self) -> Tuple[float, float, float]:
        """The Gaussian fitted to the spectrum, (mu, a, sigma)."""
    @property
    def features(self) -> List[float]:
        """The window's feature vector."""
    @property
    def votes(self) -> Dict[str, int]:
        """kNN votes per class "2S", "E1", "O1", "O2"."""
    @property
    def spectrum(self) -> List[float]:
        """Single-sided amplitude spectrum over the fit band (bins 1, 2, ...)."""
    @property
    def latency_ns(self) -> int:
        """Nanoseconds from the window's last sample being sent to this process taking the
        result."""

class Subscription(Iterator[LiveResult]):
    """The results of a running pipeline, as an iterator (see ``subscribe``)."""

    def __iter__(self) -> "Subscription": ...
    def __next__(self) -> LiveResult: ...
    def close(self) -> None:
        """Stops the subscriber and frees its iceoryx2 resources; iteration ends."""
    def __enter__(self) -> "Subscription": ...
    def __exit__(self, exc_type: Optional[type], exc: Optional[BaseException],
                 tb: Optional[TracebackType]) -> bool: ...
    @property
    def service(self) -> str:
        """The iceoryx2 service read, ``NAMESPACE/results``."""

def subscribe(namespace: Optional[str] = None, *, timeout: Optional[float] = 10.0,
              max_results: Optional[int] = None,
              prefix: Optional[str] = None) -> Subscription:
    """Subscribes to the results of a running pipeline (``classifier run``, ``inspector demo``).

    Args:
        namespace: the pipeline's ``--services`` namespace (default "lateral-line").
        timeout: seconds without a result after which iteration ends; None: wait until
            Ctrl-C (KeyboardInterrupt) or ``close()``.
        max_results: end after this many results.
        prefix: iceoryx2 file prefix of the pipeline's domain (default: the environment's
            ``LATERAL_LINE_IOX2_PREFIX``, else iceoryx2's). ``inspector demo`` prints the
            prefix of its private domain ("join with LATERAL_LINE_IOX2_PREFIX=...").
    """

def demo_prefix() -> str:
    """The iceoryx2 prefix of the private domain of the ``inspector demo`` running on this
    machine, for ``subscribe(prefix=...)``.

    Raises LookupError when no demo runs, or when several do.
    """
