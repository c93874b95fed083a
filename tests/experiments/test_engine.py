"""Where a study runs: the local and the Dask engine give the same results in item order."""

from __future__ import annotations

import pytest

from aeroguide.experiments.engine import Engine, chunk_ranges, map_chunks


def _pairs(items):
    return [(i, i * 0.5) for i in items]


def _short(items):
    return list(items)[:-1]


@pytest.mark.parametrize(("n", "size"), [(1, 1), (7, 3), (9, 3), (4, 10)])
def test_chunk_ranges_cover_every_item_once_in_order(n, size):
    ranges = chunk_ranges(n, size)
    assert [i for r in ranges for i in r] == list(range(n))
    assert all(0 < len(r) <= size for r in ranges)


def test_local_results_do_not_depend_on_the_chunking():
    items = list(range(11))
    seen = []
    out = map_chunks(_pairs, items, Engine(chunk=4), progress=lambda d, n: seen.append((d, n)))
    assert out == map_chunks(_pairs, items) == _pairs(items)
    assert seen == [(4, 11), (8, 11), (11, 11)]


def test_a_chunk_that_drops_results_is_an_error():
    with pytest.raises(ValueError, match="a chunk of 3 items returned 2 results"):
        map_chunks(_short, [1, 2, 3])


def test_bad_engine_settings_name_the_field():
    with pytest.raises(ValueError, match="name"):
        Engine(name="ray")
    with pytest.raises(ValueError, match="workers"):
        Engine(name="dask", workers=0)


def test_dask_local_cluster_gives_the_local_results():
    pytest.importorskip("distributed")
    items = list(range(13))
    seen = []
    out = map_chunks(
        _pairs, items, Engine(name="dask", workers=2, chunk=3), progress=lambda d, n: seen.append(d)
    )
    assert out == _pairs(items) and len(seen) == 5 and seen[-1] == 13
