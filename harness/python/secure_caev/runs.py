"""Run the project's scenario files and golden cases through any SecureCaev-compatible FMU by FMPy.

    from secure_caev.runs import run_scenario, run_golden_case
    result = run_scenario("dist/SecureCaev.fmu", "harness/scenarios/case1-baseline.toml")
    result["time"], result["d"], result["min_margin"]          # a numpy structured array

Scenario files (TOML or JSON) have the schema `caev simulate` reads: `name`, `stop_time`,
`output_interval`, one table per block (`cacc`, `vehicle`, `battery`, `bms`, `leader`,
`residual`, `defender`, `solver`) whose keys are the FMU's dotted parameter names
(`[cacc] h = 0.6` is `cacc.h`), and `attack.delta_a` / `attack.delta_i`, lists of profiles
(`step`, `ramp`, `sine`, `pulse`, each with `onset` and an optional `end`; profiles on one
channel add up). Names of the modes' codes (`mode = "oracle"`, `profile = "udds"`) are looked up
in the enumeration types of the FMU's `modelDescription.xml` (generated from its variable table),
so the codes are declared once, in the FMU.

The master is the one `caev simulate` and the FMI cross-check use: inputs sampled at the start
of every output interval and held over it, `fmi2DoStep(k*dt, dt)`, the time column k*dt exact.
"""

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

MODEL = "SecureCaev"
BLOCKS = ("cacc", "vehicle", "battery", "bms", "leader", "residual", "defender", "solver")
TOP_LEVEL = {"name", "stop_time", "output_interval", "attack"} | set(BLOCKS)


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


def scenario_settings(scenario, model_description, codes, where="scenario"):
    """(start_values, stop_time, output_interval, attack) for the FMU, every field checked."""
    unknown = set(scenario) - TOP_LEVEL
    if unknown:
        raise ScenarioError(f"{where}: unknown field(s) {sorted(unknown)} (allowed: {sorted(TOP_LEVEL)})")
    variables = {v.name: v for v in model_description.modelVariables}
    start_values = {}
    for block in BLOCKS:
        table = scenario.get(block, {})
        if not isinstance(table, dict):
            raise ScenarioError(f"{where}: `{block}` must be a table")
        for key, value in table.items():
            name = f"{block}.{key}"
            var = variables.get(name)
            if var is None or var.causality != "parameter":
                raise ScenarioError(f"{where}: `{name}` is not a parameter of the FMU")
            if isinstance(value, str):
                labels = codes.get(name, [])
                if value not in labels:
                    allowed = ", ".join(labels) if labels else "a number"
                    raise ScenarioError(f"{where}: `{name}` = {value!r} is not allowed (allowed: {allowed})")
                value = labels.index(value)
            if var.type in ("Integer", "Enumeration"):
                if float(value) != int(value):
                    raise ScenarioError(f"{where}: `{name}` = {value} must be an integer")
                value = int(value)
            elif var.type == "Boolean":
                value = bool(value)
            else:
                value = float(value)
            start_values[name] = value
    if "leader.profile" in start_values and codes.get("leader.profile", [None] * 5)[start_values["leader.profile"]] == "external":
        raise ScenarioError(f"{where}: the external leader needs a master that drives leader.w_c and leader.a_c")
    stop_time = float(scenario.get("stop_time", 600.0))
    dt = float(scenario.get("output_interval", 0.01))
    if not (stop_time > 0 and 0 < dt <= stop_time):
        raise ScenarioError(f"{where}: need stop_time > 0 and output_interval in (0, stop_time], "
                            f"got {stop_time} and {dt}")
    attack = scenario.get("attack", {})
    unknown = set(attack) - {"delta_a", "delta_i"}
    if unknown:
        raise ScenarioError(f"{where}: attack: unknown channel(s) {sorted(unknown)} (allowed: delta_a, delta_i)")
    attack = {ch: attack.get(ch, []) for ch in ("delta_a", "delta_i")}
    for ch, profiles in attack.items():
        _check_profiles(profiles, f"{where}: attack.{ch}")
    return start_values, stop_time, dt, attack


def _set_start(fmu, var, value):
    if var.type in ("Integer", "Enumeration"):
        fmu.setInteger([var.valueReference], [int(value)])
    elif var.type == "Boolean":
        fmu.setBoolean([var.valueReference], [bool(value)])
    else:
        fmu.setReal([var.valueReference], [float(value)])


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
    start_values, stop_time, dt, attack = scenario_settings(scenario, md, integer_codes(fmu), where)
    variables = {v.name: v for v in md.modelVariables}
    if outputs is None:
        outputs = [v.name for v in md.modelVariables if v.causality == "output" and v.type == "Real"]
    missing = [n for n in outputs + ["attack.delta_a", "attack.delta_i"] if n not in variables]
    if missing:
        raise ScenarioError(f"{fmu}: the FMU has no variable(s) {missing}")
    vr_out = [variables[n].valueReference for n in outputs]
    vr_in = [variables["attack.delta_a"].valueReference, variables["attack.delta_i"].valueReference]
    n = int(np.ceil(stop_time / dt - 1e-9))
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
        slave.setReal(vr_in, [attack_value(attack["delta_a"], 0.0), attack_value(attack["delta_i"], 0.0)])
        slave.exitInitializationMode()
        rows[0, 1:] = slave.getReal(vr_out)
        done = 1
        for k in range(n):
            t = k * dt
            h = min((k + 1) * dt, stop_time) - t
            slave.setReal(vr_in, [attack_value(attack["delta_a"], t), attack_value(attack["delta_i"], t)])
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

