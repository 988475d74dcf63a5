"""Run the project's scenario files and golden cases through any SecureCaev-compatible FMU by FMPy.

    import secure_caev
    from secure_caev.runs import run_scenario, run_golden_case
    files = secure_caev.paths()                 # the FMU, scenario files and golden cases carried
    result = run_scenario(files.fmu, files.scenarios["case1-baseline"])
    result["time"], result["d"], result["min_margin"]          # a numpy structured array
    reference, replayed, options = run_golden_case(files.fmu, files.golden["case1_oracle"])

Scenario files (TOML or JSON) have the schema `caev simulate` reads: `name`, `stop_time`,
`output_interval`, one table per block of the FMU's parameters and `attack`. The blocks, their
nested tables and their keys are read from the FMU's model description (`secure_caev.model`):
a table's path plus its key is the FMU's dotted parameter name (`[cacc] h = 0.6` is `cacc.h`,
`[battery.anode] radius = 2e-6` is `battery.anode.radius`, `[noise.gap] sigma = 0.1` is
`noise.gap.sigma`), so every parameter the FMU declares can be set and no list of blocks is
kept here. `attack.<channel>` is a list of profiles (`step`, `ramp`, `sine`, `pulse`, each with
`onset` and an optional `end`; profiles on one channel add up) for each input
`attack.<channel>` of the FMU; a value outside an input's declared range is refused. Names of
the modes' codes (`mode = "oracle"`, `profile = "udds"`) are looked up in the enumeration types
of the FMU's `modelDescription.xml` (generated from its variable table), so the codes are
declared once, in the FMU.

The master is the one `caev simulate` and the FMI cross-check use: inputs sampled at the start
of every output interval and held over it, `fmi2DoStep(k*dt, dt)`, the time column k*dt exact.
"""

import difflib
import json
import shutil
import sys
import tempfile
import zipfile
from pathlib import Path

import numpy as np

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

from secure_caev.model import Vocabulary

MODEL = "SecureCaev"
# The run settings of a scenario file (`caev_core::scenario::Scenario`); every other top-level
# table is a block of the FMU's parameters.
SETTINGS = ("name", "stop_time", "output_interval", "attack")


class ScenarioError(ValueError):
    """A scenario the FMU cannot run; the message names the file and the field."""


class StepError(RuntimeError):
    """The FMU could not complete a step; `result` holds the samples up to that time."""

    def __init__(self, message, result):
        super().__init__(message)
        self.result = result


# -- attack profiles (the same definitions as the model core's scenario files) ----------------
def _profile_value(p, t):
    onset = float(p.get("onset", 0.0))
    end = p.get("end")
    end = float("inf") if end is None else float(end)
    if t < onset or t >= end:
        return 0.0
    s = t - onset
    kind = p["kind"]
    if kind == "step":
        return float(p["magnitude"])
    if kind == "ramp":
        v = float(p["slope"]) * s
        limit = p.get("limit")
        return v if limit is None else min(max(v, -abs(float(limit))), abs(float(limit)))
    if kind == "sine":
        phase, bias = float(p.get("phase", 0.0)), float(p.get("bias", 0.0))
        return bias + float(p["amplitude"]) * np.sin(2.0 * np.pi * float(p["frequency"]) * s + phase)
    if kind == "pulse":
        return float(p["amplitude"]) if s % float(p["period"]) < float(p["width"]) else 0.0
    raise AssertionError(kind)


PROFILE_FIELDS = {
    "step": ({"magnitude"}, {"onset", "end"}),
    "ramp": ({"slope"}, {"onset", "end", "limit"}),
    "sine": ({"amplitude", "frequency"}, {"phase", "bias", "onset", "end"}),
    "pulse": ({"amplitude", "period", "width"}, {"onset", "end"}),
}


def _check_profiles(profiles, where):
    if not isinstance(profiles, list):
        raise ScenarioError(f"{where}: expected a list of profiles ([[{where.split(': ')[-1]}]] tables)")
    for k, p in enumerate(profiles):
        name = f"{where}[{k}]"
        kind = p.get("kind") if isinstance(p, dict) else None
        if kind not in PROFILE_FIELDS:
            raise ScenarioError(f"{name}: kind {kind!r} is not one of {', '.join(PROFILE_FIELDS)}")
        required, optional = PROFILE_FIELDS[kind]
        missing = required - set(p)
        unknown = set(p) - required - optional - {"kind"}
        if missing or unknown:
            raise ScenarioError(f"{name} ({kind}): missing {sorted(missing)}, unknown {sorted(unknown)}")


def attack_value(profiles, t):
    """Sum of the channel's profiles at time t."""
    return float(sum(_profile_value(p, t) for p in profiles))


# -- the FMU's mode codes --------------------------------------------------------------------
# The tool name of the FMI 2.0 vendor annotation that names the Integer modes' enumeration types.
_TOOL = "SecureCaev"


