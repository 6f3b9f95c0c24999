"""Domain decomposition on 2 ranks: work balance, memory cap, re-decomposition."""
from mpiutil import run_worker


def test_domains_balance_work_cap_memory_and_follow_imbalance():
    r = run_worker("domain_worker", timeout=300)
    assert r.returncode == 0, r.stderr
    out = {line.split()[1]: float(line.split()[2]) for line in r.stdout.splitlines() if line.startswith("check ")}
    assert out["exactly_once"] == 1
    # 40000 particles, total work W = 220000. The top leaves next to the cut are refined until
    # they hold at most W / (2 ranks x CUT_REFINEMENT 64) = 1719 (or <= GROUPSIZE 128
    # particles, <= 1280), and the cut is the leaf boundary nearest the middle: within half a
    # leaf, 860, of W / 2 = 110000, so the larger rank's work is < 1.0078 of the mean (without
    # the refinement: within a 2500-particle leaf, 11%). It must not be the particle-count cut
    # (which puts the 10x half on one rank: work ratio 10/5.5 = 1.82).
    assert out["work_balance"] < 1.0078
    assert out["count_ratio"] > 1.3  # balancing work moves particles: the light half's rank holds more
    # a 1000x corner would put ~all particles on one rank; the cap (1.5x the mean) blends in
    # the particle count: the ratio stays below 1.5 + one top leaf (2500 / 20000 = 0.125)
    assert out["memory_capped"] < 1.5 + 0.125
    assert out["redecomposed_on_imbalance"] == 1
    assert out["kept_when_balanced"] == 0
