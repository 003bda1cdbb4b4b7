"""Folders written whole or not at all, and the clean-up of those a killed process left.

``staged(folder)`` yields a new hidden folder beside ``folder``,
``.<name>.partial-<tag>``, to write into; when the block ends without an exception it
replaces ``folder`` (renamed into place), else it is removed and ``folder`` stays as it
was. A process killed outright (``kill -9``, a power cut, the out-of-memory killer)
runs no clean-up of its own: its ``.partial-`` folder stays, and the next ``staged``
into the same parent folder removes it.

Who owns a staging folder: its writer holds an exclusive ``flock`` on the lock file
``.<name>.partial-<tag>.lock`` beside it from before the folder is made until after it
is renamed into place or removed. The kernel releases that lock when the process ends,
however it ends, so a lock that can be taken marks a folder whose writer is gone; a
live writer's lock cannot be taken, whatever process or user it is, so its folder is
never touched. (No process ids: those are reused, and mean nothing to another host or
container that shares the folder; on NFS ``flock`` goes through the lock manager.)
Staging folders without a lock file (none is made so) are left alone.
"""
import fcntl
import os
import shutil
import uuid
from contextlib import contextmanager
from pathlib import Path

PARTIAL = ".partial-"
OLD = ".old-"
LOCK_SUFFIX = ".lock"
#: The longest folder name staged can take: its lock file's name adds a dot, PARTIAL,
#: a 12-digit tag and LOCK_SUFFIX, and file names hold 255 bytes at most.
MAX_NAME = 255 - len(f".{PARTIAL}{'0' * 12}{LOCK_SUFFIX}")


def check_name(folder):
    """ValueError unless ``folder``'s name is short enough to be staged (MAX_NAME bytes;
    issue 25: a name of 229 to 255 characters failed after the run)."""
    name = Path(os.path.abspath(folder)).name
    if len(os.fsencode(name)) > MAX_NAME:
        raise ValueError(f"output folder name {name[:40]!r}... is {len(os.fsencode(name))} "
                         f"bytes long: at most {MAX_NAME} (the run's staging files add "
                         "their suffixes to it)")
    return folder


#: Lock files this process holds (a process may take its own flock again through another
#: descriptor on some file systems: remove_stale never touches these).
_OWN = set()


def _same_file(fd, path):
    """True if ``path`` still names the file open as ``fd``."""
    try:
        found = os.stat(path)
    except FileNotFoundError:
        return False
    held = os.fstat(fd)
    return (found.st_dev, found.st_ino) == (held.st_dev, held.st_ino)


def _paths(lock):
    """(folder, staging folder, old folder) of the lock file ``lock``."""
    staging = lock.with_name(lock.name.removesuffix(LOCK_SUFFIX))
    head, _, tag = staging.name.rpartition(PARTIAL)
    return (staging.with_name(head[1:]), staging,
            staging.with_name(f"{head}{OLD}{tag}"))


def _claim(parent, name):
    """(lock path, descriptor) of a new lock file for a staging folder of ``name`` in
    ``parent``, created and locked. A remover that took the lock first (it was free for
    an instant) unlinks the file: then another tag is tried."""
    while True:
        lock = parent / f".{name}{PARTIAL}{uuid.uuid4().hex[:12]}{LOCK_SUFFIX}"
        fd = os.open(lock, os.O_RDWR | os.O_CREAT | os.O_EXCL, 0o644)
        fcntl.flock(fd, fcntl.LOCK_EX)
        if _same_file(fd, lock):
            return lock, fd
        os.close(fd)


def _release(lock, fd):
    try:
        os.unlink(lock)
    finally:
        os.close(fd)


def _clear(lock):
    """Finish what the dead writer of ``lock`` left (its lock is held here): a staging
    folder is removed; an old folder put aside is deleted when the new one is in place,
    else (killed between the two renames) renamed back, so the earlier run stays."""
    folder, staging, old = _paths(lock)
    shutil.rmtree(staging, ignore_errors=True)
    if old.exists():
        if folder.exists():
            shutil.rmtree(old, ignore_errors=True)
        else:
            os.rename(old, folder)


