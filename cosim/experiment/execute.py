"""Executing the runs of a sweep: the run function, the worker-side wrapper, and the two
pools it runs on (local processes, or a Dask distributed cluster).

Local processes (the default) are a ``concurrent.futures.ProcessPoolExecutor`` with the
"spawn" start method (a fresh interpreter per worker: nothing of the parent's FMU or
thread state is inherited). A worker that dies breaks that pool for every run in flight.
The workers end with the sweep's process, also when it is killed (``_die_with_parent``).

With a scheduler address the runs go to a ``dask.distributed`` cluster through
``Client.get_executor()``. There the scheduler reschedules a run whose worker died and
gives up with ``KilledWorker`` after ``distributed.scheduler.allowed-failures`` deaths
(a scheduler setting, default 3), also for the runs queued on that worker.

Either way a run lost with a worker together with other runs is run again alone, so that
only the run that kills its worker is recorded as failed (see ``dispatch``).

In both cases only the sweep's process writes the index; a worker writes the run's folder
(staged: under a temporary name, renamed into place when complete, cosim.outputs.staging) and
returns its outcome.
"""
import ctypes
import multiprocessing
import os
import signal
import socket
import threading
import time
import traceback
from collections import deque
from contextlib import contextmanager
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from pathlib import Path

from cosim.experiment import spec as experiment_spec
from cosim.outputs.staging import staged


class PoolError(RuntimeError):
    """The pool cannot run the sweep (no scheduler, no workers, workers that cannot run
    the project's code or do not see the output folder)."""


# -- the run function ------------------------------------------------------------------
class CaseRunner:
    """Runs one case with ``cosim.master.simulate`` and writes its folder with
    ``cosim.runs.save`` (the time series, summary.json with what ran, the PNGs, as
    ``outputs`` and ``timeseries`` say), as the command line does; a run an FMU stops leaves its time series
    and a summary saying so.

    Parameters
    ----------
    backend : str
        "fmi" (the built FMUs through fmpy) or "direct" (the FMU classes in-process).
    outputs : str
        What each run writes, a key of ``cosim.outputs.run_summary.OUTPUTS`` ("all", "data",
        "summary").
    timeseries : str
        Its time series file, a key of ``cosim.outputs.time_series.TIMESERIES`` ("csv",
        "parquet", "both").
    """

    def __init__(self, backend="fmi", outputs="all", timeseries="csv"):
        if backend not in experiment_spec.BACKENDS:
            raise ValueError(f"backend {backend!r} is unknown: valid backends are "
                             f"{', '.join(experiment_spec.BACKENDS)}")
        if outputs not in experiment_spec.OUTPUTS:
            raise ValueError(f"outputs {outputs!r} is unknown: valid are "
                             f"{', '.join(experiment_spec.OUTPUTS)}")
        self.backend = backend
        self.outputs = outputs
        self.timeseries = timeseries

    def version(self):
        """The model version (cosim.build.model_version)."""
        from cosim.build import model_version
        return model_version()

    def prepare(self):
        """Build the FMUs (once, before dispatch; each worker extracts them itself)."""
        from cosim.build import ensure_all
        ensure_all()

    def check(self, spec):
        """SpecError for a soil set or FMU parameter the model does not have, or for a
        run that cannot run: its case out of range or longer than a run may be
        (master.check_run_size; issue 25: speed 0.001 m/h, step 1e-7 s or a 1e9 m
        section passed `plan` and failed only as runs)."""
        from fmpy import read_model_description

        from cosim import master, systems
        from cosim.build import ensure_fmu
        parameters = {}
        rovers = spec.values_of("rover") or ["planar"]
        fmus = {fmu for rover in rovers for fmu in systems.SYSTEMS[rover].instances.values()}
        for fmu in sorted(fmus):
            md = read_model_description(str(ensure_fmu(fmu)))
            parameters[fmu] = {v.name: v.type for v in md.modelVariables
                               if v.causality == "parameter"}
        experiment_spec.check_against_model(spec, parameters, master.soil_codes())
        codes = master.soil_codes()
        # what the checks depend on (the settings are checked against the model above):
        # each combination of the case fields once, not every seed of it
        for p in spec.case_combinations():
            case = master.Case(**p)
            try:
                systems.parameters(case, codes)
                master.check_run_size(case)
            except ValueError as exc:
                run = experiment_spec.Run(p, spec.backend, experiment_spec.run_key(p, spec.backend))
                raise experiment_spec.SpecError(f"run {run.folder_name}: {exc}") from None

    def __call__(self, parameters, folder):
        """Run one case into ``folder``; returns its summary figures."""
        from cosim import master, runs, systems
        from cosim.outputs import run_summary
        case = master.Case(**parameters)
        backend = master.FmiBackend() if self.backend == "fmi" else master.DirectBackend()
        try:
            result = systems.simulate(case, backend, record=runs.streamed_record(
                Path(folder), case, self.outputs, self.timeseries))
        except master.SimulationFailed as exc:
            runs.save_failure(exc.result, Path(folder), runs.run_record(case, self.backend), exc)
            raise
        try:
            return runs.save(result, Path(folder), runs.run_record(case, self.backend),
                             self.outputs)
        except run_summary.NoAnalysisWindow as exc:  # kept as a failed run, its record with it
            runs.save_failure(result, Path(folder), runs.run_record(case, self.backend), exc)
            raise


