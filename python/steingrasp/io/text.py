"""Text cloud reader (``.xyz`` / ``.txt``): the first three whitespace- or comma-separated
columns of each line, ``#`` comments ignored, as an ``(n, 3)`` float64 array in the file's
frame, metres.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

_TEXT_SEP = re.compile(r"[\s,]+")


def _read_text(path: Path) -> np.ndarray:
    text = path.read_bytes().decode("utf-8")
    rows = []
    for lineno, line in enumerate(text.splitlines(), start=1):
        line = line.split("#", 1)[0].strip()
        if not line:
            continue
        tokens = [t for t in _TEXT_SEP.split(line) if t]
        if len(tokens) < 3:
            raise ValueError(f"line {lineno}: expected at least 3 columns, got {len(tokens)}")
        try:
            rows.append([float(t) for t in tokens[:3]])
        except ValueError:
            raise ValueError(f"line {lineno}: non-numeric value in {line[:60]!r}") from None
    return np.array(rows, dtype=np.float64).reshape(-1, 3)
