"""Reading parameter files: gadgetpy YAML, GADGET-2/4 text parameterfiles and Config.sh.

    load(path, config=None) -> ParameterSet

A YAML file is a flat mapping of GADGET-4 names to values; Config.sh options may stand in the
same file. A GADGET text file has one ``Name value`` per line (``%`` and ``#`` start comments);
a Config.sh has one ``NAME`` or ``NAME=value`` per line (``#`` comments). Every key is checked
against the declarations (``gadgetpy.params.schema``):

- a declared key: its value is converted to the declared type and range-checked;
- a key GADGET-4 or GADGET-2 knows but gadgetpy does not implement: accepted, with a warning
  that says it is ignored;
- any other key: an error that names it and suggests the nearest known key.
"""
import difflib
import math
import os
import warnings

import yaml

from gadgetpy.errors import ParameterError
from gadgetpy.params.schema import registry


class IgnoredParameterWarning(UserWarning):
    """A parameter GADGET knows and gadgetpy does not implement."""


def _gadget_known():
    try:
        from gadgetpy.params import gadget_known as g
    except ImportError:  # pragma: no cover - the catalogue is part of the package
        return {}
    known = {}
    for table in ("GADGET2_PARAMETERS", "GADGET4_PARAMETERS", "GADGET2_CONFIG", "GADGET4_CONFIG"):
        known.update(getattr(g, table, {}))
    return known


def _is_indexed_gadget_key(name):
    """SofteningComovingClass12 and the like: GADGET-4 numbers these up to compile-time limits."""
    from gadgetpy.params import gadget_known as g

    for prefix in getattr(g, "GADGET4_INDEXED_PREFIXES", {}):
        if name.startswith(prefix) and name[len(prefix):].isdigit():
            return True
    return False


class ParameterSet:
    """Validated parameter values, defaults filled in on access.

    ``params[name]`` returns the value and marks the parameter as used; the run writes the used
    values to OutputDir/used_parameters.yml and into every snapshot.
    """

    def __init__(self, given, source="<dict>", ignored=None):
        self.source = source
        self._given = dict(given)  # declared keys the file set, converted
        self.ignored = dict(ignored or {})  # keys GADGET knows that gadgetpy does not implement
        self._used = {}
        declared = registry()
        from gadgetpy.params import presets

        self.preset_keys = presets.apply(self._given)  # AccuracyPreset: the keys it set (the file's win)
        self._given.update(self.preset_keys)
        missing = [name for name, p in declared.items() if p.required and name not in self._given]
        if missing:
            raise ParameterError(f"{source}: required parameter {missing[0]} is missing"
                                 + (f" (also {', '.join(missing[1:])})" if len(missing) > 1 else ""))

    @classmethod
    def from_dict(cls, values, source="<dict>"):
        given, ignored = _check_keys(values, source)
        return cls(given, source, ignored)

    def __getitem__(self, name):
        declared = registry()
        if name not in declared:
            raise KeyError(f"parameter {name} is not declared (gadgetpy/params/declared/)")
        value = self._given.get(name, declared[name].default)
        if value is not None:  # "not set" (a default of None) is nothing to record
            self._used[name] = value
        return value

    def resolve(self, name, value):
        """Record the value a module derived for a parameter whose default depends on others
        (DesNumNgb: the kernel's), so that used_parameters.yml and snapshots hold it."""
        if value is None:
            raise ValueError(f"parameter {name}: a resolved value cannot be None")
        self._used[name] = value

    def __contains__(self, name):
        return name in self._given

    def get_silent(self, name):
        """The value without marking it as used (for reports)."""
        return self._given.get(name, registry()[name].default)

    def given(self):
        return dict(self._given)

    def used(self):
        """{name: value} of every parameter read so far, defaults filled in."""
        return dict(sorted(self._used.items()))

    def unused(self):
        """Keys the file set that no active module read, and the ignored GADGET keys."""
        out = {k: v for k, v in self._given.items() if k not in self._used and k not in self.preset_keys}
        out.update(self.ignored)
        return dict(sorted(out.items()))

    def with_overrides(self, **values):
        given = {k: v for k, v in self._given.items() if k not in self.preset_keys}  # the preset again
        checked, _ = _check_keys(values, "<override>")
        given.update(checked)
        return ParameterSet(given, self.source, self.ignored)


