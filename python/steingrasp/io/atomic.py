"""File writes that never leave a half-written file: a regular file (or a new path) is written
to a temporary file beside it, then renamed over it; a special file (a device such as
``/dev/null``, a FIFO, a socket, standard output) is written directly, since renaming over it
would replace the device node or the pipe with a regular file."""

from __future__ import annotations

import contextlib
import os
import secrets
import stat
from pathlib import Path

#: The path that names standard output (``-o -`` in the command line): written through
#: descriptor 1 itself, so a pipe, a terminal or a ``>>`` redirection all get what they expect.
STDOUT = "/dev/stdout"

#: The kernel's own limit of symbolic links followed in one lookup.
_MAX_LINKS = 40


def atomic_write(path, content) -> Path:
    """Writes ``content`` to ``path`` so that a reader (or a resumed run) never sees a
    half-written regular file, and returns ``path``.

    Parameters
    ----------
    path : str or path
    content : bytes, str (written as UTF-8), or a callable ``writer(binary_file)``

    A regular file or a new path gets a temporary file beside it, then a rename; through a
    symbolic link, the file it names is replaced and the link kept. Anything that exists and is
    not a regular file once the links are followed (a device, a FIFO, a socket, ``/dev/stdout``)
    is written directly: opened, written and closed, no temporary file and no rename. A failed
    write, also one only reported at flush or close (``ENOSPC`` on ``/dev/full``), raises an
    :class:`OSError` that names ``path``.
    """
    path = Path(os.fspath(path))
    if isinstance(content, str):
        content = content.encode("utf-8")
    writer = content if callable(content) else (lambda f, data=content: f.write(data))
    try:
        fd = _own_fd(path)
        if fd is not None or _is_special(path):
            _write_direct(path, fd, writer)
        else:
            # Through a link, the file it names is replaced, not the link.
            _write_replacing(Path(os.path.realpath(path)) if path.is_symlink() else path, writer)
    except OSError as e:
        if e.filename is not None or e.errno is None:
            raise
        raise OSError(e.errno, e.strerror, os.fspath(path)) from e  # a failed flush names none
    return path


def is_stdout(path) -> bool:
    """Whether writing ``path`` writes this process's standard output (``/dev/stdout``,
    ``/dev/fd/1``, ``/proc/self/fd/1``): the caller then keeps its messages off stdout."""
    return _own_fd(Path(os.fspath(path))) == 1


def _write_replacing(path: Path, writer) -> None:
    """Writes a temporary file beside ``path``, then renames it over ``path``.

    The temporary file is created with ``os.open(..., 0o666)`` so the umask applies, unlike
    ``tempfile.mkstemp`` (mode 0600), and removed if writing fails.
    """
    tmp = path.with_name(f".{path.name}.{os.getpid()}.{secrets.token_hex(4)}.tmp")
    try:
        fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_BINARY", 0), 0o666)
        with os.fdopen(fd, "wb") as f:
            writer(f)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException as e:
        # Never leave a half-written temporary file behind.
        if os.path.exists(tmp):
            os.unlink(tmp)
        if isinstance(e, OSError) and e.filename == os.fspath(tmp):
            raise OSError(e.errno, e.strerror, os.fspath(path)) from e  # the target, not the temp
        raise


def _write_direct(path: Path, fd: int | None, writer) -> None:
    """Writes the special file ``path`` in place: through a copy of this process's descriptor
    ``fd`` when ``path`` names one (its offset and append mode are kept), else opened anew.

    No ``fsync``: pipes and most devices refuse it. Errors of the final flush and close are
    raised, not lost, since ``/dev/full`` reports ``ENOSPC`` only there.
    """
    flags = os.O_WRONLY | getattr(os, "O_BINARY", 0)
    f = os.fdopen(os.dup(fd) if fd is not None else os.open(path, flags), "wb")
    try:
        writer(f)
        f.flush()
    except BaseException:
        with contextlib.suppress(OSError):  # the first error is the one to report
            f.close()
        raise
    f.close()


def _is_special(path: Path) -> bool:
    """Whether ``path`` exists and is not a regular file once symbolic links are followed (a
    device, a FIFO, a socket, a directory); a new or unreadable path is not."""
    try:
        return not stat.S_ISREG(os.stat(path).st_mode)
    except OSError:
        return False


def _own_fd(path: Path) -> int | None:
    """The descriptor number when ``path`` is, or links to, one of this process's open
    descriptors (``/dev/stdout`` -> ``/proc/self/fd/1``, ``/dev/fd/N``), else None.

    Such a path names an already open file, which is written through that descriptor: opening
    it anew would truncate a ``>>`` redirection and lose its offset.
    """
    own = (f"/proc/{os.getpid()}/fd", "/dev/fd")  # Linux, and the BSDs' and macOS' fdescfs
    p = os.path.abspath(path)
    for _ in range(_MAX_LINKS):
        folder, name = os.path.split(p)
        if name.isdigit() and os.path.realpath(folder) in own:
            return int(name)
        if not os.path.islink(p):
            return None
        p = os.path.join(folder, os.readlink(p))
    return None
