"""Parallel runners for the task list of Algorithm 1, on ipyparallel engines.

Two flavours, the paper's two parallel methods:

``"parfor"`` (Algorithm 3, shared memory)
    local engines and a load-balanced view: tasks go out largest first and each idle engine takes
    the next one, like MATLAB's ``parfor``.
``"mpi"`` (Algorithm 2, distributed memory)
    engines started by ``mpiexec`` and talking over real MPI (mpi4py). Rank 0 is the master: it
    partitions the tasks by the paper's formula for J_p, sends each worker its share with
    ``MPI_Send``, and receives and assembles the results. The ``"dynamic"`` schedule instead hands
    out one task at a time to whichever worker is free (self-scheduling).

A runner only decides *who runs which task*; every task is the same pure function
:func:`irb140.tasks.run_task`, so all methods give identical models by construction.

Clusters are context managers that always stop what they started (controller, engines, mpiexec),
also on errors and Ctrl-C. Everything listens on 127.0.0.1 unless ``ip`` says otherwise. To use
a real cluster instead (ipyparallel's Slurm/PBS/SSH launchers, or ``mpiexec`` across nodes), pass
an existing ``ipyparallel.Client`` or view to :func:`irb140.derivation.derive` as ``view=``.
"""

from __future__ import annotations

import concurrent.futures
import contextlib
import importlib.util
import os
import shutil
import sys
import tempfile
import time
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Iterator, Sequence

from .processes import (MARK, cluster_processes, reap, restore_signals, start_watchdog, stop_on_signals,
                        stop_watchdog)
from .progress import advance_to, progress_bar
from .tasks import run_task, Task, task_list, TaskResult
from .robot import Robot

LOOPBACK = "127.0.0.1"
ASSIGN, RESULT = 11, 12  # MPI message tags
NO_ENGINES_GRACE_S = 3.0  # how long a run waits for an engine to come back before giving up


class ClusterError(RuntimeError):
    """A cluster that could not start, with what is missing and how to fix it.

    A ``RuntimeError``; by the time it is raised every process of the attempt has been stopped.

    Examples
    --------
    >>> issubclass(ClusterError, RuntimeError)
    True
    """


class IncompleteDerivation(RuntimeError):
    """Some tasks did not finish (an engine died and none was left to re-run them).

    Parameters
    ----------
    unfinished : sequence of Task
        The tasks with no result.
    reason : str
        What happened.

    Examples
    --------
    >>> from irb140.tasks import task_list
    >>> error = IncompleteDerivation(task_list(2)[:1], "the last engine died")
    >>> len(error.unfinished)
    1
    """

    def __init__(self, unfinished: Sequence[Task], reason: str):
        self.unfinished = list(unfinished)
        labels = ", ".join(task.label for task in self.unfinished)
        super().__init__(f"{reason}; unfinished tasks: {labels}")


# --- clusters ---------------------------------------------------------------------------------------

def _mpi_rank_environment(ip: str = LOOPBACK) -> dict[str, str]:
    """What the MPI ranks' environment adds for MPICH's UCX device.

    ``UCX_MEM_EVENTS=n``: at ``MPI_Init`` UCX otherwise rewrites the machine code of ``mmap``,
    ``brk`` and ``madvise`` in place (its "bistro" hooks, for a registration cache that shared
    memory and TCP on one machine do not use), while the engine's ZeroMQ threads are already
    calling them; a thread caught on half-written instructions crashes the rank now and then
    (a rank "signaled with Segmentation fault" while starting; openucx/ucx knows the race).
    A value the user set is kept. ``UCX_NET_DEVICES=lo`` keeps the ranks' sockets on 127.0.0.1.

    >>> _mpi_rank_environment()["UCX_MEM_EVENTS"] in ("n", os.environ.get("UCX_MEM_EVENTS"))
    True
    """
    environment = {"UCX_MEM_EVENTS": os.environ.get("UCX_MEM_EVENTS", "n")}
    if ip == LOOPBACK:
        environment["UCX_NET_DEVICES"] = "lo"
    return environment