def _local(tag):
    return tag.rsplit("}", 1)[-1]


def integer_codes(fmu):
    """{parameter: [name of code 0, name of code 1, ...]} for every mode of the FMU, read from the
    enumeration types of its modelDescription.xml. FMI 3.0 declares `<EnumerationType>`s and
    `<Enumeration declaredType=...>` variables; FMI 2.0 declares `<SimpleType><Enumeration>`s and
    the modes as Integer variables whose types `<VendorAnnotations><Tool name="SecureCaev">
    <EnumerationVariables><Variable name=... declaredType=.../>` names (an FMI 2.0
    `<Enumeration>` variable is read too)."""
    import xml.etree.ElementTree as ET

    with zipfile.ZipFile(fmu) as z:
        root = ET.fromstring(z.read("modelDescription.xml"))
    types = {}
    for t in root.iter():
        tag = _local(t.tag)
        if tag == "EnumerationType":
            items = t.findall("Item")
        elif tag == "SimpleType" and t.find("Enumeration") is not None:
            items = t.find("Enumeration").findall("Item")
        else:
            continue
        types[t.get("name")] = [i.get("name") for i in sorted(items, key=lambda i: int(i.get("value")))]
    declared = {v.get("name"): v.get("declaredType")
                for v in root.findall(f"VendorAnnotations/Tool[@name='{_TOOL}']/EnumerationVariables/Variable")}
    variables = root.find("ModelVariables")
    for v in variables if variables is not None else []:
        if _local(v.tag) == "Enumeration":  # FMI 3.0
            declared[v.get("name")] = v.get("declaredType")
        elif _local(v.tag) == "ScalarVariable" and v.find("Enumeration") is not None:  # FMI 2.0
            declared[v.get("name")] = v.find("Enumeration").get("declaredType")
    return {name: types[t] for name, t in declared.items() if t in types}


# -- scenario files -------------------------------------------------------------------------
def load_scenario(path):
    """A scenario file (TOML, or JSON when it ends in .json) as a dict; errors name the file."""
    path = Path(path)
    text = path.read_text()
    try:
        data = json.loads(text) if path.suffix == ".json" else tomllib.loads(text)
    except (ValueError, tomllib.TOMLDecodeError) as err:
        raise ScenarioError(f"{path}: {err}") from None
    return data


def _parameters(table, prefix, vocab, where):
    """(dotted parameter name, value) of every entry of a scenario block, nested tables included
    (`[battery.anode] radius = ...` is `battery.anode.radius`)."""
    if not isinstance(table, dict):
        raise ScenarioError(f"{where}: `{prefix}` must be a table (keys: {', '.join(vocab.parameters_under(prefix))})")
    for key, value in table.items():
        name = f"{prefix}.{key}"
        if vocab.is_prefix(name):
            yield from _parameters(value, name, vocab, where)
        elif name in vocab.parameters and not isinstance(value, dict):
            yield name, value
        else:
            raise ScenarioError(f"{where}: `{name}` is not a parameter of the FMU "
                                f"(under `{prefix}`: {', '.join(vocab.parameters_under(prefix))})")


def _start_value(var, value, codes, where):
    """A scenario value as the FMU's start value: a code's name to its code, a boolean switch
    to 0/1, the FMI type's Python type, within the declared range."""
    name = var.name
    if isinstance(value, str):
        labels = codes.get(name, [])
        if value not in labels:
            allowed = ", ".join(labels) if labels else "a number"
            raise ScenarioError(f"{where}: `{name}` = {value!r} is not allowed (allowed: {allowed})")
        value = labels.index(value)
    if not isinstance(value, (bool, int, float)):
        raise ScenarioError(f"{where}: `{name}` = {value!r} must be a number")
    if var.is_integer:
        if float(value) != int(value):
            raise ScenarioError(f"{where}: `{name}` = {value} must be an integer")
        value = bool(value) if var.type == "Boolean" else int(value)
    else:
        value = float(value)
    if not var.in_range(float(value)):
        raise ScenarioError(f"{where}: `{name}` = {value} is outside its range {var.range_text()}")
    return value


def _check_leader(start_values, codes, where):
    leaders = codes.get("leader.profile", [])
    leader = start_values.get("leader.profile")
    if leader is not None and leader < len(leaders) and leaders[leader] == "external":
        raise ScenarioError(f"{where}: the external leader needs a master that drives leader.w_c and leader.a_c")


