"""Numba's cache is cleared when any solver source changes (``solver/jit_cache.py``): numba
itself checks only each function's own file."""

from __future__ import annotations

from pathlib import Path

from trackvib.solver.jit_cache import STAMP, clear_if_stale


def _package(root: Path) -> list[Path]:
    (root / "sub" / "__pycache__").mkdir(parents=True)
    (root / "__pycache__").mkdir()
    (root / "kernel.py").write_text("def step(): ...\n")
    (root / "sub" / "band.py").write_text("def solve(): ...\n")
    caches = [
        root / "__pycache__" / "kernel.step-1.py311.nbi",
        root / "__pycache__" / "kernel.step-1.py311.1.nbc",
        root / "sub" / "__pycache__" / "band.solve-1.py311.nbi",
    ]
    for c in caches:
        c.write_bytes(b"cached")
    return caches


def test_a_change_in_another_module_clears_every_cache_file(tmp_path):
    caches = _package(tmp_path)
    keep = tmp_path / "__pycache__" / "kernel.cpython-311.pyc"
    keep.write_bytes(b"bytecode")
    assert clear_if_stale(tmp_path)  # no stamp yet: what is cached is of unknown sources
    assert not any(c.exists() for c in caches)
    assert keep.exists()  # Python's own bytecode is not numba's to clear
    assert (tmp_path / "__pycache__" / STAMP).exists()

    for c in caches:
        c.write_bytes(b"compiled from these sources")
    assert not clear_if_stale(tmp_path)  # unchanged sources: the cache is kept
    assert all(c.exists() for c in caches)

    # only the callee's module changes: numba would keep the caller's machine code
    (tmp_path / "sub" / "band.py").write_text("def solve(): return 1\n")
    assert clear_if_stale(tmp_path)
    assert not any(c.exists() for c in caches)
    assert not clear_if_stale(tmp_path)


def test_the_solver_package_is_stamped_with_its_sources():
    import trackvib.solver as solver
    from trackvib.solver.jit_cache import sources_digest

    root = Path(solver.__file__).parent
    assert (root / "__pycache__" / STAMP).read_text() == sources_digest(root)
