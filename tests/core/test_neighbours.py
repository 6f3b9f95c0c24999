"""The neighbour service (gadgetpy/neighbours.py) on one rank against brute force: the pairs
within each target's radius (nearest periodic image, stretched box), their order, gather,
scatter_add, claim and deliver. (Across ranks: tests/mpi/test_lifecycle.py.)"""
import types

import numpy as np
import pytest

from gadgetpy.neighbours import NeighbourService
from gadgetpy.parallel.comm import SerialComm
from gadgetpy.particles import Particles

BOX = np.array([1.0, 0.5, 0.5])


def _sim(seed=3):
    rng = np.random.default_rng(seed)
    p = Particles([400, 0, 0, 0, 0, 30])
    p.pos[:] = rng.uniform(0, 1, (p.n, 3)) * BOX
    p.ids[:] = rng.permutation(np.arange(10, 10 + p.n)).astype(np.uint64)
    p.mass[:] = rng.uniform(0.5, 1.5, p.n)
    return types.SimpleNamespace(particles=p, comm=SerialComm(), boxsize=BOX, domain=None)


def _brute(p, targets, radius):
    out = []
    for k, t in enumerate(targets):
        dx = p.pos[:400] - p.pos[t]
        dx -= BOX * np.rint(dx / BOX)
        r = np.sqrt((dx ** 2).sum(axis=1))
        j = np.flatnonzero(r < radius[k])
        out.append(j[np.argsort(p.ids[j])])
    return out


def test_pairs_gather_and_scatter_against_brute_force():
    sim = _sim()
    p = sim.particles
    targets = np.arange(400, 430)
    radius = np.linspace(0.05, 0.2, 30)
    nb = NeighbourService(sim).search(targets, radius, source_type=0, fields=("mass",))
    expected = _brute(p, targets, radius)
    for k in range(30):
        got = nb.source[nb.offsets[k]:nb.offsets[k + 1]]
        assert np.array_equal(nb.owner_index[got], expected[k])  # the same sources, by ID
    assert nb.count().sum() > 100
    # gather: the neighbours' mass per target, summed in source-ID order
    mass = nb.gather(nb.values["mass"][nb.source])
    # (a sequential sum in that order: cumsum, not numpy's pairwise sum)
    assert np.array_equal(mass, [np.cumsum(p.mass[e])[-1] if len(e) else 0.0 for e in expected])
    # scatter_add: 1 per pair -> the number of targets that see each gas particle
    seen = nb.scatter_add(np.ones(len(nb.source)))
    counts = np.zeros(p.n)
    for e in expected:
        counts[e] += 1
    assert np.array_equal(seen, counts)
    # claim: each gas particle to the target of smallest ID among those that see it
    key, rank, index = nb.claim(nb.target_ids[nb.pair_target].astype(np.uint64))
    for g in range(400):
        seers = [t for k, t in enumerate(targets) if g in expected[k]]
        if seers:
            best = min(seers, key=lambda t: p.ids[t])
            assert key[g] == p.ids[best] and index[g] == best and rank[g] == 0
        else:
            assert index[g] == -1
    # deliver: the claimed gas masses summed onto their targets in key order
    claimed = np.flatnonzero(index >= 0)
    got = NeighbourService(sim).deliver(rank[claimed], index[claimed], p.mass[claimed], p.ids[claimed])
    for t in targets:
        mine = claimed[index[claimed] == t]
        mine = mine[np.argsort(p.ids[mine])]
        assert got[t] == (np.cumsum(p.mass[mine])[-1] if len(mine) else 0.0)


def test_the_result_does_not_depend_on_the_order_the_particles_are_stored_in():
    """The pairs are sorted by source ID and the sums run in ID order: permuting the storage of
    the gas gives the same sums, bit for bit."""
    sim = _sim()
    p = sim.particles
    targets = np.arange(400, 430)
    nb = NeighbourService(sim).search(targets, 0.15, source_type=0, fields=("mass",))
    a = nb.gather(nb.values["mass"][nb.source] * nb.r)
    perm = np.concatenate((np.random.default_rng(1).permutation(400), np.arange(400, 430)))
    sim.particles = p.take(perm)
    nb2 = NeighbourService(sim).search(targets, 0.15, source_type=0, fields=("mass",))
    b = nb2.gather(nb2.values["mass"][nb2.source] * nb2.r)
    assert np.array_equal(a, b)


