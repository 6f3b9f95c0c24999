"""The cooling module's one-pass kernel on SPH's fields (cool_gas_fields, what the module runs for the
entropy formulation) against its array path through the thermal interface (hydro.state, cool_gas,
hydro.set_u), on varied particles."""
import numpy as np
import pytest

from gadgetpy.integrator import ActiveSet, Interval
from gadgetpy.simulation import Simulation
from test_cooling_run import _box


@pytest.mark.parametrize("threads", [False, True])
def test_fused_kernel_gives_the_bits_of_the_array_path(tmp_path, monkeypatch, threads):
    """Both paths do the same floating-point operations in the same order (the predicted entropy, u and
    du/dt, the split where the hydrodynamics heated by more than the energy, the unit conversions, the
    implicit update, the entropy and u for the new energy), so they must agree to the bit, on every
    field they write (entropy, u, ElectronAbundance, NeutralHydrogenAbundance) and leave every other
    particle alone. Varied on purpose: temperatures 1e2..1e7 K, densities over 4 decades, a UV background
    and metal lines (metallicity 0..3 solar, some negative: clipped to 0), dA/dt of both signs (some heating
    by more than the energy: the split), predicted entropies (lag != 0), cooling off for some (the
    no-cooling tick in the future), a per-particle dt, a random active subset, code units carrying h
    (0.7, as comoving runs' do) and, with threads, the parallel kernel."""
    from gadgetpy.cooling import api

    from gadgetpy.cooling import DEFAULT_TREECOOL

    params, tables, u0, rho, tc = _box(tmp_path, n=6, extra={"TreecoolFile": DEFAULT_TREECOOL, "METAL_COOLING": True})
    sim = Simulation.from_file(params, progress=False, max_steps=0)
    p, hydro = sim.particles, sim.hydro
    cooling = [m for m in sim.modules if m.id == "cooling"][0]
    assert hydro.kernel_fields(np.arange(3)) is not None  # the default SPH: the entropy formulation
    ng = int(p.npart[0])
    rng = np.random.default_rng(7)
    sph = [m for m in sim.modules if m.id == "sph"][0]
    p.rho[:] = rho * 10 ** rng.uniform(-2, 2, ng)
    g1 = sph.gamma - 1.0
    u = u0 * 10 ** rng.uniform(-4, 1, ng)  # ~1e2..1e7 K
    p.entropy[:] = g1 * u / p.rho**g1
    p.dAdt[:] = p.entropy / tc * rng.normal(0.0, 3.0, ng)
    sph.lag[:] = tc * rng.uniform(-0.3, 0.3, ng)
    p.cool_ne[:] = rng.uniform(0.0, 1.2, ng)
    p.metallicity[:ng] = tables.solar_metallicity * rng.uniform(-0.5, 3.0, ng)
    p.sph_no_cooling_until[:] = np.where(rng.random(ng) < 0.2, sim.ti + 1000, -1)
    gas = np.sort(rng.choice(ng, ng // 2, replace=False))
    ti1 = sim.ti + rng.integers(1, 2**12, len(gas)) * 2**8
    dt = Interval(sim.integrator, np.full(len(gas), sim.ti, dtype=np.int64), ti1).dt
    assert np.ptp(dt) > 0
    p.dAdt[gas] = p.entropy[gas] / dt * rng.normal(0.0, 1.5, len(gas))  # |dA| ~ A: some heated by more than A
    cooling.h = 0.7
    if threads:
        monkeypatch.setattr(api, "THREADS_MIN", 0)
    names = ("entropy", "u", "cool_ne", "cool_nhi", "dAdt", "rho", "metallicity")
    start = {k: getattr(p, k).copy() for k in names}
    start["lag"] = sph.lag.copy()
    cooling._subgrid_arrays(sim, gas, dt)
    ref = {k: getattr(p, k).copy() for k in names}
    for k in names:
        getattr(p, k)[...] = start[k]
    sph.lag[:] = start["lag"]
    active = ActiveSet(p, gas)  # (gas first: type-relative = absolute indices)

    class _Interval:  # the module takes the steps of the active gas from the step's interval
        def subset(self, sel):
            return self

    _Interval.dt = dt
    cooling.subgrid(sim, active, _Interval())
    for k in names:
        assert np.array_equal(getattr(p, k), ref[k]), k
    others = np.setdiff1d(np.arange(ng), gas)
    changed = ref["entropy"] != start["entropy"]
    assert changed[gas].mean() > 0.9 and not changed[others].any()
    assert np.array_equal(p.cool_ne[others], start["cool_ne"][others])
    # the varied inputs reached the branches: cooling off, the split (u_0 = u - dt du/dt <= 0), clipped
    # metallicity
    from gadgetpy.sph.module import predicted_entropy

    a_pred = predicted_entropy(start["entropy"], start["dAdt"], start["lag"])[gas]
    rg = start["rho"][gas] ** g1
    u_start = a_pred * rg / g1 - start["dAdt"][gas] * rg / g1 * dt
    assert (u_start <= 0).sum() >= 3 and (u_start > 0).sum() >= 30
    assert (start["metallicity"][gas] < 0).sum() >= 3 and (p.sph_no_cooling_until[gas] > sim.ti).sum() >= 3
