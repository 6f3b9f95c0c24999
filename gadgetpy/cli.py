"""The command line: gadgetpy run | ic | convert | info | params | fof | demo | compile | validate.

User mistakes (``gadgetpy.errors.UserError``) end as one line ``gadgetpy: error: ...`` and exit
status 1, without a traceback; warnings print as ``gadgetpy: warning: ...``. A run stopped by a
signal (``gadgetpy.errors.Interrupted``: restart files written) prints one line and exits with
128 + the signal number (130 for SIGINT); Ctrl-C before the first step, 130 and no restart file. Under MPI (more than
one rank), any error on any rank stops every rank (``gadgetpy.parallel.failure``):
``gadgetpy: error: (rank R) ...``, exit status 1.
"""
import argparse
import os
import sys
import warnings

import numpy as np

from gadgetpy import __version__
from gadgetpy.errors import Interrupted, UserError
from gadgetpy.parallel import failure, threads


def _warning_line(message, category, filename, lineno, file=None, line=None):
    print(f"gadgetpy: warning: {message}", file=sys.stderr if file is None else file)


# ----------------------------------------------------------------------------------- run
def cmd_run(args):
    from gadgetpy import simulation

    status = simulation.run(args.paramfile, config=args.config, restart_run=args.restart, max_steps=args.steps,
                            progress=not args.quiet)
    return 0 if status in ("finished", "stopped") else 1


# ----------------------------------------------------------------------------------- ic
def _add_ic_output_options(parser, required=True):
    parser.add_argument("-o", "--output", required=required, help="output file (base name for --files > 1)")
    parser.add_argument("--format", choices=["hdf5", "gadget1", "gadget2"], default="hdf5",
                        help="file format (default hdf5)")
    parser.add_argument("--files", type=int, default=1, help="number of files (default 1)")


def cmd_ic(scene_name, argv):
    import gadgetpy.ic as ic
    from gadgetpy.io import formats

    module = ic.scene_module(scene_name)
    parser = argparse.ArgumentParser(prog=f"gadgetpy ic {scene_name}", description=ic.SCENES[scene_name][1])
    _add_ic_output_options(parser)
    module.add_arguments(parser)
    args = parser.parse_args(argv)
    if args.files < 1:
        raise UserError(f"--files = {args.files} must be at least 1")
    data = module.make(args)
    fmt = formats.FORMAT_BY_NAME[args.format]
    written = formats.write_file(data, args.output, fmt=fmt, nfiles=args.files)
    counts = data.npart()
    print(f"gadgetpy: wrote {', '.join(written)} ({scene_name}: "
          + ", ".join(f"{int(n)} of type {t}" for t, n in enumerate(counts) if n) + ")")
    return 0


# ----------------------------------------------------------------------------------- convert
def cmd_convert(args):
    from gadgetpy.io import formats

    if args.to is None:
        if args.output.endswith(".hdf5"):
            args.to = "hdf5"
        else:
            raise UserError(f"{args.output}: give the output format with --to hdf5|gadget1|gadget2")
    data = formats.read_file(args.input)
    written = formats.write_file(data, args.output, fmt=formats.FORMAT_BY_NAME[args.to], nfiles=args.files)
    print(f"gadgetpy: wrote {', '.join(written)}")
    return 0


