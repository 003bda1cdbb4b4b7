"""The process that draws a run's PNGs beside the co-simulation (:class:`PlotProcess`).

This module imports nothing but the standard library (and cosim.outputs, which imports
nothing else either), so that ``cosim/run.py`` can start the process before its own
imports (numpy, fmpy, the master: about 0.5 s), and the process has imported matplotlib
and made the blank figures by the time the run is done.
The drawing itself is :func:`cosim.outputs.run_plots.write_plots`, in the process.
"""
import os
import pickle
import signal
import subprocess
import sys
import threading
import time
import traceback

from cosim.outputs import PLOT_GROUPS


class PlotProcess:
    """:func:`write_plots` in another Python process, started before the co-simulation:
    importing matplotlib and making the blank figures (blank_figures, about a quarter of
    the drawing's cost) run on the machine's other core beside the co-simulation, and
    the two groups of PLOT_GROUPS are then drawn in parallel beside the CSV that this
    process writes. Where the platform forks (FORK), one process imports
    matplotlib and, when the run arrives, forks a copy of itself for the second group
    (draw_groups); that process is itself a forked copy of this one (_Copy: no new
    interpreter to start; a new Python where other threads run). Elsewhere one new
    Python per group, each importing matplotlib.

    :meth:`send` hands a run over (a PlotRecord: the process does not import
    cosim.master), :meth:`wait` waits for its PNGs. A process that is never sent a run
    ends by itself when this one ends (it reads an empty input).

    The processes run at a lower priority (NICENESS, where the platform has os.nice):
    their imports then take only the time the co-simulation leaves. Measured on this
    2-core machine (shared with other work), whole default command, 6 rounds each in
    turn against two processes that each imported cosim.master and matplotlib: CPU time
    of the plot processes (imports and the four PNGs) median 3.2 to 3.7 s against 5.6 to
    5.7 s; whole command at a load average of 3 to 4 median 7.9 s against 10.6 s (from
    the end of the co-simulation 3.2 s against 6.1 s), at a load average of 2.5 to 2.9
    median 7.4 s against 7.5 s (the imports then end before the co-simulation either way).
    Once the co-simulation took 1.1 s instead of 2 to 3 s (the compiled FMU steps), the
    imports ended after it: cosim/run.py now starts this process before its own imports
    (started_early), the process makes its blank figures until the run comes and ends
    without the interpreter's teardown. Timed inside one default run (load average 1):
    co-simulation done at 1.9 s, the process's imports at 1.8 to 2.0 s, the run read at
    2.1 to 2.4 s, the PNGs done 0.65 to 0.75 s later (1.0 to 1.2 s later without the
    blank figures and with the teardown). Started as a forked copy instead of a new
    Python, 8 rounds each in turn (load average 1.6 to 1.8): whole command median 2.02 s
    against 2.26 s and 2.36 s against 2.48 s, CPU time 3.7 s against 4.2 s and 4.4 s
    against 4.7 s.
    """

    #: os.nice increment of the plot processes.
    NICENESS = 15
    #: Draw the groups in forked copies of one process: where the platform can fork, but
    #: not on macOS, whose system libraries may run threads that a fork does not copy
    #: (Python's multiprocessing does not fork there either).
    FORK = hasattr(os, "fork") and sys.platform != "darwin"

    #: The plots' process: its imports; the blank figures, one of each group in turn until
    #: the run has come (where the platform can poll a pipe); the drawing; an end without
    #: the interpreter's teardown.
    CHILD = ("import itertools, os, pickle, select, sys\n"
             "if hasattr(os, 'nice'):\n"
             "    os.nice({niceness})\n"
             "sys.path[:0] = {path!r}\n"
             "from cosim.outputs import run_plots\n"
             "names = [n for row in itertools.zip_longest(*{groups!r}) for n in row if n]\n"
             "ready = (None if os.name == 'nt' else\n"
             "         lambda: bool(select.select([sys.stdin], [], [], 0)[0]))\n"
             "blanks = run_plots.blank_figures(names, ready=ready)\n"
             "data = sys.stdin.buffer.read()\n"
             "if data:\n"
             "    run_plots.draw_groups(pickle.loads(data), {groups!r}, blanks)\n"
             "sys.stdout.flush()\n"
             "sys.stderr.flush()\n"
             "os._exit(0)  # done: without the interpreter's teardown (matplotlib's, 0.1 s)\n")

    def __init__(self):
        if self.FORK:
            # a copy of this process: without a new interpreter's start (0.05 to 0.12 s of
            # CPU time); not where other threads run, whose locks the copy would hold
            code = self.CHILD.format(path=sys.path, groups=PLOT_GROUPS, niceness=self.NICENESS)
            start = _Copy if threading.active_count() == 1 else _python
            self._processes = [start(code)]
        else:
            self._processes = [
                _python(self.CHILD.format(path=sys.path, groups=(names,),
                                          niceness=self.NICENESS))
                for names in PLOT_GROUPS]
        self._senders = []

    def send(self, result, figures, folder):
        """Start drawing the PNGs of ``result`` into ``folder``. Returns at once: the run
        is written to the processes by threads (a process still importing reads it only
        when done)."""
        from cosim.outputs.run_plots import PlotRecord
        data = pickle.dumps((PlotRecord(result), figures, str(folder)))
        self._senders = [threading.Thread(target=_write_input, args=(process.stdin, data),
                                          daemon=True)
                         for process in self._processes]
        for sender in self._senders:
            sender.start()

    def cancel(self):
        """End the processes: of a run that draws no plots, or that failed or was stopped
        before its plots were drawn (nothing changes for processes that have ended)."""
        for process in self._processes:
            _end(process)
        for sender in self._senders:  # its write fails once the process has ended
            sender.join()
        for process in self._processes:
            process.stdin.close()
            process.stderr.close()

    def wait(self):
        """Wait for the PNGs; RuntimeError with the last message of a process that
        failed."""
        for sender in self._senders:
            sender.join()
        failures = []
        for process in self._processes:
            error = process.stderr.read().decode("utf-8", "replace").strip()
            process.stderr.close()
            if process.wait() != 0:
                failures.append(error.splitlines()[-1] if error
                                else f"exit status {process.returncode}")
        if failures:
            raise RuntimeError(f"the plots could not be drawn: {failures[0]}")


