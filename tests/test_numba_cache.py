"""Stale Numba caches are cleared when a kernel source changes (basalseis._numba)."""
from basalseis._numba import STAMP, clear_stale_caches, kernel_sources


def _fake_package(root):
    (root / "dem" / "__pycache__").mkdir(parents=True)
    (root / "__pycache__").mkdir()
    (root / "_numba.py").write_text("FLAGS = 1\n")
    (root / "dem" / "engine.py").write_text("from .._numba import SERIAL\n")
    (root / "dem" / "plates.py").write_text("from .._numba import SERIAL\n")
    (root / "plot.py").write_text("import matplotlib\n")  # compiles no kernel
    return root


def _caches(root, names=("engine.advance-1.py311.nbi", "engine.advance-1.py311.1.nbc")):
    for name in names:
        (root / "dem" / "__pycache__" / name).write_bytes(b"cached")
    return sorted(p.name for p in root.rglob("*.nb[ic]"))


def test_kernel_sources_are_the_modules_that_import_the_flags(tmp_path):
    root = _fake_package(tmp_path)
    # an editor's lock file: a dangling symlink that must not break the import
    (root / "dem" / ".#engine.py").symlink_to(root / "nowhere")
    assert [p.name for p in kernel_sources(root)] == ["_numba.py", "engine.py", "plates.py"]


def test_a_changed_callee_clears_its_callers_caches(tmp_path):
    """The case Numba misses: plates.py changes, engine.py's cached kernels
    (which inline it) go; an unchanged tree or a non-kernel edit keeps them."""
    root = _fake_package(tmp_path)
    assert len(_caches(root)) == 2
    assert clear_stale_caches(root) == 2  # no stamp yet: whatever is cached is suspect
    assert (root / "__pycache__" / STAMP).exists()
    _caches(root)
    assert clear_stale_caches(root) == 0  # same sources
    (root / "plot.py").write_text("import matplotlib.pyplot\n")
    assert clear_stale_caches(root) == 0  # not a kernel source
    (root / "dem" / "plates.py").write_text("from .._numba import SERIAL\nX = 2\n")
    assert clear_stale_caches(root) == 2
    assert not list(root.rglob("*.nb[ic]"))
    assert clear_stale_caches(root) == 0
