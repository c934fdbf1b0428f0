import numpy as np

from hydrosph.neighbours import NeighbourList


def brute(x, radius):
    d = np.sqrt(((x[:, None] - x[None]) ** 2).sum(-1))
    np.fill_diagonal(d, np.inf)
    return [set(np.flatnonzero(row < radius)) for row in d]


def test_cell_list_equals_brute_force():
    rng = np.random.default_rng(3)
    x = rng.uniform(0, 1, (800, 2))
    x[:5] += 50.0  # a few particles far away: the grid must stay O(N) and correct
    nl = NeighbourList(support_radius=0.05, skin=0.01)
    nl.build(x)
    ref = brute(x, 0.06)
    for i in range(len(x)):
        got = nl.nbr[nl.start[i]:nl.start[i + 1]]
        assert len(got) == len(set(got))
        assert set(got) == ref[i]


def test_rebuild_criterion_and_sort_permutation():
    rng = np.random.default_rng(4)
    x = rng.uniform(0, 1, (300, 2))
    nl = NeighbourList(0.05, 0.02)
    nl.build(x)
    y = x.copy()
    y[7] += [0.009, 0.0]
    assert not nl.needs_rebuild(y)
    y[7] += [0.002, 0.0]
    assert nl.needs_rebuild(y)
    perm = nl.sort_permutation(x)
    assert sorted(perm) == list(range(len(x)))