def _python(code):
    """``python -c code`` with its input and error output piped to this process, in a
    process group of its own (_end)."""
    return subprocess.Popen([sys.executable, "-c", code], stdin=subprocess.PIPE,
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                            start_new_session=True)


def _end(process):
    """End a plot process that has not ended (SIGKILL) with the copies it has forked for
    its groups (draw_groups), which are in its process group where the platform has
    them; then reap it. A process reaped before is left alone (its number may be
    another's by now)."""
    if process.returncode is None and hasattr(os, "killpg"):
        try:
            os.killpg(process.pid, signal.SIGKILL)
        except ProcessLookupError:  # the group has ended
            pass
    process.kill()
    process.wait()


class _Copy:
    """A forked copy of this process that runs ``code`` as ``python -c code`` would (in
    the interpreter and with the modules this process has started), in a process group
    of its own, its input and error output piped to this process and its output
    discarded; with what PlotProcess uses of a subprocess.Popen: stdin, stderr, wait,
    kill and returncode."""

    def __init__(self, code):
        child_in, to_child = os.pipe()
        from_child, child_err = os.pipe()
        for stream in (sys.stdout, sys.stderr):  # None where the stream is closed
            if stream is not None:  # else the copy would write the buffered text again
                stream.flush()
        self.pid = os.fork()
        if self.pid == 0:
            _run_copy(code, child_in, child_err)
        try:
            os.setpgid(self.pid, self.pid)  # as the copy does: whichever comes first
        except (PermissionError, ProcessLookupError):  # the copy did it, or has ended
            pass
        os.close(child_in)
        os.close(child_err)
        self.stdin = os.fdopen(to_child, "wb")
        self.stderr = os.fdopen(from_child, "rb")
        self.returncode = None

    def wait(self, timeout=None):
        """The exit status (minus the signal that ended it); subprocess.TimeoutExpired
        after ``timeout`` [s]."""
        deadline = None if timeout is None else time.monotonic() + timeout
        while self.returncode is None:
            pid, status = os.waitpid(self.pid, 0 if deadline is None else os.WNOHANG)
            if pid:
                self.returncode = os.waitstatus_to_exitcode(status)
            elif time.monotonic() > deadline:
                raise subprocess.TimeoutExpired(f"plot process {self.pid}", timeout)
            else:
                time.sleep(0.01)
        return self.returncode

    def kill(self):
        if self.returncode is None:
            os.kill(self.pid, signal.SIGKILL)


def _run_copy(code, child_in, child_err):
    """The forked copy of _Copy: ``code`` on the pipes, then the end, never a return into
    the code that forked."""
    status = 1
    try:
        os.setpgid(0, 0)  # a process group of its own, with the copies it forks (_end)
        devnull = os.open(os.devnull, os.O_WRONLY)
        for fd, std in ((child_in, 0), (devnull, 1), (child_err, 2)):
            os.dup2(fd, std)
        # and the other pipes this process holds: another copy would never see its input end
        os.closerange(3, os.sysconf("SC_OPEN_MAX"))
        sys.stdin = open(0, closefd=False)
        sys.stdout = open(1, "w", closefd=False)
        sys.stderr = open(2, "w", closefd=False)
        exec(compile(code, "<plot process>", "exec"), {"__name__": "__main__"})
        status = 0
    except SystemExit as exc:
        status = exc.code if isinstance(exc.code, int) else 1
    except BaseException:
        traceback.print_exc()
    finally:
        sys.stderr.flush()
        os._exit(status)


def _write_input(stream, data):
    """Write ``data`` to a plot process's input and close it."""
    try:
        stream.write(data)
        stream.close()
    except BrokenPipeError:  # the process has failed: PlotProcess.wait reports why
        pass


def started_early(argv):
    """A PlotProcess started now for ``python cosim/run.py`` with the arguments ``argv``,
    or None where they name ``--outputs`` (the default, "all", draws the plots; any other
    choice is left to the run, which starts one if it needs it) or ask for help.
    cosim/run.py calls it before its own imports; the run takes it, or cancels it when it
    draws no plots (cosim.run.take_plotter)."""
    if any(arg.startswith("--outp") or arg in ("-h", "--help") for arg in argv):
        return None
    return PlotProcess()
