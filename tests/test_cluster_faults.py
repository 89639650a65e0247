"""Clusters die with their owner, and a run whose engines are gone ends with an error, not a hang.
Every test starts real ipyparallel clusters (local engines and MPI ranks under mpiexec)."""

import contextlib
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

from irb140 import parallel, processes
from irb140.derivation import derive
from irb140.arms import datasheet, paper

os.environ.setdefault("IPP_NONINTERACTIVE", "1")

HOLD = """
import os, sys, time
from irb140 import parallel, processes
with parallel.cluster(2, mpi={mpi}) as client:
    print(" ".join(str(p) for p in processes.descendants(os.getpid())), flush=True)
    time.sleep(300)
"""


def alive(pid):
    try:
        return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0] != "Z"
    except OSError:
        return False


@pytest.mark.parametrize("mpi", [False, True], ids=["local", "mpi"])
@pytest.mark.parametrize("how", [signal.SIGKILL, signal.SIGHUP], ids=["SIGKILL", "SIGHUP"])
def test_a_cluster_dies_with_its_owner_and_leaves_no_folder(tmp_path, mpi, how):
    owner = subprocess.Popen([sys.executable, "-c", HOLD.format(mpi=mpi)], stdout=subprocess.PIPE, text=True,
                             env={**os.environ, "TMPDIR": str(tmp_path), "IPP_NONINTERACTIVE": "1"})
    try:
        started = [int(p) for p in owner.stdout.readline().split()]
        assert len(started) >= (6 if mpi else 5), started  # controller, engines (mpiexec), nannies, watchdog
        assert list(tmp_path.glob("irb140-ipp-*")), "the cluster's folder should exist while it runs"
        owner.send_signal(how)
        owner.wait(timeout=60)
        deadline = time.monotonic() + 30
        while (left := [p for p in started if alive(p)]) and time.monotonic() < deadline:
            time.sleep(0.2)
        assert not left, f"still running 30 s after the owner's {how.name}: {left}"
        assert not list(tmp_path.glob("irb140-ipp-*")), "the cluster's folder was left behind"
    finally:
        owner.kill()
        owner.wait()


def test_all_engines_killed_mid_derivation_raises_within_seconds():
    with parallel.local_cluster(2) as client:
        engines = client[:].apply_sync(os.getpid)
        threading.Timer(2.0, lambda: [os.kill(p, signal.SIGKILL) for p in engines]).start()
        start = time.monotonic()
        with pytest.raises(parallel.IncompleteDerivation, match=r"no engine is left.*unfinished tasks: .*M\["):
            derive(datasheet(), simplify="trigsimp", method="parfor", view=client, granularity="entries",
                   count_ops=False, progress=False)
        assert time.monotonic() - start < 2.0 + 30  # it used to wait for ever
        assert not any(alive(p) for p in engines)


def test_ranks_outliving_a_killed_mpiexec_are_stopped_with_the_cluster():
    with pytest.raises(KeyboardInterrupt):
        with parallel.mpi_cluster(2) as client:
            ranks = client[:].apply_sync(os.getpid)
            started = processes.descendants(os.getpid())
            mpiexec = [p for p in started if b"mpiexec" in Path(f"/proc/{p}/cmdline").read_bytes()]
            os.kill(mpiexec[0], signal.SIGKILL)
            time.sleep(1.0)
            assert all(alive(p) for p in ranks)  # re-parented, still running
            raise KeyboardInterrupt  # Ctrl-C
    deadline = time.monotonic() + 10
    while any(alive(p) for p in started) and time.monotonic() < deadline:
        time.sleep(0.2)
    assert not [p for p in started if alive(p)]


@pytest.mark.parametrize("delay", [0.0, 2.0])
def test_a_dead_mpi_rank_ends_the_run_with_an_error(delay):
    """Killed at once (before the ranks are asked who they are: seen in a CI run on a loaded machine)
    or two seconds in, mid-run: the package's IncompleteDerivation either way, within seconds."""
    with parallel.mpi_cluster(2) as client:
        worker = client[:].apply_sync(os.getpid)[1]
        threading.Timer(delay, os.kill, (worker, signal.SIGKILL)).start()
        start = time.monotonic()
        with pytest.raises(parallel.IncompleteDerivation, match="unfinished tasks"):
            derive(datasheet(), simplify="trigsimp", method="mpi", view=client, granularity="entries",
                   schedule="dynamic", count_ops=False, progress=False)
        assert time.monotonic() - start < 30


