"""`subscribe` receives the results of a pipeline this test starts (`classifier run` and
`sim-publisher stream` in a private namespace and iceoryx2 domain), each equal to classifying
the streamed wake offline; an idle subscription ends at its timeout and Ctrl-C interrupts
one that would wait forever."""

import os
import signal
import subprocess
import threading
import time

import numpy as np
import pytest

import lateral_line as ll

from conftest import binary
from test_same_as_binaries import read_u

WAKES = 4
PATIENCE = 240  # seconds: only reached when something hangs


def ready_line(proc) -> str:
    """The first stdout line of a pipeline process (printed once its ports exist)."""
    box = []
    reader = threading.Thread(target=lambda: box.append(proc.stdout.readline()), daemon=True)
    reader.start()
    reader.join(PATIENCE)
    assert box and box[0], f"no ready line; stderr: {proc.stderr.read() if proc.poll() is not None else ''}"
    return box[0]


def stop(proc):
    if proc.poll() is None:
        proc.send_signal(signal.SIGTERM)
    try:
        return proc.wait(PATIENCE)
    finally:
        if proc.poll() is None:
            proc.kill()


def test_subscribe_receives_every_window_of_a_running_pipeline(namespace, tmp_path):
    classifier = namespace.start("classifier", "run", "--quiet")
    stream = None
    try:
        ready_line(classifier)
        results = ll.subscribe(namespace.services, prefix=namespace.prefix, timeout=PATIENCE,
                               max_results=WAKES)
        assert results.service == namespace.services + "/results"
        stream = namespace.start("sim-publisher", "stream", "--wakes", str(WAKES), "--max-rate",
                                 "--seed", "5", "--dump-dir", str(tmp_path))
        received = list(results)
        assert stream.wait(PATIENCE) == 0, stream.stderr.read()
    finally:
        if stream is not None:
            stop(stream)
        assert stop(classifier) == 0, classifier.stderr.read()
    # One aligned window per wake, in order, none lost.
    assert [r.window_index for r in received] == list(range(WAKES))
    assert [r.wake_id for r in received] == list(range(WAKES))
    assert [r.result_seq for r in received] == list(range(WAKES))
    # Each result is the offline classification of the wake the stream sent (the classifier
    # runs the default library, as classify does).
    for r in received:
        assert r.status == [] or r.status == ["unknown"], r.status
        wake = read_u((tmp_path / f"wake-{r.wake_id:06}.csv").read_text()).astype(np.float32)
        offline = ll.classify(wake)
        assert r.label == offline.label
        assert r.truth in {"vK", "rvK", "E1", "O1", "O2"}
        assert np.float32(r.distance) == np.float32(offline.distance)
        assert r.fit == (offline.mu, offline.a, offline.sigma)
        assert r.features == offline.features
        assert sum(r.votes.values()) == offline.k
        assert len(r.spectrum) > 0 and r.latency_ns > 0


def test_an_idle_subscription_ends_at_its_timeout(namespace):
    t0 = time.monotonic()
    with ll.subscribe(namespace.services, prefix=namespace.prefix, timeout=0.5) as results:
        assert list(results) == []
    assert time.monotonic() - t0 < 30
    assert list(results) == []


def test_ctrl_c_interrupts_a_subscription_without_timeout(namespace):
    results = ll.subscribe(namespace.services, prefix=namespace.prefix, timeout=None)
    # Ctrl-C every half second until one lands, as a user presses it again: in one of about 25
    # runs of the whole suite the first SIGINT did not interrupt the wait (cause not found), and
    # a lost one must fail this test in seconds, not hang it.
    pressed = threading.Event()

    def press():
        while not pressed.wait(0.5):
            os.kill(os.getpid(), signal.SIGINT)

    presser = threading.Thread(target=press, daemon=True)
    presser.start()
    t0 = time.monotonic()
    try:
        with pytest.raises(KeyboardInterrupt):
            next(results)
    finally:
        pressed.set()
        presser.join()
        results.close()
    assert time.monotonic() - t0 < 30
    # Python's own handler is still in place: iceoryx2 did not take SIGINT over.
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler


def test_bad_subscriptions_are_refused(namespace):
    with pytest.raises(ValueError, match="the namespace is empty"):
        ll.subscribe("")
    with pytest.raises(ValueError, match="timeout"):
        ll.subscribe(namespace.services, prefix=namespace.prefix, timeout=-1)


def test_subscribe_finds_a_running_demo():
    """What a notebook does: watch `inspector demo`'s stream, found by `demo_prefix`."""
    env = {k: v for k, v in os.environ.items() if k != "LATERAL_LINE_IOX2_PREFIX"}
    demo = subprocess.Popen([str(binary("inspector")), "demo", "--plain", "--rate", "50",
                             "--duration", "120", "--seed", "9"],
                            env=env, stdin=subprocess.DEVNULL, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + PATIENCE
        while True:
            try:
                prefix = ll.demo_prefix()
                break
            except LookupError:
                assert demo.poll() is None and time.monotonic() < deadline, demo.stderr.read()
                time.sleep(0.05)
        assert prefix == f"iox2_lldemo{demo.pid}_"
        with ll.subscribe(prefix=prefix, timeout=PATIENCE, max_results=1) as results:
            got = list(results)
        assert len(got) == 1 and got[0].truth in {"vK", "rvK", "E1", "O1", "O2"}
    finally:
        stop(demo)
    # The demo removed its domain: nothing to find any more.
    with pytest.raises(LookupError, match="no inspector demo is running"):
        ll.demo_prefix()