# ----------------------------------------------------------------------------------- info
def cmd_info(args):
    from gadgetpy.io import formats
    from gadgetpy.io.ics import check_snapshot

    if _is_group_catalogue(args.file):
        return _info_group_catalogue(args.file)
    fmt, names = formats.detect_format(args.file)
    data = formats.read_file(args.file)
    h = data.header
    print(f"{args.file}: {formats.FORMAT_NAMES[fmt]}, {len(names)} file(s)")
    comoving = int(data.parameters.get("ComovingIntegrationOn", 0)) == 1
    print(f"  Time {h['Time']:.8g}" + (f"  (scale factor; redshift {h['Redshift']:.6g})" if comoving else
                                       f"  Redshift {h['Redshift']:.6g}"))
    print(f"  BoxSize {h['BoxSize']:.8g}")
    units = {k: data.parameters[k] for k in ("UnitLength_in_cm", "UnitMass_in_g", "UnitVelocity_in_cm_per_s")
             if k in data.parameters}
    if units:
        print("  units: " + ", ".join(f"{k} = {v:.6g}" for k, v in units.items()))
    else:
        print("  units: not recorded in the file")
    for key in ("Omega0", "OmegaLambda", "OmegaBaryon", "HubbleParam"):
        if key in data.parameters or key in h:
            print(f"  {key} {data.parameters.get(key, h.get(key))}")
    for key in ("Schemes", "Kernel", "SmoothingLengthConvention", "GadgetpyVersion"):
        if key in h:
            print(f"  {key}: {h[key]}")
    print(f"  {'type':>4} {'count':>12} {'mass':>24}  datasets")
    for t in data.types():
        sets = data.particles[t]
        if "Masses" in sets:
            m = sets["Masses"]
            mass = f"{m.min():.5g} .. {m.max():.5g}"
        else:
            mass = f"{h['MassTable'][t]:.6g} (MassTable)"
        listing = ", ".join(f"{name}{'' if a.ndim == 1 else 'x' + str(a.shape[1])}:{a.dtype.str[1:]}"
                            for name, a in sets.items())
        print(f"  {t:>4} {data.npart()[t]:>12} {mass:>24}  {listing}")
    _describe_datasets(data)
    if args.check:
        box = None
        if h["BoxSize"] > 0:
            box = np.full(3, float(h["BoxSize"]))
            for axis, key in enumerate(("LONG_X_BITS", "LONG_Y_BITS", "LONG_Z_BITS")):
                box[axis] /= 2.0 ** int(data.config.get(key, 0))
        errors, notes = check_snapshot(data, args.file, box)
        for note in notes:
            print(f"warning: {note}")
        for error in errors:
            print(f"error: {error}")
        if errors:
            print(f"{args.file}: a run would refuse this file ({len(errors)} problems)")
            return 1
        print(f"{args.file}: OK, a run would accept it" + (" (periodic box checks with BoxSize "
                                                            f"{box.tolist()})" if box is not None else ""))
    return 0


def _is_group_catalogue(path):
    """A GADGET fof_tab / fof_subhalo_tab HDF5 file: Header with group counts, no particles."""
    import h5py

    try:
        with h5py.File(path, "r") as f:
            return "Group" in f and "Ngroups_Total" in f["Header"].attrs
    except (OSError, KeyError):
        return False


def _info_group_catalogue(path, largest=10):
    from gadgetpy.analysis.fof import read_fof_tab

    header, groups = read_fof_tab(path)
    print(f"{path}: GADGET group catalogue (fof_tab), {header.get('NumFiles', 1)} file(s)")
    print(f"  Time {header.get('Time', 0.0):.8g}  Redshift {header.get('Redshift', 0.0):.6g}  "
          f"BoxSize {header.get('BoxSize', 0.0):.8g}" + ("  (open boundaries)" if not header.get("BoxSize") else ""))
    print(f"  groups {int(header['Ngroups_Total'])}, particles in groups (IDs) {int(header.get('Nids_Total', 0))}, "
          f"subhalos {int(header.get('Nsubhalos_Total', 0))}"
          + (f", linking length {header['LinkingLength']:.6g}" if "LinkingLength" in header else ""))
    print("  datasets: " + (", ".join(f"Group/{k}{'x' + str(v.shape[1]) if v.ndim > 1 else ''}"
                                      for k, v in groups.items() if k != "IDs") or "none (no groups)")
          + (", IDs/ID" if "IDs" in groups else ""))
    n = min(largest, len(groups.get("GroupLen", [])))
    if n:
        print(f"  the {n} largest groups:\n  {'group':>6} {'GroupLen':>10} {'GroupMass':>14}  GroupPos")
        for g in range(n):
            pos = " ".join(f"{x:.6g}" for x in groups["GroupPos"][g])
            print(f"  {g:>6} {int(groups['GroupLen'][g]):>10} {float(groups['GroupMass'][g]):>14.6g}  {pos}")
    return 0


