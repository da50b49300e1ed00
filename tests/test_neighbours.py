"""Verlet list against brute force; history carried across rebuilds."""
import numpy as np
import pytest

from basalseis.dem.neighbours import build, cells_for
from naive import pairs_within


def _random_config(n, box, seed, radius=0.0025):
    rng = np.random.default_rng(seed)
    x = rng.random((n, 3)) * box
    r = radius * (0.8 + 0.4 * rng.random(n))
    fixed = rng.random(n) < 0.2
    return x, r, fixed


def _as_pairs(start, nbr):
    i = np.repeat(np.arange(len(start) - 1), np.diff(start))
    return sorted(zip(i.tolist(), nbr.tolist()))


@pytest.mark.parametrize("periodic", [(False, False, False), (True, False, True),
                                      (True, True, True), (False, True, False)])
@pytest.mark.parametrize("box_cells", [2, 5])
def test_list_matches_brute_force(periodic, box_cells):
    skin = 0.0005
    cutoff = 2 * 0.0025 * 1.2 + skin
    box = np.full(3, cutoff * box_cells * 1.05)
    x, r, fixed = _random_config(300, box, seed=box_cells)
    per = np.array(periodic)
    start, nbr, hist, touch = build(x, r, fixed, box, per, cells_for(box, cutoff), skin,
                                    np.zeros(1, np.int64), np.zeros(0, np.int32),
                                    np.zeros((0, 3)), np.zeros(0, np.bool_), False)
    assert _as_pairs(start, nbr) == pairs_within(x, r, fixed, box, per, skin)
    assert hist.shape == (0, 3)  # frictionless: no tangential history at all
    assert touch.shape == (len(nbr),) and not touch.any()  # no previous list: no contacts
    for i in range(len(start) - 1):  # rows are sorted (needed for the history merge)
        row = nbr[start[i]:start[i + 1]]
        assert np.all(np.diff(row) > 0)


def test_history_and_contact_flags_carried_across_rebuild():
    box = np.full(3, 0.03)
    x, r, fixed = _random_config(200, box, seed=7)
    per = np.array([True, True, True])
    ncell = cells_for(box, 2 * r.max() + 0.0005)
    start, nbr, hist, touch = build(x, r, fixed, box, per, ncell, 0.0005,
                                    np.zeros(1, np.int64), np.zeros(0, np.int32),
                                    np.zeros((0, 3)), np.zeros(0, np.bool_), True)
    pairs = _as_pairs(start, nbr)
    hist[:] = np.arange(len(pairs))[:, None] * np.array([1.0, 2.0, 3.0])
    touch[:] = np.arange(len(pairs)) % 3 == 0
    tagged = {p: hist[k].copy() for k, p in enumerate(pairs)}
    flagged = {p: touch[k] for k, p in enumerate(pairs)}
    x2 = x + np.random.default_rng(1).normal(0, 2e-4, x.shape)
    x2 %= box
    s2, n2, h2, t2 = build(x2, r, fixed, box, per, ncell, 0.0005, start, nbr, hist, touch,
                           True)
    kept = 0
    for k, p in enumerate(_as_pairs(s2, n2)):
        expected = tagged.get(p, np.zeros(3))
        np.testing.assert_array_equal(h2[k], expected)
        assert t2[k] == flagged.get(p, False)
        kept += p in tagged
    assert 0 < kept < len(pairs)  # some pairs survive the move, some do not