def mpiexec_path(launcher: str = "gforker") -> Path:
    """The ``mpiexec`` next to the running interpreter (the MPICH wheel puts it there), not PATH's.

    Parameters
    ----------
    launcher : {"gforker", "hydra"}
        ``gforker`` starts every rank on this machine with all listeners on 127.0.0.1; ``hydra``
        is MPICH's default launcher, which can span nodes but listens on every interface.

    Returns
    -------
    pathlib.Path
        Where it is (the cluster checks that it exists before it starts one).

    Examples
    --------
    >>> mpiexec_path().name
    'mpiexec.gforker'
    """
    name = {"gforker": "mpiexec.gforker", "hydra": "mpiexec.hydra"}[launcher]
    return Path(sys.prefix) / "bin" / name


def _check_mpi(launcher: str) -> Path:
    if importlib.util.find_spec("mpi4py") is None:
        raise ClusterError("MPI engines need mpi4py, which is not installed here: pip install mpi4py mpich")
    path = mpiexec_path(launcher)
    if not path.exists():
        raise ClusterError(f"no {path.name} in {path.parent}: install MPICH's wheel with `pip install mpich` "
                           "in this environment (no system MPI is needed)")
    return path


def engine_cap() -> int:
    """The most engines this package starts on this machine: 4 per core.

    More only slow it down: 100 engines on 2 cores took 11 GB and a load of 67 for half a
    second of work.

    Returns
    -------
    int

    Examples
    --------
    >>> engine_cap() == 4 * (os.cpu_count() or 1)
    True
    """
    return 4 * (os.cpu_count() or 1)


def check_engine_count(engines, what: str = "engines", busy: int | None = None):
    """A clear error for an engine count that cannot be started here.

    Warns when more than one engine per core would compute at once.

    Parameters
    ----------
    engines : int
        The count asked for.
    what : str
        The argument named in messages.
    busy : int, optional
        How many of them compute at once (default all; MPI's master rank mostly waits).

    Returns
    -------
    None

    Raises
    ------
    ValueError
        For a count below 1, not a whole number, or above :func:`engine_cap`.

    Examples
    --------
    >>> check_engine_count(0)
    Traceback (most recent call last):
    ...
    ValueError: engines: need at least 1, got 0
    """
    if isinstance(engines, bool) or not isinstance(engines, int):
        raise ValueError(f"{what}: expected a whole number, got {engines!r}")
    if engines < 1:
        raise ValueError(f"{what}: need at least 1, got {engines}")
    if engines > engine_cap():
        raise ValueError(
            f"{what}: {engines} is more than this machine's cap of {engine_cap()} (4 per core, "
            f"{os.cpu_count()} cores); to run that many, start your own cluster (e.g. `ipcluster start -n "
            f"{engines}` on machines that have the cores) and pass its client as view=")
    if (engines if busy is None else busy) > (os.cpu_count() or 1):
        warnings.warn(f"{what}: {engines} engines on {os.cpu_count()} cores; more engines than cores only "
                      "share the same cores", stacklevel=3)