def _describe_datasets(data):
    """One line per dataset name: its meaning and units, from the field table."""
    from gadgetpy import fields as fieldtable

    names = sorted({name for sets in data.particles.values() for name in sets})
    units = [data.parameters.get(k) for k in ("UnitLength_in_cm", "UnitMass_in_g", "UnitVelocity_in_cm_per_s")]
    comoving = int(data.parameters.get("ComovingIntegrationOn", 0)) == 1
    print("  datasets:")
    for name in names:
        field = fieldtable.by_dataset(name)
        if field is None:
            print(f"    {name:24} (not a gadgetpy field; carried through conversions)")
            continue
        if not field.has_units:
            unit = "dimensionless"
        else:
            powers = " ".join(f"{sym}^{e}" for sym, e in (("L", field.length), ("M", field.mass),
                                                          ("V", field.velocity)) if e)
            unit = f"code {powers or '1'}"
            if all(u is not None for u in units):
                to_cgs = units[0]**field.length * units[1]**field.mass * units[2]**field.velocity
                unit += f" = {to_cgs:.6g} cgs"
            if comoving and (field.a_scaling or field.h_scaling):
                unit += f", times a^{field.a_scaling:g} h^{field.h_scaling:g}"
        print(f"    {name:24} {field.doc}; {unit}")


# ----------------------------------------------------------------------------------- params
def cmd_params(args):
    from gadgetpy.params import loader
    from gadgetpy.params.schema import registry

    if args.list or args.action is None:
        rows = sorted(registry().values(), key=lambda p: (p.module, p.kind, p.name))
        table = [("name", "type", "kind", "default", "unit", "module", "doc")]
        table += [(p.name, p.type.__name__, p.kind, "(required)" if p.required else "(not set)" if p.default is None else repr(p.default), p.unit,
                   p.module, p.doc) for p in rows]
        widths = [max(len(row[i]) for row in table) for i in range(6)]  # no column is cut
        for row in table:
            print(" ".join(cell.ljust(w) for cell, w in zip(row, widths)) + " " + row[6])
        return 0
    if args.file is None:
        raise UserError(f"gadgetpy params {args.action}: give a parameter file")
    if args.action == "check":
        params = loader.load(args.file, args.config)
        ics = _check_ic_file(args.file, params)
        print(f"{args.file}: {len(params.given())} parameters OK, {ics}"
              + (f", {len(params.ignored)} GADGET keys ignored" if params.ignored else ""))
        return 0
    if args.action == "convert":
        values, config_values = loader.read_values(args.file, args.config)
        values.update(config_values)
        params = loader.ParameterSet.from_dict(values, args.file)  # checks every key
        out = args.output or os.path.splitext(args.file)[0] + ".yml"
        text = loader.to_yaml_text(params.given(), f"converted by gadgetpy {__version__} from {args.file}")
        if params.ignored:
            text += "# GADGET keys that gadgetpy ignores:\n" + "".join(f"# {k}: {v}\n" for k, v in params.ignored.items())
        from gadgetpy.io.atomic import AtomicFiles

        with AtomicFiles([out]) as (tmp,):
            with open(tmp, "w") as f:
                f.write(text)
        print(f"gadgetpy: wrote {out}")
        return 0
    raise UserError(f"unknown params action {args.action}")


def _check_ic_file(source, params):
    """What a run would do with InitCondFile: read it (its format checked), or make it with
    InitCondGenerator; a UserError when neither can be."""
    from gadgetpy.io import formats

    path, generator = params["InitCondFile"], params["InitCondGenerator"]
    try:
        counts = formats.scan_file(path, expected_format=params["ICFormat"], what="InitCondFile").totals()
    except UserError as err:
        if not generator or os.path.exists(path):
            raise UserError(f"{source}: InitCondFile: {err}") from None
    else:
        if params["SELFGRAVITY"]:  # every type in the ICs needs its softening, as the run's set-up checks
            from gadgetpy.gravity.module import softening_per_type

            try:
                softening_per_type(params, params["TimeBegin"], bool(params["ComovingIntegrationOn"]), counts)
            except UserError as err:
                raise UserError(f"{source}: {err}") from None
        return f"InitCondFile {path} readable ({', '.join(f'{n} of type {t}' for t, n in enumerate(counts) if n)})"
    from gadgetpy.ic import SCENES

    scene = generator.split()[0] if generator.split() else ""
    if scene not in SCENES:
        raise UserError(f"{source}: InitCondGenerator: {scene!r} is not a scene of 'gadgetpy ic' "
                        f"({', '.join(SCENES)})")
    return f"InitCondFile {path} to be made by 'gadgetpy ic {generator}'"


