"""``gadgetpy validate [SCENE ...] [--quick] [--out DIR] [--regenerate]``: run the validation
scenes (gadgetpy/validate/scenes.py) at two or three resolutions, compare each with its analytic
or published reference, and write a report (markdown + PNG plots) into --out; --regenerate
rewrites the stored figures (docs/validation_references.json). Exit status 1 when a check fails."""
import os
import shutil
import sys
import tempfile

from gadgetpy.errors import UserError


def repository_root():
    """The source tree holding params/ and docs/: the one the package was installed from in
    editable mode, else the current directory."""
    here = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    for root in (here, os.getcwd()):
        if os.path.isdir(os.path.join(root, "params")) and os.path.isdir(os.path.join(root, "docs")):
            return root
    raise UserError("validate: the scene files (params/) are neither beside the package nor in the current "
                    "directory: run from a source checkout of gadgetpy")


def references_path(root):
    """The stored figures of every scene and resolution (rewritten by --regenerate)."""
    return os.path.join(root, "docs", "validation_references.json")


def add_arguments(parser):
    from gadgetpy.validate.scenes import QUICK, SCENES

    parser.add_argument("scenes", nargs="*", metavar="SCENE",
                        help=f"scenes to run (default: all: {', '.join(SCENES)}; --quick: {', '.join(QUICK)})")
    parser.add_argument("--quick", action="store_true", help="tiny resolutions (a few minutes in all)")
    parser.add_argument("--out", default="validation", help="folder of the report (default ./validation)")
    parser.add_argument("--regenerate", action="store_true",
                        help="rewrite the stored figures of the scenes run (docs/validation_references.json)")
    parser.add_argument("--resolutions", type=lambda s: [int(x) for x in s.split(",")], default=None,
                        help="comma-separated resolutions instead of the scene's (e.g. 8,12)")
    parser.add_argument("--keep", action="store_true", help="keep the runs' output folders in OUT/runs")
    parser.add_argument("--doc", default=None, metavar="FILE",
                        help="also put each scene's section (heading level 4, plots linked relative to FILE) into "
                             "the markdown FILE between the scene's markers '<!-- gadgetpy validate: SCENE begin/end "
                             "-->', appended when it has none; the other scenes' sections are kept "
                             "(e.g. docs/validation.md)")


def validate(names=(), quick=False, out="validation", regenerate=False, resolutions=None, keep=False,
             references=None, root=None, log=sys.stderr, doc=None):
    from gadgetpy.validate import report, runner
    from gadgetpy.validate.scenes import QUICK, SCENES

    names = list(names) or list(QUICK if quick else SCENES)
    unknown = [n for n in names if n not in SCENES]
    if unknown:
        raise UserError(f"validate: unknown scene {', '.join(unknown)} (scenes: {', '.join(SCENES)})")
    if doc and not os.path.exists(doc):
        raise UserError(f"validate: --doc {doc}: no such file")
    root = root or repository_root()
    os.makedirs(out, exist_ok=True)
    refs_path = references or references_path(root)
    refs = report.load_references(refs_path)
    work = os.path.join(out, "runs") if keep else tempfile.mkdtemp(prefix="gadgetpy-validate-")
    results = []
    scenes = {n: SCENES[n] for n in names}
    try:
        for name, scene in scenes.items():
            these = []
            for n in resolutions or (scene.quick if quick else scene.full):
                print(f"gadgetpy validate: {name} at {n} ...", file=log, flush=True)
                r = runner.run(root, scene, n, quick, os.path.join(work, f"{name}_{n}"))
                verdict = "OK" if r.passed else "FAILED"
                print(f"  {verdict}: " + ", ".join(f"{k} {v:.4g}" for k, v in r.metrics.items())
                      + f"; {r.cost['wall_s']:.1f} s wall, {r.cost['cpu_s']:.1f} s CPU", file=log, flush=True)
                these.append(r)
            png = report.plot(scene, these, out)
            for r in these:
                r.png = png
            results += these
        context = (f"{os.cpu_count()} cores, load average {os.getloadavg()[0]:.1f} at the end"
                   if hasattr(os, "getloadavg") else "")
        text = report.markdown(scenes, results, refs, quick, context)
        from gadgetpy.io.atomic import AtomicFiles

        path = os.path.join(out, "validation.md")
        with AtomicFiles([path]) as (tmp,):
            with open(tmp, "w") as f:
                f.write(text)
        if doc:
            image_dir = os.path.relpath(os.path.abspath(out), os.path.dirname(os.path.abspath(doc)))
            report.update_doc(doc, {name: report.scene_section(name, scene, [r for r in results if r.scene == name],
                                                               refs, level=4, image_dir=image_dir)
                                    for name, scene in scenes.items()})
            print(f"gadgetpy validate: the sections of {', '.join(scenes)} written into {doc}", file=log)
        if regenerate:
            report.write_references(results, refs_path)
            print(f"gadgetpy validate: stored figures rewritten in {refs_path}", file=log)
    finally:
        if not keep:
            shutil.rmtree(work, ignore_errors=True)
    failed = [f"{r.scene} at {r.n}" for r in results if not r.passed]
    print(f"gadgetpy validate: {len(results) - len(failed)} of {len(results)} runs pass"
          + (f"; FAILED: {', '.join(failed)}" if failed else "") + f"; report in {path}", file=log)
    return results


def main(args):
    results = validate(args.scenes, args.quick, args.out, args.regenerate, args.resolutions, args.keep, doc=args.doc)
    return 0 if all(r.passed for r in results) else 1