def remove_stale(parent):
    """Remove the staging folders in ``parent`` whose writer is gone (their lock can be
    taken); returns their paths. Folders of live writers are kept."""
    removed = []
    for lock in sorted(Path(parent).glob(f".*{PARTIAL}*{LOCK_SUFFIX}")):
        if os.path.abspath(lock) in _OWN:
            continue
        try:
            fd = os.open(lock, os.O_RDWR)
        except OSError:  # removed meanwhile, or not ours to open
            continue
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:  # a live writer holds it
            os.close(fd)
            continue
        if not _same_file(fd, lock):  # its writer finished and removed it meanwhile
            os.close(fd)
            continue
        try:
            _clear(lock)
            removed.append(_paths(lock)[1])
        finally:
            _release(lock, fd)
    return removed


def check_own_folder(folder, allowed, whose, why=""):
    """ValueError unless ``folder`` is new, empty or holds only the names ``allowed``
    (a ``whose`` folder: "run", "sweep"), and is not a file; ``why`` is said after the
    list of the others (e.g. that the folder is replaced whole)."""
    folder = Path(folder)
    if folder.exists() and not folder.is_dir():
        raise ValueError(f"output folder {str(folder)!r} is a file, not a folder")
    if folder.is_dir():
        others = sorted(p.name for p in folder.iterdir() if p.name not in allowed)
        if others:
            shown = ", ".join(others[:3]) + (", ..." if len(others) > 3 else "")
            raise ValueError(f"output folder {str(folder)!r} holds files that are not a "
                             f"{whose}'s ({shown}){why}: give a new folder, an empty one "
                             f"or an earlier {whose}'s")


@contextmanager
def whole_file(path):
    """Yield a temporary path beside ``path`` (hidden, with the same suffix, so that
    writers that go by it write the same format) to write into; it becomes ``path``
    (os.replace) when the block ends without an exception, else it is removed: a file is
    written whole or not at all (issue 25: a full disk left a truncated CSV or .npy)."""
    path = Path(path)
    partial = path.with_name(f".{path.stem}{PARTIAL}{uuid.uuid4().hex[:12]}{path.suffix}")
    try:
        yield partial
        os.replace(partial, path)
    except BaseException:
        try:
            os.unlink(partial)
        except FileNotFoundError:
            pass
        raise


@contextmanager
def staged(folder):
    """Yield a new staging folder beside ``folder`` to write into (the stale ones of dead
    writers in the same parent removed first); when the block ends without an exception
    it replaces ``folder``, else it is removed and ``folder`` stays as it was.

    The replacement is two renames (the old folder aside, the new one in), so a reader
    sees the old run or the new one, never a mix; the old one is then deleted. A
    ``folder`` that is a symbolic link is written where it points (also where that does
    not exist yet), and the link stays (issue 25: the link was replaced by a folder, and
    a dangling one failed after the run).
    """
    folder = Path(os.path.abspath(check_name(folder)))  # "." and "./x" have a name, a parent
    if folder.is_symlink():
        folder = Path(os.path.realpath(folder))
    folder.parent.mkdir(parents=True, exist_ok=True)
    remove_stale(folder.parent)
    lock, fd = _claim(folder.parent, folder.name)
    _OWN.add(str(lock))
    try:
        _, staging, old = _paths(lock)
        staging.mkdir()
        try:
            yield staging
            if folder.exists():
                os.rename(folder, old)
                os.rename(staging, folder)
                shutil.rmtree(old, ignore_errors=True)
            else:
                os.rename(staging, folder)
        except BaseException:
            shutil.rmtree(staging, ignore_errors=True)
            raise
    finally:
        _OWN.discard(str(lock))
        _release(lock, fd)
