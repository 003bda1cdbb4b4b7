"""What the project's commands share on the command line: checked seeds and output
folders, Ctrl-C, and the process set-up before numpy is imported (single_threaded_blas).

Every check here raises ``argparse.ArgumentTypeError`` (as an argparse ``type``: the
parser prints one line and exits 2) or ValueError (the command prints ``error: ...``
and exits 2), before any work starts.
"""
import argparse
import math
import os
import signal
import sys
import tempfile
import threading
from contextlib import contextmanager
from pathlib import Path

#: The seed range: TerrainProfile's seed is an FMI Integer (32-bit signed), and the
#: commands take only seeds it can hold, so a seed never wraps into another one.
MAX_SEED = 2**31 - 1

#: Commanded speed bound [m/h]: RoverPlanar's speed_command is at most 1 m/s.
MAX_SPEED = 3600.0

#: What a command may need of the machine's memory, as a fraction of it.
MEMORY_SHARE = 0.5

#: Exit status of a command stopped by Ctrl-C (128 + SIGINT, the shells' convention).
EXIT_INTERRUPTED = 130

#: The environment variable of OpenBLAS's thread count (numpy's wheels are built with it).
BLAS_THREADS = "OPENBLAS_NUM_THREADS"


def single_threaded_blas():
    """Run numpy's OpenBLAS on one thread in this process and in the processes it starts
    (the plot process, a sweep's workers), unless the user has set BLAS_THREADS. Call it
    before numpy is imported: OpenBLAS starts its threads then.

    At its start, each of OpenBLAS's threads waits busily for work before it sleeps: 0.1 s
    of CPU time in every process that imports numpy (``python -c "import numpy"``: 0.42 s
    of CPU against 0.30 s with one thread, measured on a 2-core machine), which on a
    machine with few cores is taken from the run's other process. The runs gain nothing
    from BLAS threads: their largest linear algebra, the Cholesky factor of the landing
    area's fBm lattice at its largest (1023 x 1023), took 147 ms on one thread against
    151 ms on two; and a sweep runs one process per core already.
    """
    os.environ.setdefault(BLAS_THREADS, "1")


class ArgumentParser(argparse.ArgumentParser):
    """argparse's parser with one-line errors: ``error: <prog>: <message>`` on stderr and
    exit status 2 (argparse prints its usage first)."""

    def error(self, message):
        self.exit(2, f"error: {self.prog}: {message} (see --help)\n")


def seed(text):
    """argparse type: an integer seed in [0, MAX_SEED]."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"seed {text!r} is not an integer") from None
    if not 0 <= value <= MAX_SEED:
        raise argparse.ArgumentTypeError(f"seed {value} is out of range: must be an integer "
                                         f"in [0, {MAX_SEED}] (an FMI Integer)")
    return value


def check_speed(value):
    """ValueError unless ``value`` is a commanded speed in (0, MAX_SPEED] m/h."""
    if not (math.isfinite(value) and 0 < value <= MAX_SPEED):
        raise ValueError(f"speed {value:.15g} m/h is out of range: must be in "
                         f"(0, {MAX_SPEED:g}] m/h (RoverPlanar's speed command is at most "
                         "1 m/s)")
    return value


def speed(text):
    """argparse type: a commanded speed [m/h] (check_speed)."""
    try:
        return check_speed(float(text))
    except ValueError as exc:
        message = str(exc) if "out of range" in str(exc) else f"speed {text!r} is not a number"
        raise argparse.ArgumentTypeError(message) from None


def check_memory(need, what, remedy):
    """ValueError if ``need`` bytes (for ``what``, e.g. "a grid of 10 x 10 points") are
    more than MEMORY_SHARE of the machine's memory; the message ends with ``remedy``."""
    memory = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    if need > MEMORY_SHARE * memory:
        raise ValueError(f"{what} needs about {need / 2**30:.3g} GiB, more than "
                         f"{MEMORY_SHARE:.0%} of this machine's memory "
                         f"({memory / 2**30:.3g} GiB): {remedy}")


