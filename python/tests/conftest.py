"""Shared fixtures: the project's binaries (the oracles the module is held to) and private
pipeline namespaces.

The binaries are those of ``cargo build --release --workspace --bins`` in the repository's
``target/release`` (or ``$LATERAL_LINE_BIN_DIR``); a missing one fails the tests that need it
with the command that builds it.
"""

import itertools
import os
import subprocess
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
BIN_DIR = Path(os.environ.get("LATERAL_LINE_BIN_DIR", REPO / "target" / "release"))
_counter = itertools.count()


def binary(name: str) -> Path:
    path = BIN_DIR / name
    if not path.is_file():
        pytest.fail(f"{path} is missing: run `cargo build --release --workspace --bins` first")
    return path


def run(name: str, *args: str, check: bool = True, **kw) -> subprocess.CompletedProcess:
    """Runs a binary to completion (at most 10 minutes), text output."""
    proc = subprocess.run([str(binary(name)), *args], capture_output=True, text=True,
                          timeout=600, stdin=subprocess.DEVNULL, **kw)
    if check and proc.returncode != 0:
        raise AssertionError(f"{name} {' '.join(args)} exited {proc.returncode}: {proc.stderr}")
    return proc


class Namespace:
    """One test's pipeline: its own service namespace and iceoryx2 file prefix (as the Rust
    end-to-end tests do), so tests never see each other's or a running demo's messages."""

    def __init__(self, tag: str):
        n = next(_counter)
        pid = os.getpid()
        self.services = f"lateral-line/test-py-{tag}-{pid}-{n}"
        self.prefix = f"iox2_llpy{pid}x{n}_"

    def env(self) -> dict:
        env = dict(os.environ)
        env["LATERAL_LINE_IOX2_PREFIX"] = self.prefix
        return env

    def start(self, name: str, *args: str) -> subprocess.Popen:
        return subprocess.Popen([str(binary(name)), *args, "--services", self.services],
                                env=self.env(), stdin=subprocess.DEVNULL,
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


    def files(self) -> list:
        """This namespace's iceoryx2 files (shared memory, node and service records)."""
        found = []
        for root in (Path("/dev/shm"), Path("/tmp/iceoryx2")):
            if root.is_dir():
                found += [p for p in root.rglob(f"{self.prefix}*")]
        return sorted(found)


@pytest.fixture
def namespace(request):
    """A private namespace; afterwards every process and subscription of the test must have
    removed its iceoryx2 files, except the per-domain node counter (`*.global_mgmt`), which
    iceoryx2 keeps by design and this fixture removes."""
    ns = Namespace(request.node.name[:24].replace("[", "-").replace("]", ""))
    yield ns
    import gc
    gc.collect()  # a subscription the test dropped frees its node now
    left = ns.files()
    for path in left:
        if path.is_file():
            path.unlink()
    assert [p for p in left if not p.name.endswith(".global_mgmt")] == []