@contextlib.contextmanager
def cluster(engines: int = 2, mpi: bool = False, ip: str = LOOPBACK, timeout: float = 60.0,
            launcher: str = "gforker", engine_prefix: Sequence[str] = ()) -> Iterator:
    """Start an ipyparallel controller and engines; yield a connected ``Client`` (Algorithms 2 and 3's workers).

    With ``mpi=True`` the engines are MPI ranks started by the MPICH ``mpiexec`` of this
    environment. The controller binds ``ip`` (loopback unless asked). The cluster is stopped on
    leaving the block, whatever happened inside it, and it dies with its owner: SIGTERM and
    SIGHUP stop it like an exception, and a watchdog process stops every process it started and
    removes its folder when the owner is killed outright (SIGKILL). Counts above
    :func:`engine_cap` are refused; start such clusters yourself and pass ``view=``.

    Parameters
    ----------
    engines : int
        How many engines (MPI ranks with ``mpi=True``).
    mpi : bool
        Start the engines as one MPI job.
    ip : str
        The address the controller listens on.
    timeout : float
        Seconds to wait for the engines; then a :class:`ClusterError` shows their output.
    launcher : {"gforker", "hydra"}
        MPICH's launcher: ``"gforker"`` keeps everything on 127.0.0.1, ``"hydra"`` does not.
    engine_prefix : sequence of str
        A command to run each local engine under, e.g. ``["ip", "netns", "exec", "hostB"]`` for
        engines in another network namespace (they find the controller through the connection
        files, so they need this file system).

    Returns
    -------
    context manager
        Yields the ``ipyparallel.Client``.

    Raises
    ------
    ClusterError
        When the cluster cannot start (what is missing and how to fix it).

    Examples
    --------
    Not run here (it starts processes)::

        with cluster(2, mpi=True) as client:
            model = derive(datasheet(), method="mpi", view=client[:])
    """
    import ipyparallel as ipp
    from traitlets.config import Config

    check_engine_count(engines, "MPI ranks" if mpi else "engines", busy=engines - 1 if mpi else engines)
    profile_dir = tempfile.mkdtemp(prefix="irb140-ipp-")
    mark = {MARK: profile_dir}  # every process this cluster launches carries it (module text below)
    config = Config()
    config.LocalControllerLauncher.environment = dict(mark)
    config.LocalEngineSetLauncher.environment = dict(mark)
    if mpi:
        config.MPILauncher.mpi_cmd = [str(_check_mpi(launcher))]
        config.MPIEngineSetLauncher.environment = {**_mpi_rank_environment(ip), **mark}
    if engine_prefix:
        config.LocalEngineLauncher.engine_cmd = [*engine_prefix, sys.executable, "-m", "ipyparallel.engine"]
    guard = start_watchdog(profile_dir)
    previous_handlers = stop_on_signals()
    started: dict[int, int] = {}
    client = handle = None
    try:
        handle = ipp.Cluster(n=engines, engines="mpi" if mpi else "local", controller_ip=ip, config=config,
                             profile_dir=profile_dir, log_level=40, shutdown_atexit=True,
                             engine_timeout=int(timeout))
        handle.start_controller_sync()
        try:
            handle.start_engines_sync()
            client = handle.connect_client_sync()
            client.wait_for_engines(engines, timeout=timeout, interactive=False)
        except (TimeoutError, ipp.error.EngineError) as error:
            output = ""
            with contextlib.suppress(Exception):
                output = handle.engine_set.get_output()[-2000:]
            kind = "MPI engines" if mpi else "engines"
            if isinstance(error, ipp.error.EngineError):  # ipyparallel's own error: say it as ours
                reason = f"the {kind} exited before they started ({error})"
                reason += f", run under engine_prefix {list(engine_prefix)}" if engine_prefix else ""
            else:
                reason = f"only {len(client.ids)} of {engines} {kind} started within {timeout:.0f} s"
            raise ClusterError(
                reason + ". "
                "Check that irb140 and ipyparallel import in this interpreter"
                + (", that mpi4py and mpiexec work (`mpiexec -n 2 python -c 'import mpi4py.MPI'`)" if mpi else "")
                + " and that no firewall blocks ports on " + ip + ". Engine output:\n" + output
            ) from None
        started.update(cluster_processes(profile_dir))
        yield client
    finally:
        # everything started for this cluster, also what was re-parented since (an engine whose
        # mpiexec was killed belongs to init now); nothing else the owner runs
        started.update(cluster_processes(profile_dir, started))
        if client is not None:
            with contextlib.suppress(Exception):
                client.close()
        if handle is not None:
            with contextlib.suppress(Exception):
                handle.stop_cluster_sync()
        reap(started)
        shutil.rmtree(profile_dir, ignore_errors=True)
        stop_watchdog(guard)
        restore_signals(previous_handlers)