def test_engines_that_are_not_one_mpi_job_are_refused():
    """Plain engines (each its own MPI world of one rank 0) are no MPI job: said so, nothing runs."""
    from irb140.tasks import task_list
    with parallel.local_cluster(2) as client:
        with pytest.raises(parallel.ClusterError, match=r"not the ranks of one MPI job \(ranks \[0, 0\]\)"):
            parallel.run_mpi(paper(), task_list(6), "canonical", client)


def test_engine_counts_are_checked_before_anything_starts():
    before = processes.descendants(os.getpid())
    with pytest.raises(ValueError, match=r"engines: 100 is more than this machine's cap .*pass its client as view="):
        derive(paper(), method="parfor", engines=100)
    with pytest.raises(ValueError, match="MPI workers: need at least 1, got -1"):
        derive(paper(), method="mpi", engines=-1)
    with pytest.raises(ValueError, match="MPI workers: need at least 1, got 0"):
        with parallel.mpi_cluster(0):
            pass
    assert processes.descendants(os.getpid()) == before
    with pytest.warns(UserWarning, match="more engines than cores"):
        parallel.check_engine_count((os.cpu_count() or 1) + 1)


def test_stopping_a_cluster_spares_every_other_process_of_its_owner():
    """Only what the cluster launched is stopped: a child the owner started while it ran, a viewer's
    meshcat server, a multiprocessing Pool's workers and a second cluster all live on."""
    import multiprocessing

    from irb140.viz import Viewer
    from irb140.arms import planar_2link

    first = parallel.Cluster(1)
    sleeper = subprocess.Popen(["sleep", "300"])
    viewer = Viewer(planar_2link())
    pool = multiprocessing.get_context("spawn").Pool(1)
    second = parallel.Cluster(1)
    try:
        workers = [process.pid for process in pool._pool]
        assert pool.apply(os.getpid) in workers
        first_engines = first.client[:].apply_sync(os.getpid)
        first.stop()
        deadline = time.monotonic() + 10
        while any(alive(p) for p in first_engines) and time.monotonic() < deadline:
            time.sleep(0.1)
        assert not any(alive(p) for p in first_engines), "the stopped cluster's engines still run"
        assert sleeper.poll() is None, "the owner's own child was killed"
        assert viewer.process.poll() is None, "the viewer's meshcat server was killed"
        viewer.show([0.3, -0.2])  # and it still answers
        assert all(alive(p) for p in workers) and pool.apply(os.getpid) in workers, "the Pool's workers were killed"
        second_engines = second.client[:].apply_sync(os.getpid)  # it still computes
        assert len(second_engines) == 1 and all(alive(p) for p in second_engines), "the second cluster was stopped"
    finally:
        first.stop()
        second.stop()
        pool.terminate()
        pool.join()
        viewer.close()
        sleeper.kill()
        sleeper.wait()


SPARE = """
import os, subprocess, time
from irb140 import parallel
sleeper = subprocess.Popen(["sleep", "300"])
with parallel.cluster(1) as client:
    engines = client[:].apply_sync(os.getpid)
    later = subprocess.Popen(["sleep", "300"])
    print(sleeper.pid, later.pid, *engines, flush=True)
    time.sleep(300)
"""


def test_the_watchdog_stops_the_cluster_of_a_killed_owner_and_nothing_else(tmp_path):
    owner = subprocess.Popen([sys.executable, "-c", SPARE], stdout=subprocess.PIPE, text=True,
                             env={**os.environ, "TMPDIR": str(tmp_path), "IPP_NONINTERACTIVE": "1"})
    sleepers = []
    try:
        before, later, *engines = [int(p) for p in owner.stdout.readline().split()]
        sleepers = [before, later]
        owner.kill()
        owner.wait(timeout=60)
        deadline = time.monotonic() + 30
        while any(alive(p) for p in engines) and time.monotonic() < deadline:
            time.sleep(0.2)
        assert not any(alive(p) for p in engines), "the killed owner's engines still run"
        assert alive(before) and alive(later), "the watchdog killed the owner's own children"
    finally:
        owner.kill()
        owner.wait()
        for pid in sleepers:
            with contextlib.suppress(OSError):
                os.kill(pid, signal.SIGKILL)


def test_engines_that_cannot_start_under_a_prefix_give_the_packages_error():
    before = processes.descendants(os.getpid())
    with pytest.raises(parallel.ClusterError, match="engines"):
        with parallel.cluster(1, engine_prefix=["false"], timeout=15):
            pass
    time.sleep(1)
    assert processes.descendants(os.getpid()) == before
