"""Writing output files without leaving half-written ones behind."""

from __future__ import annotations

import os
from pathlib import Path

from .errors import OrthoglideError


def write_text_atomically(path: str | Path, text: str, force: bool = False) -> Path:
    """Write ``text`` to ``path`` through a temporary file renamed into place.

    Raises:
        OrthoglideError: ``path`` exists and not ``force``, or the write failed (the
            temporary file is removed; an existing ``path`` is untouched).
    """
    path = Path(path)
    if path.exists() and not force:
        raise OrthoglideError(f"refusing to overwrite {path} (use --force)")
    tmp = path.with_name(f".{path.name}.tmp{os.getpid()}")
    try:
        tmp.write_text(text, encoding="utf-8")
        os.replace(tmp, path)
    except OSError as exc:
        tmp.unlink(missing_ok=True)
        raise OrthoglideError(f"cannot write {path}: {exc.strerror}") from None
    return path