@pytest.mark.parametrize("geometry", ["open", "cube", "stretched", "slab across the faces", "tiny box"])
def test_pairs_on_any_geometry_against_brute_force(geometry):
    """The search runs on the cell grid of gadgetpy.sph.neighbours (windowed to the occupied part of
    a periodic box, cells of the median radius): the pairs, their separations and distances must
    be the brute-force ones (nearest periodic image, r < radius), in target then source-ID order,
    for radii from 0 to beyond half the box (where several images of a source are within reach:
    one pair, the nearest image)."""
    rng = np.random.default_rng(7)
    box = {"open": None, "cube": np.ones(3), "stretched": np.array([1.0, 0.5, 0.25]),
           "slab across the faces": np.ones(3), "tiny box": np.full(3, 0.1)}[geometry]
    ng, nt = 500, 60
    p = Particles([ng, 0, 0, 0, nt, 0])
    extent = box if box is not None else np.array([3.0, 1.0, 2.0])
    p.pos[:] = rng.uniform(0, 1, (p.n, 3)) * extent
    if geometry == "slab across the faces":  # |x - 0| < 0.1 around the periodic face, clustered in y
        p.pos[:, 0] = np.mod(rng.normal(0.0, 0.04, p.n), 1.0)
        p.pos[:, 1] = np.mod(0.3 + rng.normal(0.0, 0.05, p.n), 1.0)
    p.ids[:] = rng.permutation(np.arange(10, 10 + p.n)).astype(np.uint64)
    p.mass[:] = 1.0
    sim = types.SimpleNamespace(particles=p, comm=SerialComm(), boxsize=box, domain=None)
    targets = np.arange(ng, ng + nt)
    scale = float(np.min(extent))
    radius = rng.uniform(0.0, 0.3, nt) * scale
    radius[:5] = [0.0, 0.6 * scale, 0.9 * scale, 1e-4 * scale, 0.51 * scale]
    nb = NeighbourService(sim).search(targets, radius, source_type=0)
    for k, t in enumerate(targets):
        dx = p.pos[:ng] - p.pos[t]
        if box is not None:
            dx -= box * np.rint(dx / box)
        r = np.sqrt(np.einsum("ij,ij->i", dx, dx))
        j = np.flatnonzero(r < radius[k])
        j = j[np.argsort(p.ids[j])]
        pairs = slice(nb.offsets[k], nb.offsets[k + 1])
        assert np.array_equal(nb.source[pairs], j), (k, radius[k])
        assert np.array_equal(nb.r[pairs], r[j]) and np.array_equal(nb.dx[pairs], dx[j])
    assert nb.count().sum() > 5 * nt and nb.count()[2] >= nb.count()[1] > 0


def test_the_grid_of_a_slab_covers_only_the_slab():
    """A periodic grid over points that fill a tenth of the box in x (across the faces): the
    windowed grid's period in x is the slab and a bin, not the box, and the candidates within R
    are the brute-force ones."""
    from gadgetpy.sph.neighbours import Grid, candidate_pairs

    rng = np.random.default_rng(2)
    pos = rng.uniform(0, 1, (3000, 3))
    pos[:, 0] = np.mod(rng.uniform(-0.05, 0.05, 3000), 1.0)
    R = 0.02
    grid = Grid(pos, np.ones(3), R, window=R)
    assert grid.shift is not None and grid.box[0] < 0.2 and grid.box[1] == 1.0
    t, s = candidate_pairs(grid, pos[:200], np.full(200, R))
    d = pos[None, :, :] - pos[:200, None, :]
    d -= np.rint(d)
    r = np.sqrt(np.sum(d * d, axis=-1))
    got = set(zip(t.tolist(), s.tolist()))
    assert set(zip(*np.nonzero(r < R * (1 - 1e-9)))) <= got <= set(zip(*np.nonzero(r < R * (1 + 1e-9))))
    assert len(got) - 200 > 100  # pairs beyond the targets themselves


def test_an_infinite_radius_sees_every_source_and_nan_none():
    sim = _sim()
    nb = NeighbourService(sim).search(np.arange(400, 403), [np.inf, np.nan, 0.1], source_type=0)
    assert nb.count()[0] == 400 and nb.count()[1] == 0 and 0 < nb.count()[2] < 400
