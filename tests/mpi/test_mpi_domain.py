"""Domain decomposition on 2 ranks: work balance, memory cap, re-decomposition."""
from mpiutil import run_worker


def test_domains_balance_work_cap_memory_and_follow_imbalance():
    r = run_worker("domain_worker", timeout=300)
    assert r.returncode == 0, r.stderr
    out = {line.split()[1]: float(line.split()[2]) for line in r.stdout.splitlines() if line.startswith("check ")}
    assert out["exactly_once"] == 1
    # 40000 particles, top leaves of at most N / (2 ranks x 8) = 2500 particles: the cut is
    # within one top leaf's work of the middle, i.e. within 2500 x 10 / 220000 = 11% of the
    # mean work per rank (220000 / 2), and it must not be the particle-count cut (which puts
    # the 10x half on one rank: work ratio 10/5.5 = 1.82)
    assert out["work_balance"] < 1.12
    assert out["count_ratio"] > 1.3  # balancing work moves particles: the light half's rank holds more
    # a 1000x corner would put ~all particles on one rank; the cap (1.5x the mean) blends in
    # the particle count: the ratio stays below 1.5 + one top leaf (2500 / 20000 = 0.125)
    assert out["memory_capped"] < 1.5 + 0.125
    assert out["redecomposed_on_imbalance"] == 1
    assert out["kept_when_balanced"] == 0
