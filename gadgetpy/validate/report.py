"""The validation report (markdown + one PNG per scene) and the stored references file."""
import json
import math
import os

from gadgetpy.io.atomic import AtomicFiles

def load_references(path):
    if not os.path.exists(path):
        return {}
    with open(path) as f:
        return json.load(f)


def write_references(results, path):
    """Merge the measured figures of ``results`` into the references file (one entry per scene and
    resolution; the others are kept), written atomically with sorted keys so that a diff shows
    every figure that moved."""
    refs = load_references(path)
    for r in results:
        entry = refs.setdefault(r.scene, {})
        entry[str(r.n)] = {k: float(f"{v:.6g}") for k, v in sorted(r.metrics.items())}
    with AtomicFiles([path]) as (tmp,):
        with open(tmp, "w") as f:
            json.dump(refs, f, indent=1, sort_keys=True)
            f.write("\n")
    return refs


def order(results, key):
    """Convergence order of |metric| between the two highest resolutions: -d ln|e| / d ln(spacing)."""
    rs = sorted(results, key=lambda r: r.n)
    if len(rs) < 2 or key not in rs[-1].metrics:
        return None
    a, b = abs(rs[-2].metrics[key]), abs(rs[-1].metrics[key])
    per_side = rs[-1].npart ** (1 / 3) / rs[-2].npart ** (1 / 3)  # spacing ratio from the particle counts
    if a <= 0 or b <= 0 or per_side == 1:
        return None
    return math.log(a / b) / math.log(per_side)


def plot(scene, results, outdir):
    """The scene's solution at each resolution against its reference, as <scene>.png; None
    without matplotlib (pip install matplotlib)."""
    if scene.plot is None:
        return None
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        return None
    fig, ax = plt.subplots(figsize=(6, 4))
    for r in sorted(results, key=lambda r: r.n):
        scene.plot(r.outdir, r.n, ax)
    import re
    import textwrap

    ax.set_title(textwrap.fill(re.split(r"\.\s(?=[A-Z])", scene.doc)[0], 100), fontsize=7)  # the first sentence
    ax.legend(fontsize=7)
    name = f"{scene.name}.png"
    path = os.path.join(outdir, name)
    with AtomicFiles([path]) as (tmp,):
        fig.savefig(tmp, dpi=110, format="png")
    plt.close(fig)
    return name


def _cell(text):
    """A markdown table cell: its | escaped."""
    return text.replace("|", "\\|")


def markdown(scenes, results, refs, quick, context):
    lines = [f"# Validation report ({'quick' if quick else 'full'} run)", "",
             f"Made by `gadgetpy validate{' --quick' if quick else ''}` ({context}). Per scene and resolution: the error "
             "metric against the analytic or published reference, the tolerance (and where it comes from), "
             "the cost (wall and CPU seconds of the run in this process, its user-space instructions (perf's "
             "instructions:u, which the machine's load does not change), particle-steps per wall second, "
             "the peak resident memory of the process during the run) and the figure stored in "
             "`docs/validation_references.json` (rewritten by `--regenerate`). The first run of a "
             "kernel on a machine includes numba's compilation in its cost.", ""]
    total_pass = sum(r.passed for r in results)
    lines += [f"**{total_pass} of {len(results)} runs pass.**", ""]
    for name, scene in scenes.items():
        rs = [r for r in results if r.scene == name]
        if rs:
            lines += scene_section(name, scene, rs, refs)
    return "\n".join(lines) + "\n"


def scene_section(name, scene, results, refs, level=2, image_dir=None):
    """The report's section of one scene (its checks, reported figures, costs and plot) as lines;
    ``level`` is the heading's, ``image_dir`` a folder put before the PNG's name."""
    rs = sorted(results, key=lambda r: r.n)
    lines = []
    lines += [f"## {name}", "", scene.doc + ".", ""]
    lines += ["| resolution | N | quantity | value | error | tolerance | verdict |", "|---|---|---|---|---|---|---|"]
    for r in rs:
        for q, _ref, value, error, tol, _why in r.checks:
            lines.append(f"| {r.n} | {r.npart} | {_cell(q)} | {value:.5g} | {error:+.4g} | {tol:.4g} | "
                         f"{'OK' if abs(error) <= tol else 'FAILED'} |")
    whys = list(dict.fromkeys(c[5] for c in rs[0].checks))
    lines += ["", "Tolerances: " + "; ".join(whys) + ".", ""]
    if scene.reported:
        lines += ["Reported, no derived bound yet (against the stored figure):", "",
                  "| resolution | quantity | compared with | value | stored | moved |", "|---|---|---|---|---|---|"]
        for r in rs:
            for q, key, ref in scene.reported:
                value = r.metrics[key]
                stored = refs.get(name, {}).get(str(r.n), {}).get(key)
                lines.append(f"| {r.n} | {_cell(q)} | {_cell(ref)} | {value:.5g} | {'' if stored is None else f'{stored:.5g}'} "
                             f"| {'' if stored is None else f'{value - stored:+.3g}'} |")
        lines.append("")
    lines += ["| resolution | wall s | CPU s | instructions | steps | particle-steps/s | peak RSS MB (baseline) | "
              f"modules s | {scene.primary} | stored | moved |", "|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rs:
        c = r.cost
        stored = refs.get(name, {}).get(str(r.n), {}).get(scene.primary)
        value = r.metrics.get(scene.primary)
        moved = "" if stored is None else f"{value - stored:+.3g}"
        mods = ", ".join(f"{k} {v:.3g}" for k, v in r.modules.items())
        ins = c.get("instructions", float("nan"))
        lines.append(f"| {r.n} | {c['wall_s']:.3g} | {c['cpu_s']:.3g} | {'' if ins != ins else f'{ins:.3g}'} | "
                     f"{c['steps']} | "
                     f"{c['particle_steps_per_s']:.3g} | {c['peak_rss_mb']:.0f} ({c['baseline_rss_mb']:.0f}) | "
                     f"{mods} | {value:.4g} | {'' if stored is None else f'{stored:.4g}'} | {moved} |")
    p = order(rs, scene.primary) if scene.lattice else None
    if p is not None:
        lines += ["", f"Convergence order of |{scene.primary}| between the two highest resolutions: {p:.2f}."]
    png = getattr(rs[0], "png", None)
    if png:
        lines += ["", f"![{name}]({png})"]
    lines.append("")
    if image_dir:
        lines = [f"![{name}]({image_dir}/{line[len(name) + 4:]}" if line.startswith(f"![{name}](") else line
                 for line in lines]
    lines[0] = "#" * level + lines[0].lstrip("#")
    return lines


BEGIN, END = "<!-- gadgetpy validate: {} begin -->", "<!-- gadgetpy validate: {} end -->"


def update_doc(path, sections):
    """Put each scene's section ({name: lines}) into the markdown file ``path`` between its markers
    (BEGIN / END with the scene's name), replacing what was there; a scene without markers is
    appended at the end with them. The other scenes' sections and the rest of the file are kept."""
    with open(path) as f:
        text = f.read()
    for name, lines in sections.items():
        block = BEGIN.format(name) + "\n" + "\n".join(lines).rstrip() + "\n" + END.format(name)
        b, e = text.find(BEGIN.format(name)), text.find(END.format(name))
        if b >= 0 and e > b:
            text = text[:b] + block + text[e + len(END.format(name)):]
        else:
            text = text.rstrip("\n") + "\n\n" + block + "\n"
    with AtomicFiles([path]) as (tmp,):
        with open(tmp, "w") as f:
            f.write(text)