# -- worker side -----------------------------------------------------------------------
def worker_name():
    return f"{socket.gethostname()}:{os.getpid()}"


class ModelChanged(RuntimeError):
    """The model sources changed while the sweep ran: its runs would mix two models."""


def execute(runner, run, runs_dir, version):
    """Run ``run`` in a worker and move its folder into place; returns the outcome dict
    ("status", "summary", "error", "wall_time_s", "worker"). An exception of the run
    is its outcome ("failed", with the message; the traceback goes to error.txt).
    ModelChanged if the worker's model is not of ``version`` (the sweep's)."""
    found = runner.version()
    if found != version:
        raise ModelChanged(f"the model sources changed while the sweep ran (version "
                           f"{version[:12]} at its start, {found[:12]} in worker "
                           f"{worker_name()}): the sweep stops; run it again into a new "
                           "output folder")
    # a folder already there was left by an interrupted sweep, or is a failed run retried
    with staged(Path(runs_dir) / run.folder_name) as partial:
        start = time.perf_counter()
        try:
            summary = runner(run.parameters, partial)
            status, error = "done", None
        except Exception as exc:  # the run's own failure is a result of the sweep
            summary, status, error = None, "failed", f"{type(exc).__name__}: {exc}"
            (partial / "error.txt").write_text(traceback.format_exc())
        elapsed = time.perf_counter() - start
    return {"status": status, "summary": summary, "error": error, "wall_time_s": elapsed,
            "worker": worker_name()}


def died(reason):
    """Outcome of a run whose worker process died."""
    return {"status": "failed", "summary": None, "wall_time_s": None, "worker": None,
            "error": f"the worker process died while running this case ({reason}); "
                     "other runs are not affected"}


def _worker_check(runner, runs_dir):
    """Run on the workers before dispatch: the worker's model version and whether it
    sees the output folder."""
    return {"version": runner.version(), "sees_output": Path(runs_dir).is_dir()}


#: prctl(2) option: the signal the kernel sends this process when its parent dies.
PR_SET_PDEATHSIG = 1
#: How often a worker without prctl looks whether its parent is alive [s].
PARENT_POLL = 1.0


def _die_with_parent(parent):
    """End this worker when the sweep's process ``parent`` (its pid) dies, even by
    SIGKILL, which leaves the pool no chance to stop it: on Linux the kernel sends
    SIGKILL (prctl PR_SET_PDEATHSIG; it fires when the thread that started the worker
    ends, and LocalPool starts its workers from the sweep's main thread, in submit);
    elsewhere a daemon thread polls the parent pid."""
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        if libc.prctl(PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0) != 0:
            raise OSError(ctypes.get_errno(), "prctl")
    except (OSError, AttributeError):  # not Linux
        def watch():
            while os.getppid() == parent:
                time.sleep(PARENT_POLL)
            os._exit(1)
        threading.Thread(target=watch, name="parent-watch", daemon=True).start()
    if os.getppid() != parent:  # died before the above took effect
        os._exit(1)


