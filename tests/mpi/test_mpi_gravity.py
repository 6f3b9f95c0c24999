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
