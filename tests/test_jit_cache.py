"""The numba cache guard removes every cache file of the tree once any source changes."""

import hashlib
import os
from pathlib import Path

import pytest

from evaluator.jit_cache import STAMP_NAME, invalidate_stale_caches, sources_digest


@pytest.fixture
def tree(tmp_path):
    """Two fake packages ``pkg`` (with sub-package ``pkg/sub``) and ``ctl``, each with caches."""
    files = {
        "pkg/__init__.py": "",
        "pkg/kernel.py": "def f():\n    return 1\n",
        "pkg/sub/__init__.py": "",
        "pkg/sub/law.py": "def g():\n    return 2\n",
        "ctl/__init__.py": "",
        "ctl/law.py": "def h():\n    return 3\n",
    }
    for name, text in files.items():
        (tmp_path / name).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / name).write_text(text)
    for folder in ("pkg", "pkg/sub", "ctl"):
        cache = tmp_path / folder / "__pycache__"
        cache.mkdir()
        for name in ("x.f-1.py311.nbi", "x.f-1.py311.1.nbc", "x.cpython-311.pyc"):
            (cache / name).write_bytes(b"cached")
    return tmp_path


def numba_files(root):
    return sorted(p.relative_to(root) for p in root.rglob("__pycache__/*") if p.suffix in (".nbi", ".nbc"))


def roots(tree):
    return [tree / "pkg", tree / "ctl"]


def test_digest_is_sha256_of_paths_and_bytes_in_sorted_order(tree):
    expected = hashlib.sha256()
    for name in ("pkg/__init__.py", "pkg/kernel.py", "pkg/sub/__init__.py", "pkg/sub/law.py",
                 "ctl/__init__.py", "ctl/law.py"):
        expected.update(name.encode() + b"\0" + (tree / name).read_bytes() + b"\0")
    assert sources_digest(roots(tree)) == expected.hexdigest()


def test_unchanged_sources_keep_the_caches(tree):
    stamp = tree / "pkg" / "__pycache__" / STAMP_NAME
    stamp.write_text(sources_digest(roots(tree)))
    assert invalidate_stale_caches(roots(tree)) is False
    assert len(numba_files(tree)) == 6


def test_a_missing_stamp_clears_the_caches_once(tree):
    assert invalidate_stale_caches(roots(tree)) is True
    assert numba_files(tree) == []
    assert (tree / "pkg" / "__pycache__" / STAMP_NAME).read_text() == sources_digest(roots(tree))
    (tree / "ctl" / "__pycache__" / "y.nbi").write_bytes(b"fresh")
    assert invalidate_stale_caches(roots(tree)) is False
    assert numba_files(tree) == [tree.joinpath("ctl/__pycache__/y.nbi").relative_to(tree)]


def test_editing_one_module_clears_every_cache_of_the_tree(tree):
    invalidate_stale_caches(roots(tree))
    for folder in ("pkg", "pkg/sub", "ctl"):
        (tree / folder / "__pycache__" / "x.f-1.py311.nbi").write_bytes(b"cached")
        (tree / folder / "__pycache__" / "x.f-1.py311.1.nbc").write_bytes(b"cached")
    old = (tree / "pkg" / "__pycache__" / STAMP_NAME).read_text()
    (tree / "pkg" / "sub" / "law.py").write_text("def g():\n    return 20\n")  # only the callee
    assert invalidate_stale_caches(roots(tree)) is True
    assert numba_files(tree) == []
    assert len(list(tree.rglob("*.pyc"))) == 3  # Python's own caches are left alone
    new = (tree / "pkg" / "__pycache__" / STAMP_NAME).read_text()
    assert new != old and new == sources_digest(roots(tree))
    assert [p.name for p in (tree / "pkg" / "__pycache__").glob(f"{STAMP_NAME}*")] == [STAMP_NAME]


def test_read_only_caches_are_skipped_without_error(tree, monkeypatch):
    """Every removal and write fails as in a read-only site-packages (patched, since chmod
    does not stop root): the guard reports the change and raises nothing."""

    def refuse(*args, **kwargs):
        raise PermissionError(13, "Read-only file system")

    monkeypatch.setattr(os, "unlink", refuse)
    monkeypatch.setattr(os, "replace", refuse)
    monkeypatch.setattr(Path, "mkdir", refuse)
    monkeypatch.setattr(Path, "write_text", refuse)
    assert invalidate_stale_caches(roots(tree)) is True
    monkeypatch.undo()
    assert len(numba_files(tree)) == 6
    assert not list((tree / "pkg" / "__pycache__").glob(f"{STAMP_NAME}*"))


def test_the_package_guard_covers_evaluator_and_controllers(monkeypatch):
    import controllers
    import evaluator
    from evaluator import jit_cache

    seen = []
    monkeypatch.setattr(jit_cache, "invalidate_stale_caches", seen.append)
    jit_cache.guard_package_caches()
    assert [p.name for p in seen[0]] == ["evaluator", "controllers"]
    assert seen[0][0] / "__init__.py" == Path(evaluator.__file__).resolve()
    assert seen[0][1] / "__init__.py" == Path(controllers.__file__).resolve()
