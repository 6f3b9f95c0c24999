"""What a run models and what each part of it costs, for the user (issue 16, item 4).

``modules_table(sim)``: at the start, every module that is on with the key that switched it on
(the ModuleSpec's ``switch`` and its value, and the ModuleSpec's extra condition, e.g. SPH needs
gas in the ICs), the scheme it runs, and the declared modules that are off with the key that
would switch them on.

``cost_table(sim)``: at the end, the wall-clock seconds of each module (``sim.timings`` is keyed
by module id) and of the core's parts (drift, kick, timesteps, domain, snapshot, restart, rest),
each with its share of the job's wall time, and the particle-updates of the job per second of
each module.
"""
from gadgetpy import modules as modulereg


def _value(params, key):
    value = params[key]
    if isinstance(value, bool):
        return "true" if value else "false"
    return f"{value:g}" if isinstance(value, float) else str(value)


def modules_table(sim):
    """The text block printed at the start of a run (stderr and info.txt)."""
    params = sim.params
    on = {m.id: m for m in sim.modules}
    lines = ["gadgetpy: modules on (id, switched on by, scheme):\n"]
    off, rows = [], []
    for spec in modulereg.specs():
        why = f"{spec.switch}: {_value(params, spec.switch)}"
        if spec.id in on:
            if spec.condition is not None:
                why += f" and {spec.condition_doc or 'its condition'}"
            rows.append((spec.id, why, on[spec.id].name))
        elif params[spec.switch]:  # switched on but its condition is not met
            off.append(f"{spec.id} ({why}, but not {spec.condition_doc or 'its condition'})")
        else:
            off.append(f"{spec.id} ({why})")
    width = max([len(why) for _, why, _ in rows], default=0)
    lines += [f"  {mid:<14s} {why:<{width}s}  {name}\n" for mid, why, name in rows]
    if not sim.modules:
        lines.append("  none: the particles move ballistically\n")
    if off:
        lines.append(f"  off: {', '.join(off)}\n")
    preset = getattr(params, "preset_keys", {})
    if preset:
        lines.append(f"  AccuracyPreset {params['AccuracyPreset']} set: "
                     + ", ".join(f"{k} {v:g}" for k, v in preset.items()) + " (the file's own keys win)\n")
    return "".join(lines)


CORE_PARTS = ("drift", "kick", "timesteps", "domain", "snapshot", "restart")


def cost_table(sim, particle_updates=None):
    """The text block printed at the end of a run: seconds and share of the wall time per module,
    then the core's parts; ``particle_updates``: the active particle-steps of the job (optional)."""
    total = max(sim.wall_used(), 1e-300)
    timings = sim.timings
    lines = [f"gadgetpy: cost per module (wall-clock seconds of this job, {total:.3g} s in all):\n"]
    for module in sim.modules:
        s = timings.get(module.id, 0.0)
        rate = f"  {particle_updates / s:.3g} particle-updates/s" if particle_updates and s > 0 else ""
        lines.append(f"  {module.id:<14s} {s:10.3f} s {100 * s / total:5.1f}%{rate}\n")
    core = [(k, timings.get(k, 0.0)) for k in CORE_PARTS]
    rest = total - sum(timings.values())
    core.append(("rest", rest))  # set-up, ICs, the first forces, bookkeeping and logs
    lines.append("  core: " + ", ".join(f"{k} {s:.3g} s ({100 * s / total:.1f}%)" for k, s in core) + "\n")
    return "".join(lines)
