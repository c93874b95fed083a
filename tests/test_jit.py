"""The numba cache of the package is dropped when a source compiled code may read changes."""

import os

from aeroguide._jit import drop_stale_cache


def _tree(tmp_path):
    pkg = tmp_path / "pkg"
    (pkg / "sub" / "__pycache__").mkdir(parents=True)
    (pkg / "__pycache__").mkdir()
    (pkg / "a.py").write_text("x = 1\n")
    (pkg / "sub" / "b.py").write_text("y = 2\n")
    cached = [pkg / "__pycache__" / "a.f-1.py311.nbi", pkg / "sub" / "__pycache__" / "b.g.nbc"]
    for c in cached:
        c.write_bytes(b"machine code")
    return pkg, cached


def test_cache_is_kept_while_sources_are_unchanged(tmp_path):
    pkg, cached = _tree(tmp_path)
    stamp = pkg / "__pycache__" / "stamp"
    assert drop_stale_cache(pkg, stamp)  # no stamp yet: the cache cannot be trusted
    for c in cached:
        c.write_bytes(b"recompiled")
    assert not drop_stale_cache(pkg, stamp)
    assert all(c.exists() for c in cached)


def test_editing_any_source_drops_every_cache_file(tmp_path):
    pkg, cached = _tree(tmp_path)
    stamp = pkg / "__pycache__" / "stamp"
    drop_stale_cache(pkg, stamp)
    for c in cached:
        c.write_bytes(b"recompiled")
    b = pkg / "sub" / "b.py"
    st = b.stat()
    b.write_text("y = 3\n")  # an equation another file's kernel inlines
    os.utime(b, ns=(st.st_atime_ns, st.st_mtime_ns + 1_000_000))
    assert drop_stale_cache(pkg, stamp)
    assert not any(c.exists() for c in cached)
    (pkg / "__pycache__" / "other.pyc").write_bytes(b"")  # bytecode is not numba's
    assert not drop_stale_cache(pkg, stamp)


def test_touching_a_source_or_editing_the_cli_keeps_the_cache(tmp_path):
    pkg, cached = _tree(tmp_path)
    stamp = pkg / "__pycache__" / "stamp"
    (pkg / "cli").mkdir()
    cli = pkg / "cli" / "main.py"
    cli.write_text("print('hi')\n")
    drop_stale_cache(pkg, stamp)
    for c in cached:
        c.write_bytes(b"recompiled")
    a = pkg / "a.py"
    st = a.stat()
    os.utime(a, ns=(st.st_atime_ns, st.st_mtime_ns + 1_000_000))  # same contents
    cli.write_text("print('hello')\n")  # no compiled code reads the CLI (layer rule)
    assert not drop_stale_cache(pkg, stamp)
    assert all(c.exists() for c in cached)
    (pkg / "a.py").write_text("x = 2\n")
    assert drop_stale_cache(pkg, stamp)


def test_every_cache_location_is_stamped_with_the_compiled_sources(monkeypatch, tmp_path):
    """The stamp of a cached function holds the digest of every source compiled code may read
    (a kernel inlines equations of other files), wherever numba caches; with NUMBA_CACHE_DIR
    the folder is named by the digest and the path in the package, not the install folder."""
    from pathlib import Path

    from numba.core import caching, config

    from aeroguide._jit import _sources_digest
    from aeroguide.model import layout

    digest = _sources_digest()
    locator = layout.mat3_vec._cache._impl.locator
    assert type(locator).__name__.startswith("Aeroguide")
    assert locator.get_source_stamp()[1] == digest
    monkeypatch.setattr(config, "CACHE_DIR", str(tmp_path))
    locator = caching.FunctionCache(layout.mat3_vec.py_func)._impl.locator
    assert locator.get_source_stamp()[1] == digest
    assert Path(locator.get_cache_path()) == tmp_path / f"aeroguide-{digest[:16]}/aeroguide/model"
