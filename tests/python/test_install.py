"""The package as a user gets it: the README's install line into a fresh venv and the README's
"From Python" example run from an empty directory; what the wheel carries
(`secure_caev.paths()`, equal to the checkout's files); the build's refusals; the package's
docstrings name only what exists.

The fresh venv reuses pip's cache and the session's FMU (CAEV_FMU), so the build packs nothing.
"""

import importlib
import importlib.util
import os
import re
import shlex
import subprocess
import sys
import zipfile

import pytest

import secure_caev
from conftest import ROOT

README = ROOT / "README.md"
RESULTS = ROOT / "docs" / "results" / "report.md"


def readme_install_args():
    """The README's `pip install ...` command for the package, as arguments."""
    line = re.search(r"`(pip install \S*harness/python\S*)`", README.read_text(encoding="utf-8"))
    assert line, "README.md names no `pip install ...harness/python...` line"
    return shlex.split(line.group(1))


def readme_example():
    section = README.read_text(encoding="utf-8").split("## From Python", 1)[1]
    return re.search(r"```python\n(.*?)```", section, re.S).group(1)


def documented_baseline_margin():
    """Case 1, attack + baseline, min(d - d_r) in the committed report."""
    for line in RESULTS.read_text(encoding="utf-8").splitlines():
        if line.startswith("| attack + baseline |"):
            return float(line.split("|")[2])
    raise AssertionError(f"{RESULTS} has no 'attack + baseline' row")


def test_readme_example_runs_from_an_empty_directory_in_a_fresh_venv(fmu_path, tmp_path):
    args = readme_install_args()
    assert args[:2] == ["pip", "install"] and args[-1].endswith("[gym]"), args
    venv = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True)
    python = venv / "bin" / "python"
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV")}
    install = subprocess.run([str(python), "-m", *args, "-q", "--disable-pip-version-check"], cwd=ROOT,
                             env={**env, "CAEV_FMU": fmu_path}, capture_output=True, text=True)
    assert install.returncode == 0, install.stdout + install.stderr

    empty = tmp_path / "empty"
    empty.mkdir()
    check = "\nimport secure_caev as _s\nprint('PATHS', _s.paths().origin, _s.paths().fmu)\n"
    run = subprocess.run([str(python), "-c", readme_example() + check], cwd=empty, env=env,
                         capture_output=True, text=True, timeout=600)
    assert run.returncode == 0, run.stdout + run.stderr
    assert run.stderr == "", run.stderr
    lines = run.stdout.splitlines()
    # Case 1 with the baseline defender: the report's min(d - d_r), printed to 2 decimals.
    margin = float(re.fullmatch(r"Case 1, baseline: min\(d - d_r\) = (-?\d+\.\d+) m, min d = \d+\.\d+ m",
                                lines[0]).group(1))
    assert margin == pytest.approx(documented_baseline_margin(), abs=0.006), lines[0]
    origin, fmu = re.fullmatch(r"PATHS (\w+) (\S+)", lines[-1]).groups()
    assert origin == "package" and fmu.startswith(str(venv)), lines[-1]
    assert len(lines) == 2, "the example prints two lines (no FMU log on stdout)"
    assert list(empty.iterdir()) == [], "the example wrote into the working directory"
    wheel = next((venv / "lib").glob("python3*/site-packages/secure_caev-*.dist-info/WHEEL")).read_text()
    # Platform-specific (the FMU) and built for this CPython (the native extension).
    tag = f"cp{sys.version_info.major}{sys.version_info.minor}"
    assert "Root-Is-Purelib: false" in wheel and f"Tag: {tag}-{tag}-linux_x86_64" in wheel, wheel


def files_under(base, globs):
    return sorted(p for g in globs for p in base.glob(g))


def test_the_package_carries_the_checkouts_files():
    """The installed package's FMU has this checkout's model description and this platform's
    binary; its scenario files and golden cases are the checkout's, byte for byte."""
    from secure_caev.files import CONTENTS

    files = secure_caev.paths()
    assert files.origin == "package", f"secure_caev is imported from {files.origin}: install it (bash tests/run --setup)"
    with zipfile.ZipFile(files.fmu) as z:
        assert z.read("modelDescription.xml") == (ROOT / "modelDescription" / "modelDescription.xml").read_bytes()
        assert "binaries/linux64/SecureCaev.so" in z.namelist()
    scenarios = files_under(ROOT, CONTENTS["scenarios"])
    assert sorted(files.scenarios) == sorted(p.stem for p in scenarios)
    assert {"case1-baseline", "nested-cell-noise", "highway-ramp-sine"} <= set(files.scenarios)
    for p in scenarios:
        assert files.scenarios[p.stem].read_bytes() == p.read_bytes(), p
    cases = [p for p in files_under(ROOT, CONTENTS["golden"]) if (p / "SecureCaev_ref.csv").is_file()]
    assert sorted(files.golden) == sorted(p.name for p in cases) and "case1_oracle" in files.golden
    for case in cases:
        ours = files.golden[case.name]
        assert sorted(f.name for f in ours.iterdir()) == sorted(f.name for f in case.iterdir()), case
        for f in case.iterdir():
            assert (ours / f.name).read_bytes() == f.read_bytes(), f


def test_unknown_names_list_the_known_ones():
    files = secure_caev.paths()
    with pytest.raises(KeyError, match=r"no scenario 'case1' \(this package has: case1-baseline, "):
        files.scenarios["case1"]
    with pytest.raises(KeyError, match=r"no golden case 'oracle' \(this package has: case1_baseline, "):
        files.golden["oracle"]


def load_build_data():
    """harness/python/build_data.py, the wheel's data staging that setup.py runs."""
    spec = importlib.util.spec_from_file_location("secure_caev_build_data", ROOT / "harness" / "python" / "build_data.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_the_build_refuses_an_fmu_without_this_platforms_binary(tmp_path, fmu_path):
    setup = load_build_data()
    assert setup.host_platform() == ("linux64", ".so")
    setup.check_fmu(fmu_path, "$CAEV_FMU")
    other = tmp_path / "win-only.fmu"
    with zipfile.ZipFile(other, "w") as z:
        z.writestr("modelDescription.xml", "<fmiModelDescription/>")
        z.writestr("binaries/win64/SecureCaev.dll", b"")
    with pytest.raises(setup.BuildError, match=r"win-only.fmu lacks binaries/linux64/SecureCaev.so \(pack it for linux64\)"):
        setup.check_fmu(other, "$CAEV_FMU")
    text = tmp_path / "not.fmu"
    text.write_text("no zip")
    with pytest.raises(setup.BuildError, match=r"\$CAEV_FMU .*not.fmu is not a readable FMU"):
        setup.check_fmu(text, "$CAEV_FMU")


MODULE_NAME = re.compile(r"\bsecure_caev\.([a-z_]+)\b")


@pytest.mark.parametrize("where", ["package docstring", "docs/PYTHON.md", "README.md"])
def test_docs_name_only_modules_and_functions_that_exist(where):
    text = {"package docstring": secure_caev.__doc__,
            "docs/PYTHON.md": (ROOT / "docs" / "PYTHON.md").read_text(encoding="utf-8"),
            "README.md": README.read_text(encoding="utf-8")}[where]
    names = set(MODULE_NAME.findall(text))
    assert names, where
    missing = [n for n in sorted(names) if not hasattr(secure_caev, n)
               and importlib.util.find_spec(f"secure_caev.{n}") is None]
    assert not missing, f"{where} names secure_caev.{missing} which do not exist"