def checked_start_values(values, vocab, codes, where="start_values", reserved=None):
    """{dotted parameter name: value} checked as a scenario file's values are: each a parameter
    the FMU declares (`reserved` maps the names a caller sets itself to why), a code's name
    resolved, the FMI type's Python type, within the declared range. Returns the typed dict."""
    reserved = reserved or {}
    taken = [n for n in values if n in reserved]
    if taken:
        raise ScenarioError(f"{where}: `{taken[0]}` cannot be set here: {reserved[taken[0]]}")
    unknown = [n for n in values if n not in vocab.parameters]
    if unknown:
        allowed = [n for n in vocab.parameters if n not in reserved]
        close = difflib.get_close_matches(unknown[0], allowed, n=1)
        hint = f"did you mean `{close[0]}`? " if close else ""
        raise ScenarioError(f"{where}: {', '.join(f'`{n}`' for n in unknown)} is not a parameter of the FMU "
                            f"({hint}allowed: {', '.join(allowed)})")
    out = {name: _start_value(vocab.parameters[name], value, codes, where) for name, value in values.items()}
    _check_leader(out, codes, where)
    return out


def scenario_settings(scenario, model_description, codes, where="scenario"):
    """(start_values, stop_time, output_interval, attack) for the FMU, every field checked;
    `attack` maps each attack channel the FMU declares to its (possibly empty) profile list."""
    vocab = model_description if isinstance(model_description, Vocabulary) else Vocabulary(model_description)
    allowed = SETTINGS + vocab.blocks
    unknown = [k for k in scenario if k not in allowed]
    if unknown:
        raise ScenarioError(f"{where}: unknown field(s) {sorted(unknown)} (allowed: {', '.join(allowed)})")
    start_values = {}
    for block in vocab.blocks:
        for name, value in _parameters(scenario.get(block, {}), block, vocab, where):
            start_values[name] = _start_value(vocab.parameters[name], value, codes, where)
    _check_leader(start_values, codes, where)
    stop_time = float(scenario.get("stop_time", 600.0))
    dt = float(scenario.get("output_interval", 0.01))
    if not (stop_time > 0 and 0 < dt <= stop_time):
        raise ScenarioError(f"{where}: need stop_time > 0 and output_interval in (0, stop_time], "
                            f"got {stop_time} and {dt}")
    attack = scenario.get("attack", {})
    if not isinstance(attack, dict):
        raise ScenarioError(f"{where}: `attack` must be a table of channels ({', '.join(vocab.attack_channels)})")
    unknown = [ch for ch in attack if ch not in vocab.attack_channels]
    if unknown:
        raise ScenarioError(f"{where}: attack: unknown channel(s) {sorted(unknown)} "
                            f"(allowed: {', '.join(vocab.attack_channels)})")
    attack = {ch: attack.get(ch, []) for ch in vocab.attack_channels}
    for ch, profiles in attack.items():
        _check_profiles(profiles, f"{where}: attack.{ch}")
    return start_values, stop_time, dt, attack


def _set_start(fmu, var, value):
    if var.type in ("Integer", "Enumeration"):
        fmu.setInteger([var.value_reference], [int(value)])
    elif var.type == "Boolean":
        fmu.setBoolean([var.value_reference], [bool(value)])
    else:
        fmu.setReal([var.value_reference], [float(value)])


def _input_samples(attack, vocab, dt, n, where):
    """{channel: its value at t = k*dt, k = 0 .. n-1} for every channel the scenario drives (the
    others keep the FMU's start value), each checked against the input's declared range."""
    out = {}
    for ch, profiles in attack.items():
        if not profiles:
            continue
        var = vocab.attack_input(ch)
        values = [attack_value(profiles, k * dt) for k in range(n)]
        bad = next((k for k, x in enumerate(values) if not var.in_range(x)), None)
        if bad is not None:
            raise ScenarioError(f"{where}: `{var.name}` = {values[bad]:g} at t = {bad * dt:g} s is outside "
                                f"the FMU's declared range {var.range_text()}")
        out[ch] = values
    return out


