"""Domain decomposition and distributed tree gravity on 2 ranks against one rank (bit for bit)."""
import pytest

from mpiutil import run_worker


def checks(result):
    assert result.returncode == 0, result.stderr
    out = {}
    for line in result.stdout.splitlines():
        if line.startswith("check "):
            _, name, rank, *values = line.split()
            out.setdefault(name, {})[int(rank)] = values
    return out


@pytest.mark.parametrize("geometry", ["open", "periodic"])
def test_distributed_tree_forces_equal_single_rank_bitwise(geometry):
    # 12000 particles: a clump and a background (periodic, Ewald) or a cored cloud (open); a third
    # of them inactive; geometric and relative criteria. The locally essential tree holds the
    # single-rank tree's nodes with the same moments, so the forces must be the same bits.
    out = checks(run_worker("gravity_worker", 12000, geometry, timeout=600))
    for rank in (0, 1):
        assert out["exactly_once"][rank] == ["1"], "the exchange lost or duplicated particles"
        assert out["forces_mode0"][rank][0] == "1", f"geometric criterion differs: {out['forces_mode0'][rank]}"
        assert out["forces_mode1"][rank][0] == "1", f"relative criterion differs: {out['forces_mode1'][rank]}"
    counts = [int(out["balanced"][r][0]) for r in (0, 1)]
    # equal work per particle at the first decomposition: the cut falls at half the particles,
    # to within one top leaf (at most N / (2 ranks x TopNodeFactor 8) = 750 particles)
    assert abs(counts[0] - counts[1]) <= 2 * 750


def test_distributed_mesh_force_equals_single_rank_bitwise():
    # TSC + interlacing and CIC, a stretched box (16 x 16 x 32 mesh); rank 0's particles lie
    # within 0.1 L of x = 0 on both sides of the periodic boundary, rank 1's fill the rest
    # with a clump. Each rank works on the box of mesh nodes its particles touch; the mesh is
    # summed in integer units, so the forces must be the single-rank bits.
    out = checks(run_worker("pm_worker", timeout=600))
    for rank in (0, 1):
        assert out["same_order3"][rank][0] == "1", out["same_order3"][rank]
        assert out["same_order2"][rank][0] == "1", out["same_order2"][rank]
    start, size, shape = ([int(v) for v in out["box"][0][3 * k:3 * k + 3]] for k in range(3))
    # rank 0: x / h in (14.4, 16) and [0, 1.6) on 16 planes; TSC reaches the nodes c - 1 .. c + 1
    # around the nearest node c = floor(x / h + 1/2), the interlaced mesh (nodes at +h/2)
    # c = floor(x / h): planes 13, 14, 15, 0, 1, 2, 3, a cyclic box of 7 from 13; y, z filled
    assert shape == [16, 16, 32]
    assert start[0] == 13 and size[0] == 7, (start, size)
    assert size[1:] == shape[1:]
