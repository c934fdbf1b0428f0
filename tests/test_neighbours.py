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


def test_far_outliers_keep_cells_small_and_lists_exact():
    """A few particles thrown far away (a splash) must not coarsen the grid for everyone."""
    from hydrosph.neighbours import CellGrid

    rng = np.random.default_rng(3)
    x = rng.uniform(0, 1, (2000, 2))
    x[:3] = [[500.0, 500.0], [500.01, 500.0], [-300.0, 2.0]]   # two close together, far away
    grid = CellGrid(x, 0.03)
    assert grid.cell == 0.03
    nl = NeighbourList(0.03, 0.0)
    nl.build(x)
    ref = brute(x, 0.03)
    for i in range(len(x)):
        assert set(nl.nbr[nl.start[i]:nl.start[i + 1]]) == ref[i]
    assert 1 in ref[0] and 0 in ref[1]
