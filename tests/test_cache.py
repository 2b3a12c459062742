"""The shared cache: bounded in bytes, hashed keys, oversized grasps not kept."""

from __future__ import annotations

import numpy as np
from graspopt import solver
from graspopt.solver import cache
from graspopt.solver.cache import LRU, nbytes
from graspopt.solver.model.examples import example


def test_the_budget_is_bytes_and_the_oldest_go_first():
    lru = LRU(max_bytes=8 * 1000 * 8)  # entries of up to 8000 bytes are kept
    for k in range(20):
        lru.get(str(k), lambda: np.zeros(1000))  # 8000 bytes each
    assert lru.bytes <= lru.max_bytes and len(lru) == 8
    assert lru.get("19", lambda: np.ones(1))[0] == 0.0  # still cached
    assert lru.get("0", lambda: np.ones(1))[0] == 1.0  # evicted, rebuilt


def test_an_entry_over_an_eighth_of_the_budget_is_not_kept():
    lru = LRU(max_bytes=80_000)
    big = lru.get("big", lambda: np.zeros(2000))  # 16 kB > 10 kB
    assert big.shape == (2000,) and len(lru) == 0 and lru.bytes == 0


def test_solve_and_analyse_share_one_cache_with_fixed_size_keys():
    cache.shared.clear()
    spec = example("paper-4.4")
    solver.analyse(spec)
    solver.solve(spec)
    keys = list(cache.shared._items)
    # the decomposition, the compiled grasp and the remembered validation of the dict spec
    assert len(keys) == 3 and all(len(k) == 64 for k in keys)
    assert cache.shared.bytes == sum(n for _, n in cache.shared._items.values()) > 0


def test_sizes_count_the_arrays_a_value_holds():
    d = solver.decompose(solver.grasp_matrices(solver.parse_spec(example("paper-4.1"))))
    assert nbytes(d) >= d.E.nbytes + d.P.nbytes + d.matrices.K.nbytes