# ----------------------------------------------------------------------------------- fof
def cmd_fof(args):
    from gadgetpy.analysis import fof

    return fof.main(args)


# ----------------------------------------------------------------------------------- demo
def cmd_validate(args):
    from gadgetpy import validate

    return validate.main(args)


def cmd_demo(args):
    from gadgetpy import demo

    return demo.run_demo(args.outdir, quiet=args.quiet)


# ----------------------------------------------------------------------------------- compile
def cmd_compile(args):
    from gadgetpy import compile as compiler

    return compiler.main(args)


# ----------------------------------------------------------------------------------- main
def build_parser(with_fof_options=True):
    parser = argparse.ArgumentParser(prog="gadgetpy", description="Gadget-style cosmological N-body + SPH code.")
    parser.add_argument("--version", action="version", version=f"gadgetpy {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")

    run = sub.add_parser("run", help="run a simulation from a parameter file",
                         description="Run a simulation from a YAML or GADGET-2/4 text parameter file.")
    run.add_argument("paramfile", help="parameter file (.yml/.yaml: YAML; anything else: GADGET text format)")
    run.add_argument("--config", help="GADGET-4 Config.sh whose options apply to this run")
    run.add_argument("--restart", action="store_true", help="resume from OutputDir/restartfiles")
    run.add_argument("--steps", type=int, default=None, metavar="N",
                     help="stop after N steps and write restart files (as at TimeLimitCPU)")
    run.add_argument("--quiet", action="store_true", help="no progress line on stderr")

    import gadgetpy.ic as ic

    icp = sub.add_parser("ic", help="make initial conditions for a built-in scene", add_help=True,
                         description="Make initial conditions. Scenes: " + "; ".join(
                             f"{k}: {v[1]}" for k, v in ic.SCENES.items()) +
                         ". 'gadgetpy ic SCENE --help' lists a scene's options.")
    icp.add_argument("scene", choices=list(ic.SCENES), help="scene name")
    _add_ic_output_options(icp, required=False)

    conv = sub.add_parser("convert", help="convert ICs or snapshots between formats",
                          description="Convert any supported IC or snapshot (HDF5, binary format 1 or 2, one or "
                                      "several files) to any other.")
    conv.add_argument("input")
    conv.add_argument("output", help="output file, or base name when --files > 1")
    conv.add_argument("--to", choices=["hdf5", "gadget1", "gadget2"], help="output format (default: hdf5 for .hdf5)")
    conv.add_argument("--files", type=int, default=1, help="number of output files (default 1)")

    info = sub.add_parser("info", help="describe an IC or snapshot file",
                          description="Header, units, time, and a table per particle type.")
    info.add_argument("file")
    info.add_argument("--check", action="store_true", help="validate the file as a run would, without running")

    par = sub.add_parser("params", help="list, check or convert parameters",
                         description="gadgetpy params --list | params check FILE [--config C] | "
                                     "params convert FILE.param [-o OUT.yml] [--config C]")
    par.add_argument("action", nargs="?", choices=["check", "convert"])
    par.add_argument("file", nargs="?")
    par.add_argument("--list", action="store_true", help="every parameter: name, type, default, unit, module, doc")
    par.add_argument("--config", help="a GADGET-4 Config.sh to check or convert with the file")
    par.add_argument("-o", "--output", help="output YAML file for convert")

    fof = sub.add_parser("fof", help="friends-of-friends groups of a snapshot (GADGET-4 fof_tab file)",
                         description="Find FOF groups in a snapshot and write a GADGET-4 fof_tab_NNN.hdf5 catalogue.")
    if with_fof_options:  # the FOF module compiles numba kernels: import it only when it is used
        from gadgetpy.analysis import fof as fof_module

        fof_module.add_arguments(fof)

    demo = sub.add_parser("demo", help="make ICs for a small built-in scene and run it",
                          description="Run the built-in demo scene end to end (nothing to download).")
    demo.add_argument("--outdir", default="gadgetpy_demo", help="directory for ICs and output (default gadgetpy_demo)")
    demo.add_argument("--quiet", action="store_true")

    from gadgetpy import compile as compiler

    comp = sub.add_parser("compile", help="fill numba's cache ahead of a batch job",
                          description="Compile the numba kernels that runs of the parameter files use (each run "
                                      "in miniature: its ICs subsampled, a few steps, in a temporary folder), or "
                                      "with no file those of every module, so that the runs start at once.")
    compiler.add_arguments(comp)

    val = sub.add_parser("validate", help="run the validation scenes against their references; write a report",
                         description="Run the validation scenes at two or three resolutions each, compare them "
                                     "with their analytic or published references and write a report (markdown "
                                     "and PNG plots) into --out; exit status 1 when a check fails.")
    from gadgetpy.validate import add_arguments as validate_arguments

    validate_arguments(val)
    return parser


