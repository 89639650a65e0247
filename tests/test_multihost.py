"""The multi-host path for real: a second network namespace (the project's own test host), joined
to this one by a veth pair, the controller bound to its veth address, the engines started inside the
other namespace, a derivation identical to the sequential one, then everything torn down.
Needs `ip netns` (root, as in .ci/run); skipped with the reason elsewhere."""

import os
import shutil
import subprocess

import pytest

from irb140 import parallel, processes
from irb140.derivation import derive
from irb140.arms import datasheet

from conftest import listening_addresses

os.environ.setdefault("IPP_NONINTERACTIVE", "1")

HOST_A, HOST_B = "10.231.140.1", "10.231.140.2"  # a /30 that exists only between the two namespaces


def ip(*arguments, check=True):
    return subprocess.run(["ip", *arguments], capture_output=True, text=True, check=check, timeout=30)


@pytest.fixture
def second_host():
    """A network namespace reachable from here only through a veth pair; yields its name."""
    if shutil.which("ip") is None:
        pytest.skip("no `ip` command (Debian: apt install iproute2)")
    tag = f"{os.getpid() % 100000}"
    name, near, far = f"irb140-b{tag}", f"irb{tag}a", f"irb{tag}b"
    made = ip("netns", "add", name, check=False)
    if made.returncode != 0:
        pytest.skip(f"`ip netns add` is not permitted here ({made.stderr.strip()}); run as root, as .ci/run does")
    try:
        ip("link", "add", near, "type", "veth", "peer", "name", far)
        ip("link", "set", far, "netns", name)
        ip("addr", "add", f"{HOST_A}/30", "dev", near)
        ip("link", "set", near, "up")
        ip("-n", name, "addr", "add", f"{HOST_B}/30", "dev", far)
        ip("-n", name, "link", "set", far, "up")
        ip("-n", name, "link", "set", "lo", "up")
        yield name
    finally:
        ip("link", "del", near, check=False)
        ip("netns", "del", name, check=False)
    assert name not in ip("netns", "list").stdout
    assert near not in ip("link", "show").stdout


def test_engines_on_another_host_give_the_sequential_model(second_host):
    expected = derive(datasheet(), count_ops=False)
    with parallel.cluster(2, ip=HOST_A, engine_prefix=["ip", "netns", "exec", second_host]) as client:
        namespaces = client[:].apply_sync(os.readlink, "/proc/self/ns/net")
        here = os.readlink("/proc/self/ns/net")
        assert len(namespaces) == 2 and here not in namespaces, "the engines should run on host B"
        sockets = listening_addresses(processes.descendants(os.getpid()))
        controller = [s for s in sockets if s.startswith(HOST_A + ":")]
        assert controller, sockets  # the controller listens on the veth address host B reaches...
        wide = [s for s in sockets if not s.startswith((HOST_A + ":", "127."))]
        assert not wide, f"listeners on other addresses: {wide}"  # ...and nowhere else
        model = derive(datasheet(), method="parfor", view=client, granularity="entries", count_ops=False)
    assert (model.M, model.Cqd, model.G) == (expected.M, expected.Cqd, expected.G)
