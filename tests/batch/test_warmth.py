"""A batch's warm-up is skipped only while the kernel cache is as the last one of the same miniatures left it."""

from __future__ import annotations

import os

import pytest

from scanshade.batch import warmth


@pytest.fixture
def cache(tmp_path, monkeypatch):
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path))
    index = tmp_path / "src" / "kernel.nbi"
    index.parent.mkdir()
    index.write_bytes(b"index")
    return tmp_path, index


def test_a_note_says_warm_until_an_index_file_changes(cache):
    root, index = cache
    tasks = ["miniature of the gold sphere"]
    assert not warmth.known_warm(tasks)
    warmth.remember_warm(tasks)
    assert warmth.known_warm(tasks)
    assert not warmth.known_warm(["another miniature"])
    later = index.stat().st_mtime_ns + 10**9
    os.utime(index, ns=(later, later))   # a new variant written to the index
    assert not warmth.known_warm(tasks)


def test_a_cleared_or_grown_cache_is_not_warm(cache):
    root, index = cache
    tasks = ["t"]
    warmth.remember_warm(tasks)
    (root / "src" / "other.nbi").write_bytes(b"")
    assert not warmth.known_warm(tasks)
    warmth.remember_warm(tasks)
    index.unlink()
    assert not warmth.known_warm(tasks)


def test_an_empty_cache_is_never_known_warm(tmp_path, monkeypatch):
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path))
    warmth.remember_warm(["t"])
    assert not warmth.known_warm(["t"])