def main(argv=None):
    argv = sys.argv[1:] if argv is None else list(argv)
    warnings.showwarning = _warning_line
    if failure.multi_rank():  # any error, on any rank, stops every rank (parallel/failure.py)
        threads.one_thread_per_rank()  # unless NUMBA_NUM_THREADS says otherwise
        if argv[:1] not in (["run"], ["compile"]):  # ic, convert, info, fof, params, demo: one rank works
            return failure.run_on_every_rank(lambda: _on_rank_zero(argv))
        return failure.run_on_every_rank(lambda: _command(argv))
    try:
        return _command(argv)
    except BrokenPipeError:  # the reader went away (gadgetpy info FILE | head): no traceback
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())  # nothing left to flush at exit
        return 141  # 128 + SIGPIPE, as a tool killed by the signal
    except UserError as err:
        print(f"gadgetpy: error: {err}", file=sys.stderr)
        return 1
    except Interrupted as err:
        print(f"gadgetpy: {err}", file=sys.stderr)
        return err.exit_code
    except Exception as err:  # Ctrl-C inside a numba compile may arrive wrapped in another error
        if not _caused_by_interrupt(err):
            raise
        return _interrupted()
    except KeyboardInterrupt:
        return _interrupted()


def _caused_by_interrupt(err):
    while err is not None:
        if isinstance(err, KeyboardInterrupt):
            return True
        err = err.__cause__ or err.__context__
    return False


def _interrupted():
    print("gadgetpy: interrupted (no restart file written by this job)", file=sys.stderr)
    return 130


def _on_rank_zero(argv):
    """A command other than ``run`` under mpirun: rank 0 runs it (the others would write the same
    files), the others wait and return its exit status."""
    from gadgetpy.parallel.comm import world

    comm = world()
    status = _command(argv) if comm.is_root else 0
    return comm.bcast(status)


def _command(argv):
    parser = build_parser(with_fof_options=bool(argv) and argv[0] == "fof")
    from gadgetpy.ic import SCENES

    if len(argv) >= 2 and argv[0] == "ic" and argv[1] in SCENES:
        # a scene has its own options: its parser takes the rest of the line
        return cmd_ic(argv[1], argv[2:])
    args = parser.parse_args(argv)
    if args.command is None:
        parser.print_help()
        return 2
    return {"run": cmd_run, "convert": cmd_convert, "info": cmd_info, "params": cmd_params,
            "demo": cmd_demo, "fof": cmd_fof, "compile": cmd_compile, "validate": cmd_validate}[args.command](args)


if __name__ == "__main__":
    sys.exit(main())