class Cluster:
    """A started cluster to use across notebook cells; stop it with :meth:`stop` (or ``with``).

    ``Cluster(2)`` starts two local engines, ``Cluster(3, mpi=True)`` three MPI ranks (for
    Algorithm 2: the master, rank 0, and two workers). ``client`` is the connected
    ``ipyparallel.Client``.

    Parameters
    ----------
    engines : int
        Local engines, or MPI ranks with ``mpi=True``.
    mpi : bool
        Start the engines as the ranks of one MPI job (MPICH's ``mpiexec``).
    **options
        As for :func:`cluster`.

    Examples
    --------
    Not run here (it starts processes)::

        cluster = Cluster(2)
        model = derive(datasheet(), method="parfor", view=cluster.client)
        cluster.stop()
    """

    def __init__(self, engines: int = 2, mpi: bool = False, **options):
        self._context = cluster(engines, mpi=mpi, **options)
        self.client = self._context.__enter__()

    def stop(self):
        """Stop the controller and every engine (safe to call twice)."""
        if self._context is not None:
            context, self._context = self._context, None
            context.__exit__(None, None, None)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.stop()


def local_cluster(engines: int = 2, **options):
    """Local engines: the shared-memory, parfor-like flavour of :func:`cluster` (Algorithm 3).

    Parameters
    ----------
    engines : int
        How many engines to start (at most 4 per core).
    **options
        As for :func:`cluster` (``ip``, ``timeout``).

    Returns
    -------
    context manager
        Yields a connected ``ipyparallel.Client``; stops every process it started on exit.

    Examples
    --------
    Not run here (it starts processes)::

        with local_cluster(2) as client:
            model = derive(datasheet(), method="parfor", view=client)
    """
    return cluster(engines, mpi=False, **options)


def mpi_cluster(workers: int = 2, **options):
    """MPI engines for Algorithm 2: ``workers`` worker ranks plus the master, rank 0.

    Parameters
    ----------
    workers : int
        How many worker ranks (the master is one more).
    **options
        As for :func:`cluster` (``launcher``, ``ip``, ``timeout``).

    Returns
    -------
    context manager
        Yields a connected ``ipyparallel.Client`` whose engines are the ranks of one MPI job.

    Examples
    --------
    Not run here (it starts processes)::

        with mpi_cluster(2) as client:
            model = derive(datasheet(), method="mpi", view=client)
    """
    with warnings.catch_warnings():  # cluster() warns, counting the busy ranks
        warnings.simplefilter("ignore")
        check_engine_count(workers, "MPI workers")
    return cluster(workers + 1, mpi=True, **options)


# --- scheduling -------------------------------------------------------------------------------------