def run_scenario(fmu, scenario, outputs=None):
    """Simulate a scenario (a file path or a dict) through `fmu`; returns a numpy record array
    with `time` and every Real output (or the `outputs` named), at t = 0 and after every output
    interval. A step the FMU cannot complete raises StepError carrying the samples so far."""
    from fmpy import extract, read_model_description
    from fmpy.fmi1 import FMICallException
    from fmpy.fmi2 import FMU2Slave

    fmu = str(fmu)
    where = "scenario"
    if not isinstance(scenario, dict):
        where = str(scenario)
        scenario = load_scenario(scenario)
    md = read_model_description(fmu)
    vocab = Vocabulary(md)
    start_values, stop_time, dt, attack = scenario_settings(scenario, vocab, integer_codes(fmu), where)
    variables = vocab.variables
    if outputs is None:
        outputs = [v.name for v in md.modelVariables if v.causality == "output" and v.type == "Real"]
    missing = [n for n in outputs if n not in variables]
    if missing:
        raise ScenarioError(f"{fmu}: the FMU has no variable(s) {missing}")
    vr_out = [variables[n].value_reference for n in outputs]
    n = int(np.ceil(stop_time / dt - 1e-9))
    inputs = _input_samples(attack, vocab, dt, n, where)
    vr_in = [vocab.attack_input(ch).value_reference for ch in inputs]
    samples = np.array(list(inputs.values())).T.tolist() if inputs else [[]] * n
    rows = np.zeros((n + 1, len(outputs) + 1))
    unzipdir = extract(fmu, tempfile.mkdtemp(prefix="secure_caev_"))
    slave = FMU2Slave(guid=md.guid, unzipDirectory=unzipdir,
                      modelIdentifier=md.coSimulation.modelIdentifier, instanceName="scenario")
    error = None
    done = 0
    try:
        slave.instantiate()
        slave.setupExperiment(startTime=0.0, stopTime=stop_time)
        for name, value in start_values.items():
            _set_start(slave, variables[name], value)
        slave.enterInitializationMode()
        slave.setReal(vr_in, samples[0])
        slave.exitInitializationMode()
        rows[0, 1:] = slave.getReal(vr_out)
        done = 1
        for k in range(n):
            t = k * dt
            h = min((k + 1) * dt, stop_time) - t
            slave.setReal(vr_in, samples[k])
            try:
                slave.doStep(currentCommunicationPoint=t, communicationStepSize=h)
            except FMICallException as err:
                error = f"{where}: the FMU could not complete the step from t = {t} s: {err}"
                break
            rows[k + 1, 0] = min((k + 1) * dt, stop_time)
            rows[k + 1, 1:] = slave.getReal(vr_out)
            done = k + 2
        slave.terminate()
    finally:
        slave.freeInstance()
        shutil.rmtree(unzipdir, ignore_errors=True)
    dtype = [("time", np.float64)] + [(name, np.float64) for name in outputs]
    result = np.rec.fromarrays(rows[:done].T, dtype=dtype)
    if error:
        raise StepError(error, result)
    return result


# -- golden cases (FMI cross-check layout) --------------------------------------------------
def read_opt(path):
    """`Key, value` lines of a cross-check _ref.opt file -> {key: float}."""
    opt = {}
    for line in Path(path).read_text().splitlines():
        if line.strip():
            key, value = line.split(",", 1)
            opt[key.strip()] = float(value)
    return opt


def typed_start_values(model_description, start_values):
    """JSON numbers -> the Python type FMPy's setter needs (2.0 -> 2 for an Integer)."""
    types = {v.name: v.type for v in model_description.modelVariables}
    out = {}
    for name, value in start_values.items():
        if name not in types:
            raise ScenarioError(f"start value for unknown variable {name!r}")
        if types[name] in ("Integer", "Enumeration"):
            if not float(value).is_integer():
                raise ScenarioError(f"{name} = {value} is not an integer")
            value = int(value)
        elif types[name] == "Boolean":
            value = bool(value)
        out[name] = value
    return out


def golden_cases(root):
    """The case folders under `root` (those holding SecureCaev_ref.csv), sorted."""
    root = Path(root)
    return sorted(p for p in root.iterdir() if (p / f"{MODEL}_ref.csv").is_file()) if root.is_dir() else []


def run_golden_case(fmu, folder):
    """Replay one golden case through `fmu` with FMPy exactly as the Rust master recorded it:
    inputs from SecureCaev_in.csv interpolated linearly and set before every
    fmi2DoStep(t_k, h), t_k = k*h, h = StepSize, start values from start_values.json.
    Returns (reference, result subsampled at the reference times, opt)."""
    from fmpy import read_model_description, simulate_fmu
    from fmpy.util import read_csv

    folder = Path(folder)
    opt = read_opt(folder / f"{MODEL}_ref.opt")
    ref = read_csv(folder / f"{MODEL}_ref.csv")
    in_csv = folder / f"{MODEL}_in.csv"
    inputs = read_csv(in_csv) if in_csv.is_file() else None
    sv_file = folder / "start_values.json"
    start_values = json.loads(sv_file.read_text()) if sv_file.is_file() else {}
    h = opt["StepSize"]
    if not h > 0:
        raise ScenarioError(f"{folder}: a fixed communication step (StepSize > 0) is needed")
    interval = opt.get("OutputIntervalLength", h)
    every = round(interval / h)
    if abs(every * h - interval) > 1e-12:
        raise ScenarioError(f"{folder}: OutputIntervalLength {interval} is not a multiple of StepSize {h}")
    md = read_model_description(str(fmu))
    res = simulate_fmu(
        str(fmu), fmi_type="CoSimulation",
        start_time=opt["StartTime"], stop_time=opt["StopTime"], output_interval=h,
        input=inputs, start_values=typed_start_values(md, start_values),
        output=list(ref.dtype.names[1:]),
    )
    return ref, res[::every], opt

