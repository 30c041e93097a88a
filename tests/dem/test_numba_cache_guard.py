"""The guard against stale numba cache files (numba checks only a kernel's own source file)."""

import numba

import dem


def test_cache_dropped_when_any_module_changes(tmp_path, monkeypatch):
    monkeypatch.setattr(numba.config, "CACHE_DIR", str(tmp_path))
    sub = tmp_path / "dem_src"
    sub.mkdir()
    cached = sub / "contacts.pair_force-16.py311.nbi"
    foreign = sub / "othermodule.kernel-3.py311.nbi"
    cached.write_text("x")
    foreign.write_text("x")
    (tmp_path / "dem_sources.sha1").write_text("not the current sources")
    dem._drop_stale_numba_cache()
    assert not cached.exists()          # a module of the package: dropped
    assert foreign.exists()             # not ours: kept
    stamp = (tmp_path / "dem_sources.sha1").read_text()
    assert len(stamp) == 40
    cached.write_text("x")
    dem._drop_stale_numba_cache()       # sources unchanged: the cache is kept
    assert cached.exists() and (tmp_path / "dem_sources.sha1").read_text() == stamp