#: The range of an FMI 2.0 Integer (fmi2Integer: a 32-bit signed int).
FMI_INTEGER = (-2**31, 2**31 - 1)


def check_fmi_integer(name, value):
    """ValueError unless ``value`` is a whole number an FMI Integer holds: ``name`` is the
    variable, for the message. (Passed on as a C int, a larger value would wrap modulo
    2^32 and run as another number.)"""
    if not (math.isfinite(float(value)) and float(value) == int(value)):
        raise ValueError(f"{name} is an Integer; got {value!r}")
    low, high = FMI_INTEGER
    if not low <= int(value) <= high:
        raise ValueError(f"{name} = {value!r} is out of range for an FMI Integer: must be "
                         f"a whole number in [{low}, {high}]")
    return int(value)


def folder(text):
    """argparse type: an output folder path; refuses the empty string (which would be
    the current folder)."""
    if not text.strip():
        raise argparse.ArgumentTypeError("output folder '' is empty: give a folder, e.g. "
                                         "--out results/run1")
    return Path(text)


def writable_folder(path, of=None):
    """Create ``path`` (with its parents) and check that files can be written in it;
    returns it. ValueError (one line, naming the folder and why) otherwise; with ``of``,
    the output folder whose parent ``path`` is (a run writes its folder beside it and
    renames it), the message names that folder first."""
    path = Path(path)
    what = (f"output folder {str(of)!r} cannot be written: its parent folder" if of is not None
            else "output folder")
    if path.exists() and not path.is_dir():
        raise ValueError(f"{what} {str(path)!r} is not writable: it is a file, not a "
                         "folder")
    try:
        path.mkdir(parents=True, exist_ok=True)
        # a probe of its own name: commands started side by side into one folder each
        # check it (a shared name was one's probe deleted under the other's unlink)
        with tempfile.NamedTemporaryFile(dir=path, prefix=".write-test-"):
            pass
    except OSError as exc:
        raise ValueError(f"{what} {str(path)!r} is not writable: "
                         f"{exc.strerror or exc}") from None
    return path


def parse_with_output_folder(parser, argv):
    """Parse ``argv`` with ``parser``, whose ``--out`` is an output folder, and create and
    check that folder (writable_folder): a command's start. A folder that cannot be
    written is one line on stderr and exit status 2 (SystemExit), before any work."""
    args = parser.parse_args(argv)
    try:
        writable_folder(args.out)
    except ValueError as exc:
        print(f"error: {exc}", file=sys.stderr)
        raise SystemExit(2) from None
    return args


def describe_os_error(exc):
    """One line for an OSError: its reason and the file, e.g. "No space left on device:
    out/forces.png"."""
    return f"{exc.strerror or exc}: {exc.filename}" if exc.filename else f"{exc.strerror or exc}"


#: Set by interrupts_raise: the command's main has begun and can unwind cleanly.
_RAISING = False


class CommandInterrupted(KeyboardInterrupt):
    """SIGINT or SIGTERM, raised by :func:`raise_interrupt` where the command is.

    A subclass, not KeyboardInterrupt itself: CPython (3.8 to 3.13 at least) notes "an
    unhandled KeyboardInterrupt" whenever a KeyboardInterrupt leaves code that C run
    through ``PyRun_String`` (as some compiled extension modules do while they import),
    and a process started with ``python -m`` then ends by SIGINT (status -2, or 130 from
    a shell) even though the command caught the exception, reported it and exited 130:
    seen in CI when a SIGTERM reached ``python -m cosim.terrain`` while it imported
    scipy. The check (pythonrun.c, run_eval_code_obj; main.c, Py_RunMain) compares the
    exact type, so a subclass is caught by every ``except KeyboardInterrupt`` and leaves
    the exit status to the command."""


#: Delay before an interrupt that arrived inside an import is sent again [s].
IMPORT_RETRY = 0.05


def inside_import(frame):
    """Whether ``frame`` (a signal handler's) runs inside an import: importlib's frozen
    bootstrap is on its stack, as below the Python code a compiled module runs while it
    initializes."""
    while frame is not None:
        if frame.f_code.co_filename.startswith("<frozen importlib."):
            return True
        frame = frame.f_back
    return False


