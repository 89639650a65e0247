"""Parallel derivation on real ipyparallel clusters: local engines (parfor) and MPI ranks (Algorithm 2)."""

import os
import signal
import subprocess
import sys
import threading

import pytest

from irb140 import parallel, processes
from irb140.derivation import derive
from irb140.tasks import task_list
from irb140.arms import datasheet, paper, random_chain

from conftest import listening_addresses, stack_processes

os.environ.setdefault("IPP_NONINTERACTIVE", "1")


@pytest.fixture(scope="module")
def local_engines():
    with parallel.local_cluster(2) as client:
        yield client


@pytest.fixture(scope="module")
def mpi_engines():
    with parallel.mpi_cluster(2) as client:
        yield client


def same_model(a, b):
    return a.M == b.M and a.Cqd == b.Cqd and a.G == b.G


@pytest.mark.parametrize("processes", range(1, 11))
@pytest.mark.parametrize("count", [1, 2, 6, 21])
def test_paper_partition_assigns_every_column_exactly_once(processes, count):
    parts = parallel.paper_partition(count, processes)
    assert len(parts) == max(processes - 1, 1)
    assert sorted(i for part in parts for i in part) == list(range(count))
    assert all(part == list(range(part[0], part[-1] + 1)) for part in parts if part)  # contiguous J_p


def test_paper_partition_for_two_workers_splits_the_columns_in_halves():
    assert parallel.paper_partition(6, 3) == [[0, 1, 2], [3, 4, 5]]
    assert parallel.paper_partition(6, 8)[0] == []  # more workers than columns: some get none


@pytest.mark.parametrize("robot", [paper(), datasheet()], ids=["paper", "datasheet"])
def test_all_three_methods_give_identical_canonical_models(robot, irb140_models, local_engines, mpi_engines):
    sequential = irb140_models["paper" if "paper" in robot.name else "datasheet"]
    for granularity in ("columns", "entries"):
        parfor = derive(robot, method="parfor", view=local_engines, granularity=granularity, count_ops=False)
        mpi = derive(robot, method="mpi", view=mpi_engines, granularity=granularity, count_ops=False)
        assert same_model(parfor, sequential) and same_model(mpi, sequential)
        assert (parfor.method, mpi.method) == ("parfor", "mpi")


def test_trigsimp_level_in_parallel_has_the_same_canonical_form(local_engines, mpi_engines):
    # trigsimp may choose different (equal) forms in different processes, so compare the unique
    # canonical forms of the results
    robot = random_chain(3, seed=4)
    expected = derive(robot, count_ops=False)
    for model in (derive(robot, simplify="trigsimp", method="parfor", view=local_engines, count_ops=False),
                  derive(robot, simplify="trigsimp", method="mpi", view=mpi_engines, schedule="dynamic",
                         granularity="entries", count_ops=False)):
        trig, M, Cqd, G = model.canonical_ring()
        to_expr = lambda p: trig.to_expr(p, model.q, model.qd, model.qdd)  # noqa: E731
        assert [to_expr(x) for row in M for x in row] == list(expected.M)
        assert [to_expr(x) for x in Cqd] == list(expected.Cqd) and [to_expr(x) for x in G] == list(expected.G)


MMAP_CODE = """import ctypes
mmap_code = ctypes.string_at(ctypes.cast(ctypes.CDLL(None).mmap, ctypes.c_void_p).value, 16).hex()"""  # libc's mmap


def test_mpi_ranks_keep_libc_s_own_mmap_code(mpi_engines):
    # MPICH's UCX rewrites mmap in place at MPI_Init unless UCX_MEM_EVENTS=n, racing the engine's
    # ZeroMQ threads (a rank crashed with SIGSEGV while starting, once in a CI run)
    plain = subprocess.run([sys.executable, "-c", MMAP_CODE + "\nprint(mmap_code)"],
                           capture_output=True, text=True, check=True).stdout.strip()
    mpi_engines[:].execute(MMAP_CODE, block=True)
    ranks = mpi_engines[:].pull("mmap_code", block=True)
    assert ranks == [plain] * 3, f"libc's mmap starts {plain}; on the ranks {ranks} (a jump: UCX's hooks)"


def test_mpi_master_sends_each_worker_its_share(mpi_engines):
    tasks = task_list(6, "columns")
    results, log = parallel.run_mpi(paper(), tasks, "canonical", mpi_engines, progress=False)
    assert [r.task for r in results] == tasks
    assert sorted(rank for rank, _ in mpi_engines[:].apply_sync(parallel._mpi_rank_and_size)) == [0, 1, 2]
    # J_1 = columns 1-3 to rank 1, J_2 = columns 4-6 to rank 2; G and C qd shared out after them
    assert {log.assignments[f"M[{','.join(str(r) for r in range(j, 7))}; {j}]"] for j in (1, 2, 3)} == {1}
    assert {log.assignments[f"M[{','.join(str(r) for r in range(j, 7))}; {j}]"] for j in (4, 5, 6)} == {2}
    assert sum("rank 0 -> rank" in m for m in log.messages) == 2
    assert sum("-> rank 0" in m for m in log.messages) == 2


