"""Numba's on-disk cache of the compiled kernels, cleared when the solver's sources change.

Numba keys each cached function by the modification stamp of its own source file only: a
kernel that calls or inlines a compiled function from another module (the time-stepping
loop calls the substitutions of ``skyline.py``) keeps its old machine code when only that
other module changes (numba's proposals to track such dependencies, pull requests #8396 and
#9563, were not merged). A stale kernel would run code that is no longer in the sources.
So the cache files in the package's ``__pycache__`` directories are removed whenever a
digest of the package's Python sources differs from the one recorded with them.
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

STAMP = "trackvib-jit-sources.sha256"


def sources_digest(root: Path) -> str:
    """SHA-256 of every ``*.py`` file under ``root``: relative paths and contents, in order."""
    h = hashlib.sha256()
    for path in sorted(root.rglob("*.py")):
        h.update(path.relative_to(root).as_posix().encode())
        h.update(b"\0")
        h.update(path.read_bytes())
        h.update(b"\0")
    return h.hexdigest()


def clear_if_stale(root: Path) -> bool:
    """Remove numba's cache files (``*.nbi``, ``*.nbc``) under ``root`` if its sources changed
    since they were recorded; returns whether it removed them. A directory that cannot be
    written (an installed, read-only package: numba then caches elsewhere) is left alone."""
    stamp = root / "__pycache__" / STAMP
    digest = sources_digest(root)
    try:
        if stamp.read_text() == digest:
            return False
    except OSError:
        pass
    try:
        for cache in root.rglob("__pycache__"):
            for f in (*cache.glob("*.nbi"), *cache.glob("*.nbc")):
                f.unlink(missing_ok=True)
        stamp.parent.mkdir(exist_ok=True)
        tmp = stamp.with_name(f"{STAMP}.{os.getpid()}")
        tmp.write_text(digest)
        tmp.replace(stamp)
    except OSError:
        return False
    return True