def _worker_init(parent):
    """Worker initializer: Ctrl-C is the sweep's to handle (it stops the workers); the
    worker ends with the sweep's process (_die_with_parent). The worker started with
    SIGINT blocked (_signals_held): ignored now, it is unblocked, and a Ctrl-C held
    while the worker started is dropped."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    if hasattr(signal, "pthread_sigmask"):
        signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT})
    _die_with_parent(parent)


@contextmanager
def _signals_held():
    """A block during which this thread holds SIGINT back (where the platform has
    pthread_sigmask): the worker processes it starts inherit the mask, so a Ctrl-C while
    they start (before _worker_init ignores it) cannot end them with a traceback of their
    own (issue 25: multiprocessing's spawn bootstrap printed a KeyboardInterrupt or the
    EOF of its stopped parent after the sweep's one line); this process gets a Ctrl-C
    held back when the block ends."""
    if not hasattr(signal, "pthread_sigmask"):
        yield
        return
    old = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, old)


# -- pools -----------------------------------------------------------------------------
class LocalPool:
    """``workers`` local processes (ProcessPoolExecutor, spawn)."""

    def __init__(self, workers=None):
        self.workers = self.check_workers(workers)
        self._executor = self._new()

    @staticmethod
    def check_workers(workers):
        """The number of workers (default: one per CPU); ValueError if not >= 1."""
        if workers is None:
            return os.cpu_count() or 1
        if not isinstance(workers, int) or isinstance(workers, bool) or workers < 1:
            raise ValueError(f"number of workers {workers!r} is out of range: must be an "
                             "integer >= 1")
        return workers

    def _new(self):
        """The executor; PoolError where the machine cannot give it its semaphores
        (multiprocessing's locks live in /dev/shm: a read-only or missing one, as in some
        containers, fails here)."""
        try:
            return ProcessPoolExecutor(self.workers,
                                       mp_context=multiprocessing.get_context("spawn"),
                                       initializer=_worker_init, initargs=(os.getpid(),))
        except OSError as exc:
            raise PoolError(f"local worker processes cannot be started: {exc} (Python's "
                            "multiprocessing needs a writable /dev/shm; or run on a Dask "
                            "cluster with --scheduler)") from None

    def describe(self):
        return f"{self.workers} local worker process{'es' if self.workers > 1 else ''}"

    def capacity(self):
        """Runs in flight at once: one per worker, so a broken pool names few suspects."""
        return self.workers

    def submit(self, fn, *args):
        with _signals_held():  # a submit may start a worker (spawned on demand)
            return self._executor.submit(fn, *args)

    def death(self, exc):
        """Why the worker died, if ``exc`` says one did (a broken pool), else None."""
        if isinstance(exc, BrokenProcessPool):
            return "the process ended abruptly: a crash in native code, a signal or out of memory"
        return None

    def restart(self):
        """A fresh pool after a worker died (a broken pool takes no more runs)."""
        self._executor.shutdown(wait=True, cancel_futures=True)
        self._executor = self._new()

    def preflight(self, runner, runs_dir):
        """PoolError unless a worker starts and can run ``runner`` (a spawned process
        imports the runner's module and the main script anew)."""
        try:
            self.submit(_worker_check, runner, str(runs_dir)).result()
        except BrokenProcessPool:
            self.restart()
            raise PoolError("the local worker processes die as they start: run the sweep "
                            "from an importable script or module (the 'spawn' start "
                            "method imports the main script in every worker)") from None
        except Exception as exc:
            raise PoolError(f"a local worker cannot run the sweep: {type(exc).__name__}: "
                            f"{exc}") from None

    def close(self, interrupted=False):
        if interrupted:  # do not wait for runs in flight: their results are not recorded
            for process in list(getattr(self._executor, "_processes", {}).values()):
                process.terminate()
        self._executor.shutdown(wait=True, cancel_futures=True)


class DaskPool:
    """The workers of a Dask distributed cluster at ``address``."""

    def __init__(self, address, timeout=30.0):
        from distributed import Client
        self.address = address
        try:
            self._client = Client(address, timeout=timeout)
        except (OSError, TimeoutError, ValueError) as exc:
            raise PoolError(f"cannot connect to the Dask scheduler at {address!r}: {exc}") from None
        try:
            self._client.wait_for_workers(1, timeout=timeout)
        except TimeoutError:
            self._client.close()
            raise PoolError(f"the Dask scheduler at {address!r} has no workers "
                            f"(waited {timeout:g} s)") from None
        self._executor = self._client.get_executor(pure=False)

    def describe(self):
        n = sum(self._client.nthreads().values())
        return f"Dask cluster {self.address} ({n} worker thread{'s' if n > 1 else ''})"

    def capacity(self):
        """Twice the cluster's threads, re-read each time (workers may come and go)."""
        return max(2 * sum(self._client.nthreads().values()), 1)

    def submit(self, fn, *args):
        with _signals_held():  # a submit may start a worker (spawned on demand)
            return self._executor.submit(fn, *args)

    def death(self, exc):
        """Why the worker died, if ``exc`` says one did (the scheduler gave up on the
        run: KilledWorker), else None."""
        from distributed.scheduler import KilledWorker
        return f"KilledWorker: {exc}" if isinstance(exc, KilledWorker) else None

    def restart(self):
        """Nothing to do: the cluster's nannies restart dead workers."""

    def preflight(self, runner, runs_dir):
        """PoolError unless every worker has one thread, runs the same model and sees the
        output folder.

        One thread per worker process: the FMUs run inside the worker's own Python
        interpreter, so threads would not run in parallel, and fmpy's native logger is
        one per process (messages of concurrent runs would mix)."""
        threaded = {w: n for w, n in self._client.nthreads().items() if n != 1}
        if threaded:
            raise PoolError(f"Dask workers {threaded} have more than one thread: start them "
                            "with one thread each and as many processes as cores, e.g. "
                            "'dask worker ADDRESS --nthreads 1 --nworkers 4'")
        try:
            info = self._client.run(_worker_check, runner, str(runs_dir))
        except Exception as exc:  # a worker without the project cannot even unpickle it
            raise PoolError(f"the Dask workers cannot run this project's code ({exc}): "
                            "install the project on every worker (pip install -e .)") from None
        version = runner.version()
        for worker, found in info.items():
            if found["version"] != version:
                raise PoolError(f"Dask worker {worker} has other model sources (version "
                                f"{found['version'][:12]}, here {version[:12]})")
            if not found["sees_output"]:
                raise PoolError(f"Dask worker {worker} does not see the output folder "
                                f"{str(runs_dir)!r}: it must be on a file system shared by "
                                "all workers")

    def close(self, interrupted=False):
        self._executor.shutdown(wait=not interrupted)
        self._client.close()


# -- dispatch --------------------------------------------------------------------------
def dispatch(pool, runner, runs, runs_dir, version, on_outcome):
    """Run every run of ``runs`` on ``pool``; ``on_outcome(run, outcome)`` for each, in
    the order they finish. ``version`` is the model version of the sweep (ModelChanged
    when a worker has another).

    A worker that dies can take other runs with it: a local pool fails every run in
    flight, a Dask scheduler the runs queued on that worker. When one run is lost it is
    the one that killed its worker and is recorded as failed; when several are, they are
    run again one at a time, which finds it, and the others complete.
    """
    queue = deque(runs)
    suspects = deque()  # lost with a worker among others: run again one at a time
    lost = []  # (run, reason) lost with a worker since the last restart
    running = {}  # future -> (run, is a suspect)
    broken = False  # the pool refused a run: a worker died

    def submit(run, alone):
        """Submit ``run``; False if the pool is broken (the run did not start)."""
        try:
            future = pool.submit(execute, runner, run, str(runs_dir), version)
        except Exception as exc:
            if pool.death(exc) is None:
                raise
            return False
        running[future] = (run, alone)
        return True

    while queue or suspects or running:
        if not (lost or broken) and not any(alone for _, alone in running.values()):
            if suspects:
                if not submit(suspects[0], True):
                    broken = True
                else:
                    suspects.popleft()
            else:
                while queue and len(running) < pool.capacity():
                    if not submit(queue[0], False):
                        broken = True
                        break
                    queue.popleft()
        if running:
            done, _ = wait(list(running), return_when=FIRST_COMPLETED)
        else:
            done = ()
        for future in done:
            run, _ = running.pop(future)
            try:
                outcome = future.result()
            except ModelChanged:
                raise
            except Exception as exc:
                reason = pool.death(exc)
                if reason is not None:
                    lost.append((run, reason))
                    continue
                outcome = {"status": "failed", "summary": None, "wall_time_s": None,
                           "worker": None, "error": f"{type(exc).__name__}: {exc}"}
            on_outcome(run, outcome)
        if (lost or broken) and not running:
            if len(lost) == 1:
                on_outcome(lost[0][0], died(lost[0][1]))
            else:
                suspects.extend(run for run, _ in lost)
            lost = []
            broken = False
            pool.restart()
