"""Atomic file writes: a temporary file beside the target, then a rename."""

from __future__ import annotations

import os
import secrets
from pathlib import Path


def atomic_write(path, content) -> Path:
    """Writes ``content`` to ``path`` atomically: a temporary file beside it, then a rename, so
    a reader (or a resumed run) never sees a half-written file.

    Parameters
    ----------
    path : str or path
    content : bytes, str (written as UTF-8), or a callable ``writer(binary_file)``

    The temporary file is created with ``os.open(..., 0o666)`` so the umask applies, unlike
    ``tempfile.mkstemp`` (mode 0600), and removed if writing fails.
    """
    path = Path(os.fspath(path))
    if isinstance(content, str):
        content = content.encode("utf-8")
    writer = content if callable(content) else (lambda f, data=content: f.write(data))
    tmp = path.with_name(f".{path.name}.{os.getpid()}.{secrets.token_hex(4)}.tmp")
    fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_BINARY", 0), 0o666)
    try:
        with os.fdopen(fd, "wb") as f:
            writer(f)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        # Never leave a half-written temporary file behind.
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
    return path
