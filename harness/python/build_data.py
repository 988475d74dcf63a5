"""The data of the `secure_caev` wheel, for setup.py (standard library only): the FMU for this
platform and the files ``secure_caev.files.CONTENTS`` names, staged into a ``_data`` folder.

Where the FMU comes from, in this order:
1. ``$CAEV_FMU``, an FMU already packed (it must hold this platform's binary);
2. built from the workspace this folder sits in: ``cargo run --release -p caev-harness --
   pack --platforms <this platform> --out <build>/SecureCaev.fmu``;
3. building from an sdist (no workspace): the ``_data/`` the sdist carries.

``caev pack`` writes the FMI 3.0 archive ``SecureCaev-fmi3.fmu`` beside the FMI 2.0 one, so the
package carries both; from ``$CAEV_FMU`` the ``<name>-fmi3.fmu`` beside it is copied too where
there is one.
"""

import importlib.util
import os
import platform
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

HERE = Path(__file__).resolve().parent
WORKSPACE = HERE.parents[1]
SOURCE_DATA = HERE / "secure_caev" / "_data"


def _files_module():
    """secure_caev/files.py alone (the package's __init__ imports what a build need not have)."""
    spec = importlib.util.spec_from_file_location("secure_caev_files", HERE / "secure_caev" / "files.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # dataclasses look their module up there
    spec.loader.exec_module(module)
    return module


FILES = _files_module()
# (platform.system(), platform.machine()) -> the FMI platform folder `caev pack` builds.
PLATFORMS = {("Linux", "x86_64"): ("linux64", ".so"), ("Windows", "AMD64"): ("win64", ".dll"),
             ("Darwin", "x86_64"): ("darwin64", ".dylib")}


class BuildError(RuntimeError):
    pass


def host_platform():
    key = (platform.system(), platform.machine())
    if key not in PLATFORMS:
        raise BuildError(f"secure_caev: the FMU has binaries for {', '.join(f'{s} {m}' for s, m in PLATFORMS)}; "
                         f"this machine is {key[0]} {key[1]}")
    return PLATFORMS[key]


def check_fmu(fmu, origin):
    folder, suffix = host_platform()
    binary = f"binaries/{folder}/SecureCaev{suffix}"
    try:
        names = zipfile.ZipFile(fmu).namelist()
    except (OSError, zipfile.BadZipFile) as err:
        raise BuildError(f"secure_caev: {origin} {fmu} is not a readable FMU: {err}") from None
    missing = [n for n in ("modelDescription.xml", binary) if n not in names]
    if missing:
        raise BuildError(f"secure_caev: {origin} {fmu} lacks {', '.join(missing)} (pack it for {folder})")


def get_fmu(dest):
    """Write the FMU to `dest` from $CAEV_FMU or by `caev pack`; print where it came from."""
    given = os.environ.get("CAEV_FMU")
    if given:
        check_fmu(given, "$CAEV_FMU")
        shutil.copyfile(given, dest)
        print(f"secure_caev: FMU copied from $CAEV_FMU = {given}")
        fmi3 = Path(given).with_name(Path(given).stem + "-fmi3.fmu")
        if fmi3.is_file():
            shutil.copyfile(fmi3, Path(dest).with_name(Path(dest).stem + "-fmi3.fmu"))
            print(f"secure_caev: FMI 3.0 FMU copied from {fmi3}")
        return
    folder, _ = host_platform()
    cargo = os.environ.get("CARGO", "cargo")
    cmd = [cargo, "run", "--release", "-q", "-p", "caev-harness", "--", "pack", "--platforms", folder,
           "--out", str(dest)]
    print(f"secure_caev: building the FMU in {WORKSPACE}: {' '.join(cmd)}", flush=True)
    try:
        subprocess.run(cmd, cwd=WORKSPACE, check=True, stdout=sys.stderr)
    except FileNotFoundError:
        raise BuildError(f"secure_caev: `{cargo}` not found: building the FMU needs Rust (cargo), or set "
                         "CAEV_FMU to a packed SecureCaev.fmu") from None
    except subprocess.CalledProcessError as err:
        raise BuildError(f"secure_caev: `{' '.join(cmd)}` failed ({err.returncode}) in {WORKSPACE}") from None
    check_fmu(dest, "caev pack's")


def stage(dest):
    """Fill `dest` (a `_data` folder) with the FMU and the files secure_caev.files.CONTENTS names."""
    dest = Path(dest).resolve()  # absolute: cargo runs in the workspace
    tmp = dest.with_name(dest.name + ".partial")
    shutil.rmtree(tmp, ignore_errors=True)
    tmp.mkdir(parents=True)
    if FILES.is_checkout(WORKSPACE):
        get_fmu(tmp / FILES.FMU_NAME)
        for folder, globs in FILES.CONTENTS.items():
            (tmp / folder).mkdir()
            for g in globs:
                for p in sorted(WORKSPACE.glob(g)):
                    if p.is_dir():
                        shutil.copytree(p, tmp / folder / p.name)
                    elif p.is_file():
                        shutil.copyfile(p, tmp / folder / p.name)
    elif (SOURCE_DATA / FILES.FMU_NAME).is_file():
        shutil.copytree(SOURCE_DATA, tmp, dirs_exist_ok=True)
        if os.environ.get("CAEV_FMU"):
            get_fmu(tmp / FILES.FMU_NAME)
    else:
        raise BuildError(f"secure_caev: neither the project's workspace ({WORKSPACE}) nor {SOURCE_DATA} is "
                         "there; build from the checkout (pip install ./harness/python)")
    shutil.rmtree(dest, ignore_errors=True)
    tmp.rename(dest)