# ----------------------------------------------------------------------------------- values
def _convert(name, value, param, source):
    def bad(why):
        return ParameterError(f"{source}: parameter {name} = {value!r}: {why}")

    if param.type is bool:
        if isinstance(value, bool):
            out = value
        elif isinstance(value, int) and value in (0, 1):
            out = bool(value)
        elif isinstance(value, str) and value.strip().lower() in ("1", "0", "true", "false", "yes", "no", "on",
                                                                  "off", ""):
            out = value.strip().lower() in ("1", "true", "yes", "on", "")
        else:
            raise bad("expected true/false (or 1/0)")
    elif param.type is int:
        if isinstance(value, bool):
            raise bad("expected an integer")
        if isinstance(value, int):
            out = value
        elif isinstance(value, float) and value.is_integer():
            out = int(value)
        elif isinstance(value, str):
            try:
                f = float(value)
            except ValueError:
                raise bad("expected an integer") from None
            if not f.is_integer():
                raise bad("expected an integer")
            out = int(f)
        else:
            raise bad("expected an integer")
    elif param.type is float:
        if isinstance(value, bool):
            raise bad("expected a number")
        if isinstance(value, (int, float)):
            out = float(value)
        elif isinstance(value, str):
            try:
                out = float(value)
            except ValueError:
                raise bad("expected a number") from None
        else:
            raise bad("expected a number")
        if not math.isfinite(out):
            raise bad("must be finite")
    else:  # str
        if isinstance(value, (dict, list)):
            raise bad("expected a string")
        out = "" if value is None else str(value)
    if param.choices is not None and out not in param.choices:
        raise bad(f"allowed values are {', '.join(map(str, param.choices))}")
    if param.minimum is not None and out < param.minimum:
        raise bad(f"must be >= {param.minimum}")
    if param.maximum is not None and out > param.maximum:
        raise bad(f"must be <= {param.maximum}")
    return out


def suggest(name, candidates):
    """The nearest known name, for 'did you mean' messages (case-insensitive)."""
    lower = {c.lower(): c for c in candidates}
    match = difflib.get_close_matches(name.lower(), list(lower), n=1, cutoff=0.6)
    return lower[match[0]] if match else None


def _is_on(value):
    """A Config option given as set: a bare NAME, true, or a value other than 0/false/empty."""
    if isinstance(value, str):
        return value.strip().lower() not in ("", "0", "false", "no", "off")
    return bool(value)


def implemented_switches():
    """The Config options gadgetpy implements: every declared option of kind "config" (a module
    that declares its switch makes it accepted)."""
    return sorted(name for name, p in registry().items() if p.kind == "config")


def _refuse_unimplemented_switch(name, source):
    from gadgetpy.params import gadget_known as g

    meaning = {**g.GADGET2_CONFIG, **g.GADGET4_CONFIG}[name][1]
    return ParameterError(f"{source}: option {name} ({meaning}) is not implemented in gadgetpy and would change "
                          f"the result; the options gadgetpy implements are: {', '.join(implemented_switches())}")


def _check_keys(values, source):
    from gadgetpy.params import gadget_known as g

    declared = registry()
    known = _gadget_known()
    given, ignored = {}, {}
    for name, value in values.items():
        name = str(name)
        if name in declared:
            given[name] = _convert(name, value, declared[name], source)
        elif name in known or _is_indexed_gadget_key(name):
            switch = name in g.GADGET2_CONFIG or name in g.GADGET4_CONFIG
            if switch and _is_on(value) and name not in g.CHANGES_NOTHING:
                raise _refuse_unimplemented_switch(name, source)
            ignored[name] = value
            warnings.warn(f"{source}: parameter {name} is a GADGET parameter that gadgetpy does not "
                          f"implement; it is ignored", IgnoredParameterWarning, stacklevel=3)
        else:
            near = suggest(name, list(declared) + list(known))
            hint = f"; did you mean {near}?" if near else ""
            raise ParameterError(f"{source}: unknown parameter {name}{hint}")
    return given, ignored


# ----------------------------------------------------------------------------------- files
def _read_text(path):
    try:
        with open(path, encoding="utf-8") as f:
            return f.read()
    except FileNotFoundError:
        raise ParameterError(f"{path}: parameter file not found") from None
    except (OSError, UnicodeDecodeError) as err:
        raise ParameterError(f"{path}: cannot read parameter file ({err})") from None


class _DuplicateKey(Exception):
    def __init__(self, key, first_line, mark):
        super().__init__(key)
        self.key, self.first_line, self.mark = key, first_line, mark


class _UniqueKeyLoader(yaml.SafeLoader):
    """YAML's safe loader, refusing a key set twice (as the GADGET text format does)."""

    def construct_mapping(self, node, deep=False):
        seen = {}
        for key_node, _ in node.value:
            key = self.construct_object(key_node, deep=deep)
            if key in seen:
                raise _DuplicateKey(key, seen[key] + 1, key_node.start_mark)
            seen[key] = key_node.start_mark.line
        return super().construct_mapping(node, deep=deep)


def _looks_like_gadget_text(text):
    """The first line that is not a comment reads 'Name value' (GADGET's format), not 'Name: value'."""
    for line in text.splitlines():
        line = line.split("%", 1)[0].split("#", 1)[0].strip()
        if line:
            parts = line.split(None, 1)
            return len(parts) == 2 and parts[0].isidentifier()
    return False