def interrupt_after_import(signum, frame):
    """True, and the signal sent again in IMPORT_RETRY, when it arrived inside an import
    (:func:`inside_import`): an exception raised there can leave a compiled module half
    initialized, and CPython then aborts at exit (seen in CI: SIGTERM while matplotlib's
    ft2font, a pybind11 module, made its enums: "ImportError: initialization failed",
    then "Fatal Python error: PyThreadState_Get", status -6). False otherwise."""
    if not inside_import(frame):
        return False
    threading.Timer(IMPORT_RETRY, os.kill, (os.getpid(), signum)).start()
    return True


def raise_interrupt(signum, frame):
    """Signal handler: raise :class:`CommandInterrupted` where the command is, once out
    of any import (:func:`interrupt_after_import`)."""
    if not interrupt_after_import(signum, frame):
        raise CommandInterrupted


def quiet_interrupts(on_exit=None):
    """From here on, SIGINT and SIGTERM end the command with one line and exit status
    EXIT_INTERRUPTED, from its first instructions (issue 25: a Ctrl-C in the first 0.3 s,
    while the modules import, gave a traceback, SIGTERM status 143). Until the command's
    main calls :func:`interrupts_raise` nothing has been written, and the process ends at
    once (os._exit, after ``on_exit()``, e.g. ending a helper process it started); after
    it, the signal raises CommandInterrupted (a KeyboardInterrupt) where the command is, for it to unwind (files
    written whole: staging.whole_file) and report. Install it only where the command runs
    as __main__ (a process that imports the command keeps its own handlers)."""
    def handler(signum, frame):
        if _RAISING:
            raise_interrupt(signum, frame)
            return  # inside an import: sent again after it
        print("interrupted before the command began: nothing was written", file=sys.stderr)
        if on_exit is not None:
            on_exit()
        os._exit(EXIT_INTERRUPTED)
    signal.signal(signal.SIGINT, handler)
    signal.signal(signal.SIGTERM, handler)


def files_interrupted():
    """Report a Ctrl-C or SIGTERM of a command that writes its files whole
    (staging.whole_file); returns EXIT_INTERRUPTED."""
    print("interrupted: the files written so far are whole, the one in progress is not "
          "there", file=sys.stderr)
    return EXIT_INTERRUPTED


def interrupts_raise():
    """The command's main has begun: SIGINT and SIGTERM raise KeyboardInterrupt from now
    on (quiet_interrupts)."""
    global _RAISING
    _RAISING = True


class Interrupted(Exception):
    """Ctrl-C (or SIGTERM) arrived; raised where the work can stop cleanly."""


class InterruptFlag:
    """Ctrl-C and SIGTERM as a flag, checked where the command can stop cleanly.

    Inside ``deferred()``, the signal only sets the flag: the FMUs run Python code in
    this interpreter, and a KeyboardInterrupt raised inside it would come out as a
    failed FMU call (fmi2Fatal, "the Python model raised an exception"). ``check`` (for
    instance as the master's progress callback) raises Interrupted once the flag is set.
    Outside ``deferred()`` the signal raises Interrupted at once.
    """

    def __init__(self):
        self.caught = False
        self._defer = False

    def _handler(self, signum, frame):
        self.caught = True
        if not self._defer and not interrupt_after_import(signum, frame):
            raise Interrupted

    @contextmanager
    def installed(self):
        """Handle SIGINT and SIGTERM with the flag while the block runs."""
        previous = {s: signal.signal(s, self._handler) for s in (signal.SIGINT, signal.SIGTERM)}
        try:
            yield self
        finally:
            for s, handler in previous.items():
                signal.signal(s, handler)

    @contextmanager
    def deferred(self):
        """Only set the flag on a signal while the block runs (``check`` raises)."""
        self._defer = True
        try:
            yield self
        finally:
            self._defer = False
        self.check()

    def check(self, *progress):
        """Raise Interrupted if a signal arrived (takes and ignores the arguments of a
        progress callback)."""
        if self.caught:
            raise Interrupted