def paper_partition(count: int, processes: int) -> list[list[int]]:
    """Algorithm 2's assignment of ``count`` items (0-based) to workers p = 1 .. processes-1.

    The paper writes J_p = {1 + floor((p-1) 6 / numProcs), ..., floor(p 6 / numProcs)} for
    p = 1 .. numProcs-1, which leaves the last columns to nobody (numProcs = 2 would assign only
    columns 1-3). Dividing by the number of *workers*, numProcs - 1, assigns every item exactly
    once; that is what is used here. With more workers than items some get none. With a single
    process there are no workers, and rank 0 does all the work itself (one list).

    Parameters
    ----------
    count : int
        The number of items (6 columns of M).
    processes : int
        numProcs, rank 0 included.

    Returns
    -------
    list of lists of int
        The items of each worker.

    Examples
    --------
    >>> paper_partition(6, 3)
    [[0, 1, 2], [3, 4, 5]]
    """
    if processes < 1:
        raise ValueError(f"processes: need at least 1, got {processes}")
    workers = max(processes - 1, 1)
    return [list(range((p - 1) * count // workers, p * count // workers)) for p in range(1, workers + 1)]


def estimated_costs(robot: Robot, tasks: Sequence[Task], simplify: str) -> list[float]:
    """A cost estimate per task, to send the largest first.

    For ``"trigsimp"`` it is the number of terms of the task's canonical result (``trigsimp``
    time grows with it), read off one quick canonical derivation by columns. Otherwise a fixed
    ranking: C qd, then M by column (column 1 is the largest), then G.

    Parameters
    ----------
    robot : Robot
        The arm.
    tasks : sequence of Task
        The shared task list (:func:`irb140.tasks.task_list`).
    simplify : str
        The level the tasks run at.

    Returns
    -------
    list of float
        One cost per task, in the tasks' order.

    Examples
    --------
    >>> from irb140.arms import datasheet
    >>> from irb140.tasks import task_list
    >>> costs = estimated_costs(datasheet(), task_list(6), "canonical")
    >>> costs[0] > costs[1]
    True
    """
    if simplify != "trigsimp":
        rank = {"Cqd": 3.0, "M": 2.0, "G": 1.0}
        return [rank[t.quantity] * 100 + len(t.rows) - (t.column or 0) for t in tasks]
    n = robot.dof
    terms: dict = {}
    for task in task_list(n, "columns"):
        for key, value in run_task(robot, task, "canonical").entries.items():
            terms[key] = len(value)
            if key[0] == "Cqd":  # split C qd_i by its monomials qd_j qd_k
                for exponents in value.monoms():
                    rates = [int(e) for e in exponents[2 * n:3 * n]]
                    pair = tuple(j for j in range(n) for _ in range(rates[j]))
                    terms[("Cqd", key[1], *pair)] = terms.get(("Cqd", key[1], *pair), 0) + 1
    costs = []
    for task in tasks:
        if task.quantity == "M":
            keys = [("M", i, task.column) for i in task.rows]
        elif task.velocity_pair is not None:
            keys = [("Cqd", i, *task.velocity_pair) for i in task.rows]
        else:
            keys = [(task.quantity, i) for i in task.rows]
        costs.append(float(sum(terms.get(key, 0) for key in keys)))
    return costs


def _largest_first(robot, tasks, simplify):
    costs = estimated_costs(robot, tasks, simplify)
    return [task for _, task in sorted(zip(costs, tasks), key=lambda pair: -pair[0])]


# --- runners ----------------------------------------------------------------------------------------

@dataclass(frozen=True)
class RunLog:
    """Who ran what and the messages exchanged, for the lessons.

    Parameters
    ----------
    assignments : dict
        Task label -> MPI rank.
    messages : list
        The messages, in order.

    Examples
    --------
    >>> RunLog({"M col 1": 1}, []).assignments["M col 1"]
    1
    """

    assignments: dict
    messages: list


def client_of(view):
    """The ``ipyparallel.Client`` behind a client or a view.

    Parameters
    ----------
    view : ipyparallel.Client or View
        What the caller passed as ``view=``.

    Returns
    -------
    ipyparallel.Client

    Examples
    --------
    Not run here (it starts processes)::

        with cluster(2) as client:
            assert client_of(client.load_balanced_view()) is client
    """
    return getattr(view, "client", view)


def load_balanced(view):
    """A load-balanced view over the engines of a client or view.

    Parameters
    ----------
    view : ipyparallel.Client or View
        What the caller passed as ``view=``.

    Returns
    -------
    ipyparallel.LoadBalancedView

    Examples
    --------
    Not run here (it starts processes)::

        with cluster(2) as client:
            results = run_parfor(robot, tasks, "canonical", load_balanced(client))
    """
    import ipyparallel as ipp

    if isinstance(view, ipp.LoadBalancedView):
        return view
    if isinstance(view, ipp.DirectView):
        return view.client.load_balanced_view(view.targets)
    return view.load_balanced_view()


def run_parfor(robot: Robot, tasks: Sequence[Task], simplify: str, view, retries: int = 2,
               progress: bool = True) -> list[TaskResult]:
    """Algorithm 3: map the tasks over a load-balanced view, largest first.

    A task whose engine dies is re-run on the remaining engines (up to ``retries`` times).

    Parameters
    ----------
    robot : Robot
        The arm.
    tasks : sequence of Task
        The shared task list.
    simplify : str
        The level.
    view : ipyparallel.Client or View
        The engines.
    retries : int
        How many times a task whose engine died is tried again.
    progress : bool
        Show a progress bar (after 2 s).

    Returns
    -------
    list of TaskResult

    Raises
    ------
    IncompleteDerivation
        Naming the tasks that could not be run.

    Examples
    --------
    Not run here (it starts processes)::

        with cluster(2) as client:
            results = run_parfor(datasheet(), task_list(6), "canonical", client)
    """
    from ipyparallel import error as ipp_error

    view = load_balanced(view)
    ordered = _largest_first(robot, tasks, simplify)
    attempts = {task: 0 for task in ordered}
    pending = {view.apply_async(run_task, robot, task, simplify): task for task in ordered}
    results: dict[Task, TaskResult] = {}
    failed: dict[Task, str] = {}
    bar = progress_bar(len(ordered), f"parfor ({simplify})", enabled=progress)
    alone_since = None  # when the last engine went away
    try:
        while pending:
            # AsyncResults are futures, resolved by the client's own thread: block on them rather
            # than poll each one's ready(), which took a third of a core from 2-core engines
            done, _ = concurrent.futures.wait(list(pending), timeout=0.5, return_when=concurrent.futures.FIRST_COMPLETED)
            if not done:
                alone_since = None if view.client.ids else (alone_since or time.monotonic())
                if alone_since is not None and time.monotonic() - alone_since > NO_ENGINES_GRACE_S:
                    raise IncompleteDerivation([*pending.values(), *failed], "no engine is left to run them")
                continue
            for ar in done:
                task = pending.pop(ar)
                try:
                    results[task] = ar.get()
                except (ipp_error.EngineError, ipp_error.RemoteError) as error:
                    dead_engine = isinstance(error, ipp_error.EngineError) or "EngineError" in str(error)
                    attempts[task] += 1
                    if dead_engine and attempts[task] <= retries and len(view.client.ids) > 0:
                        pending[view.apply_async(run_task, robot, task, simplify)] = task
                    else:
                        failed[task] = str(error).splitlines()[0] if str(error) else type(error).__name__
            advance_to(bar, len(results))
    except BaseException:
        for ar in pending:  # Ctrl-C or another error: do not leave work running on the engines
            with contextlib.suppress(Exception):
                ar.abort()
        raise
    finally:
        bar.close()
    if failed:
        raise IncompleteDerivation(list(failed), f"{len(failed)} task(s) failed ({next(iter(failed.values()))})")
    return [results[task] for task in tasks]


def mpi_master_worker(robot: Robot, tasks: Sequence[Task], simplify: str, schedule: str = "paper"):
    """Algorithm 2, run on *every* MPI rank (through a DirectView).

    ``schedule="paper"``: rank 0 partitions each quantity's tasks by J_p (:func:`paper_partition`),
    ``MPI_Send`` s each worker its indices, then receives each worker's results.
    ``schedule="dynamic"``: rank 0 sends one task at a time to whichever worker reports back.
    While it waits, rank 0 polls and sleeps instead of spinning, so that it takes no core from
    the workers.

    Parameters
    ----------
    robot : Robot
        The arm.
    tasks : sequence of Task
        The shared task list.
    simplify : str
        The level.
    schedule : {"paper", "dynamic"}
        How rank 0 hands out the work.

    Returns
    -------
    (list of TaskResult, RunLog) or None
        On rank 0 the results and the log; on the workers None.

    Examples
    --------
    Not run here (it starts processes)::

        with cluster(3, mpi=True) as client:
            results, log = run_mpi(robot, tasks, "canonical", client[:])  # calls it on every rank
    """
    from mpi4py import MPI

    comm = MPI.COMM_WORLD
    rank, size = comm.Get_rank(), comm.Get_size()
    try:
        from ipyparallel.datapub import publish_data
    except ImportError:  # not on an ipyparallel engine
        def publish_data(_):
            return None

    def wait_for(source):
        status = MPI.Status()
        while not comm.Iprobe(source=source, tag=RESULT, status=status):
            time.sleep(0.005)
        return comm.recv(source=status.Get_source(), tag=RESULT), status.Get_source()

    if size == 1:  # no workers: the master computes everything itself
        return [run_task(robot, task, simplify) for task in tasks], RunLog({t.label: 0 for t in tasks}, [])
    if rank != 0:
        if schedule == "paper":
            indices = comm.recv(source=0, tag=ASSIGN)
            comm.send([run_task(robot, tasks[i], simplify) for i in indices], dest=0, tag=RESULT)
        else:
            while (index := comm.recv(source=0, tag=ASSIGN)) is not None:
                comm.send(run_task(robot, tasks[index], simplify), dest=0, tag=RESULT)
        return None

    messages, assignments, results = [], {}, {}
    workers = size - 1
    if schedule == "paper":
        # the paper partitions the columns of M; G and C qd are shared out the same way after them
        shares = {p: [] for p in range(1, size)}
        for in_group in (lambda t: t.quantity == "M", lambda t: t.quantity != "M"):
            group = [i for i, task in enumerate(tasks) if in_group(task)]
            for p, part in enumerate(paper_partition(len(group), size), start=1):
                shares[p] += [group[k] for k in part]
        for p, indices in shares.items():
            comm.send(indices, dest=p, tag=ASSIGN)
            messages.append(f"rank 0 -> rank {p}: MPI_Send of {len(indices)} task(s) "
                            f"[{', '.join(tasks[i].label for i in indices)}]")
        for _ in range(workers):
            batch, source = wait_for(MPI.ANY_SOURCE)
            messages.append(f"rank {source} -> rank 0: MPI_Send of {len(batch)} result(s)")
            for result in batch:
                results[result.task] = result
                assignments[result.task.label] = source
            publish_data({"done": len(results), "total": len(tasks)})
    else:
        queue = list(range(len(tasks)))
        active = 0
        for p in range(1, size):
            comm.send(queue.pop(0) if queue else None, dest=p, tag=ASSIGN)
            active += 1 if p <= len(tasks) else 0
        while active:
            result, source = wait_for(MPI.ANY_SOURCE)
            results[result.task] = result
            assignments[result.task.label] = source
            if queue:
                comm.send(queue.pop(0), dest=source, tag=ASSIGN)
            else:
                comm.send(None, dest=source, tag=ASSIGN)  # no more work: the worker stops
                active -= 1
            publish_data({"done": len(results), "total": len(tasks)})
        messages.append(f"rank 0 handed out {len(tasks)} tasks one at a time to {workers} workers")
    return [results[task] for task in tasks], RunLog(assignments, messages)


def run_mpi(robot: Robot, tasks: Sequence[Task], simplify: str, view, schedule: str = "paper",
            progress: bool = True) -> tuple[list[TaskResult], RunLog]:
    """Run :func:`mpi_master_worker` on every engine of a view (all must be MPI ranks of one job).

    Parameters
    ----------
    robot : Robot
        The arm.
    tasks : sequence of Task
        The shared task list.
    simplify : str
        The level.
    view : ipyparallel.Client or DirectView
        The MPI engines.
    schedule : {"paper", "dynamic"}
        As for :func:`mpi_master_worker`.
    progress : bool
        Show a progress bar (after 2 s).

    Returns
    -------
    (list of TaskResult, RunLog)

    Raises
    ------
    ValueError
        For a schedule that is not ``"paper"`` or ``"dynamic"``.

    Examples
    --------
    Not run here (it starts processes)::

        with cluster(3, mpi=True) as client:
            results, log = run_mpi(datasheet(), task_list(6), "canonical", client)
    """
    from ipyparallel import error as ipp_error

    if schedule not in ("paper", "dynamic"):
        raise ValueError(f"schedule: {schedule!r} is not 'paper' or 'dynamic'")
    if schedule == "dynamic":
        tasks_to_send = _largest_first(robot, tasks, simplify)
    else:
        tasks_to_send = list(tasks)
    direct = client_of(view)[:]
    try:
        answers = direct.apply_sync(_mpi_rank_and_size)
    except (ipp_error.EngineError, ipp_error.CompositeError) as error:  # a rank died before the run began
        raise IncompleteDerivation(tasks, f"an MPI rank failed before the run began ({str(error).splitlines()[0]})") from None
    ranks, sizes = [rank for rank, _ in answers], {size for _, size in answers}
    if len(sizes) != 1 or sorted(ranks) != sorted(set(ranks)) or not set(ranks) <= set(range(max(sizes))):
        raise ClusterError(f"the engines are not the ranks of one MPI job (ranks {ranks}); start them with mpi_cluster")
    missing = sorted(set(range(sizes.pop())) - set(ranks))
    if missing:  # the job has more ranks than answered: one died (its engine already unregistered)
        raise IncompleteDerivation(tasks, f"MPI rank(s) {missing} stopped before the run began, and MPI cannot go "
                                          "on without them")
    async_result = direct.apply_async(mpi_master_worker, robot, tasks_to_send, simplify, schedule)
    bar = progress_bar(len(tasks), f"mpi ({simplify})", enabled=progress)
    engines = set(direct.targets if isinstance(direct.targets, list) else client_of(view).ids)
    gone_since = None
    try:
        while not async_result.ready():
            time.sleep(0.1)
            # one rank gone and the others wait for its messages forever: say so instead
            missing = engines - set(client_of(view).ids)
            gone_since = (gone_since or time.monotonic()) if missing else None
            if gone_since is not None and time.monotonic() - gone_since > NO_ENGINES_GRACE_S:
                with contextlib.suppress(Exception):
                    async_result.abort()
                raise IncompleteDerivation(tasks, f"MPI rank engine(s) {sorted(missing)} stopped, and MPI cannot go on "
                                                  "without them (the other ranks stay busy until their cluster stops)")
            data = async_result.data
            master = data[ranks.index(0)] if isinstance(data, list) and data else {}
            advance_to(bar, (master or {}).get("done", 0))
        try:
            outputs = async_result.get()
        except (ipp_error.EngineError, ipp_error.CompositeError) as error:
            raise IncompleteDerivation(tasks, f"an MPI rank failed ({str(error).splitlines()[0]})") from None
    except KeyboardInterrupt:
        with contextlib.suppress(Exception):
            async_result.abort()
        raise
    finally:
        bar.close()
    results, log = outputs[ranks.index(0)]
    order = {task: k for k, task in enumerate(tasks)}
    return sorted(results, key=lambda r: order[r.task]), log


def _mpi_rank_and_size():
    """This engine's MPI rank and the size of its job ((-1, 0) where there is no MPI)."""
    try:
        from mpi4py import MPI
    except ImportError:
        return -1, 0
    return MPI.COMM_WORLD.Get_rank(), MPI.COMM_WORLD.Get_size()

__all__ = [
    "check_engine_count", "client_of", "Cluster", "cluster", "ClusterError", "engine_cap", "estimated_costs",
    "IncompleteDerivation", "load_balanced", "local_cluster", "LOOPBACK", "mpi_cluster", "mpi_master_worker",
    "mpiexec_path", "NO_ENGINES_GRACE_S", "paper_partition", "run_mpi", "run_parfor", "RunLog",
]