def test_an_existing_client_or_view_is_accepted(local_engines):
    robot = random_chain(2, seed=1)
    expected = derive(robot, count_ops=False)
    for view in (local_engines, local_engines[:], local_engines.load_balanced_view()):
        assert same_model(derive(robot, method="parfor", view=view, count_ops=False), expected)


@pytest.mark.parametrize("mpi", [False, True], ids=["local", "mpi"])
def test_every_listener_is_on_loopback(mpi):
    with parallel.cluster(2, mpi=mpi) as client:
        pids = processes.descendants(os.getpid())
        assert len(client.ids) == 2
        sockets = listening_addresses(pids)
        assert sockets, "the controller should be listening"
        wide = [s for s in sockets if not s.startswith("127.")]
        assert not wide, f"listeners beyond loopback: {wide}"


def test_an_engine_that_dies_mid_derivation_has_its_tasks_rerun():
    robot = datasheet()
    expected = derive(robot, count_ops=False)
    with parallel.local_cluster(2) as client:
        victim = client[1].apply_sync(os.getpid)
        progress = {"done": 0}
        view = client.load_balanced_view()
        original_apply = view.apply_async

        def apply_and_kill_once(*args, **kwargs):  # kill an engine once work is under way
            progress["done"] += 1
            if progress["done"] == 40:
                threading.Timer(0.5, os.kill, (victim, signal.SIGKILL)).start()
            return original_apply(*args, **kwargs)
        view.apply_async = apply_and_kill_once
        model = derive(robot, method="parfor", view=view, granularity="entries", count_ops=False)
        assert same_model(model, expected)
        assert len(client.ids) == 1


def test_a_failing_task_is_reported_by_name(local_engines):
    from irb140.robot import robot_from_rows
    odd = robot_from_rows("odd twist", [[0.1, 0, 0.3, 0]], [1], [[0, 0, 0]], [[1, 1, 1]])
    # derive() refuses this robot up front; the runner itself must name the task that failed remotely
    with pytest.raises(parallel.IncompleteDerivation, match=r"unfinished tasks: .*M\[1; 1\]"):
        parallel.run_parfor(odd, task_list(1), "canonical", local_engines, progress=False)


def test_engines_that_do_not_start_in_time_give_a_clear_error():
    with pytest.raises(parallel.ClusterError, match=r"of 2 engines started within 0 s"):
        with parallel.local_cluster(2, timeout=0.01):
            pass


def test_missing_mpiexec_says_how_to_install_it(monkeypatch, tmp_path):
    monkeypatch.setattr(parallel.sys, "prefix", str(tmp_path))
    with pytest.raises(parallel.ClusterError, match=r"no mpiexec.gforker in .*pip install mpich"):
        with parallel.mpi_cluster(1):
            pass


def test_missing_mpi4py_says_how_to_install_it(monkeypatch):
    real_find_spec = parallel.importlib.util.find_spec
    monkeypatch.setattr(parallel.importlib.util, "find_spec",
                        lambda name, *a: None if name == "mpi4py" else real_find_spec(name, *a))
    with pytest.raises(parallel.ClusterError, match="need mpi4py.*pip install mpi4py mpich"):
        with parallel.mpi_cluster(1):
            pass


def test_interrupt_inside_the_block_stops_the_cluster():
    before = set(stack_processes())
    with pytest.raises(KeyboardInterrupt):
        with parallel.local_cluster(1) as client:
            assert len(client.ids) == 1
            raise KeyboardInterrupt
    assert set(stack_processes()) - before == set()


def test_unknown_method_is_refused():
    with pytest.raises(ValueError, match="method: 'gpu' is not one of"):
        derive(paper(), method="gpu")


def test_sigterm_to_the_process_stops_its_cluster(tmp_path):
    script = tmp_path / "hold.py"
    script.write_text(
        "import os, sys, time\n"
        "from irb140 import parallel\n"
        "with parallel.local_cluster(1) as client:\n"
        "    print(os.getpid(), flush=True)\n"
        "    time.sleep(120)\n")
    before = set(stack_processes())
    process = subprocess.Popen([sys.executable, str(script)], stdout=subprocess.PIPE, text=True,
                               env={**os.environ, "IPP_NONINTERACTIVE": "1"})
    try:
        process.stdout.readline()  # the cluster is up
        assert set(stack_processes()) - before
        process.send_signal(signal.SIGTERM)
        assert process.wait(timeout=60) == 128 + signal.SIGTERM
    finally:
        process.kill()
    assert set(stack_processes()) - before == set()