def parse_yaml(path):
    text = _read_text(path)
    hint = ""
    if _looks_like_gadget_text(text):
        hint = ("; it reads as a GADGET text parameterfile ('Name value' lines): give it another ending than "
                ".yml/.yaml (e.g. .param); 'gadgetpy params convert FILE.param' turns it into YAML")
    try:
        data = yaml.load(text, Loader=_UniqueKeyLoader)
    except _DuplicateKey as dup:
        raise ParameterError(f"{path}:{dup.mark.line + 1}: parameter {dup.key} is set twice (first on line "
                             f"{dup.first_line})") from None
    except yaml.MarkedYAMLError as err:
        mark = err.problem_mark or err.context_mark
        where = f"{path}:{mark.line + 1}:{mark.column + 1}" if mark is not None else str(path)
        raise ParameterError(f"{where}: not valid YAML: {err.problem or err.context}{hint}") from None
    except yaml.YAMLError as err:
        raise ParameterError(f"{path}: not valid YAML ({str(err).splitlines()[0]}){hint}") from None
    if data is None:
        return {}
    if not isinstance(data, dict):
        raise ParameterError(f"{path}: a parameter file must be a mapping of names to values{hint}")
    for key, value in data.items():
        if isinstance(value, (dict, list)):
            raise ParameterError(f"{path}: parameter {key}: expected a single value, got a "
                                 f"{type(value).__name__}")
    return data


def parse_gadget_text(path):
    """A GADGET-2/4 parameterfile: 'Name value' per line, '%' or '#' comments."""
    values = {}
    for number, line in enumerate(_read_text(path).splitlines(), 1):
        line = line.split("%", 1)[0].split("#", 1)[0].strip()
        if not line:
            continue
        parts = line.split(None, 1)
        if len(parts) == 1:
            # A bare word is a Config option written in the parameter file (gadgetpy allows that).
            values[parts[0]] = True
            continue
        name, value = parts
        if name in values:
            raise ParameterError(f"{path}:{number}: parameter {name} is set twice")
        values[name] = value.strip()
    return values


def parse_config_sh(path):
    """A GADGET-4 Config.sh ('NAME' or 'NAME=value' per line, '#' comments), or GADGET-2's
    Makefile option lines ('OPT += -DNAME' or '-DNAME=value')."""
    values = {}
    for number, line in enumerate(_read_text(path).splitlines(), 1):
        line = line.split("#", 1)[0].strip()
        if not line:
            continue
        if line.startswith("OPT"):
            head, _, line = line.partition("-D")
            if head.replace(" ", "") not in ("OPT+=", "OPT="):
                raise ParameterError(f"{path}:{number}: expected OPT += -DNAME, got {head + '-D' + line!r}")
        if "=" in line:
            name, value = line.split("=", 1)
            values[name.strip()] = value.strip()
        else:
            if " " in line:
                raise ParameterError(f"{path}:{number}: expected NAME or NAME=value, got {line!r}")
            values[line] = True
    return values


def is_yaml_file(path):
    return os.path.splitext(path)[1].lower() in (".yml", ".yaml")


def parse_file(path):
    if is_yaml_file(path):
        return parse_yaml(path)
    return parse_gadget_text(path)


def read_values(path, config=None):
    """The raw {name: value} of a parameter file and of its Config.sh, GADGET-2 names translated
    (``gadgetpy.params.gadget2``)."""
    from gadgetpy.params import gadget2

    values = parse_file(path)
    config_values = parse_config_sh(config) if config is not None else {}
    return gadget2.translate(values, config_values, path)


def load(path, config=None, overrides=None):
    """Read a parameter file (YAML or GADGET text) and optionally a Config.sh."""
    values, config_values = read_values(path, config)
    given, ignored = _check_keys(values, path)
    if config_values:
        cgiven, cignored = _check_keys(config_values, config)
        for name in cgiven:
            if name in given and given[name] != cgiven[name]:
                raise ParameterError(f"{config}: option {name} = {cgiven[name]!r} disagrees with "
                                     f"{path} ({given[name]!r})")
        given.update(cgiven)
        ignored.update(cignored)
    if overrides:
        ogiven, _ = _check_keys(overrides, "<command line>")
        given.update(ogiven)
    return ParameterSet(given, path, ignored)


def to_yaml_text(values, header=""):
    """YAML text of a {name: value} mapping, one key per line, in the given order."""
    lines = [f"# {line}" for line in header.splitlines()] if header else []
    for name, value in values.items():
        lines.append(yaml.safe_dump({name: value}, default_flow_style=False, sort_keys=False).strip())
    return "\n".join(lines) + "\n"
