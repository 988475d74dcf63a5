"""The files the package carries: the FMU for this platform, the scenario files and the golden
cases, found by one function, :func:`paths`.

    import secure_caev
    files = secure_caev.paths()
    files.fmu                          # .../secure_caev/_data/SecureCaev.fmu
    files.scenarios["case1-baseline"]  # a scenario file (schema of `caev simulate`), by name
    files.golden["case1_oracle"]       # a golden case folder (tests/golden/<case>/ of the project)

The wheel built from ``harness/python`` (``setup.py``) copies them into ``secure_caev/_data/``:
the FMU that ``caev pack`` builds from the workspace (or the one ``$CAEV_FMU`` names), and the
files :data:`CONTENTS` names. Run from a checkout without installing (``PYTHONPATH=harness/python``
or an editable install), :func:`paths` finds the same files in the checkout, the FMU in
``dist/`` where ``caev pack`` writes it.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Mapping

FMU_NAME = "SecureCaev.fmu"
DATA = Path(__file__).resolve().parent / "_data"
# The checkout this file sits in (harness/python/secure_caev/files.py), when it is one.
CHECKOUT = Path(__file__).resolve().parents[3]

# What the wheel carries besides the FMU: folder in `_data` -> globs relative to the checkout.
# Scenario files by their stem (names are unique across the globs); golden cases by folder.
CONTENTS = {
    "scenarios": ("harness/scenarios/*.toml", "tests/scenarios/*.toml", "tests/scenarios/*.json"),
    "golden": ("tests/golden/*/",),
}


class Named(dict):
    """{name: path}; an unknown name raises KeyError naming the known ones."""

    def __init__(self, kind, items):
        super().__init__(items)
        self.kind = kind

    def __missing__(self, name):
        raise KeyError(f"no {self.kind} {name!r} (this package has: {', '.join(sorted(self))})")


@dataclass(frozen=True)
class Paths:
    """Where the package's files are. `origin` is ``"package"`` (the installed copy) or
    ``"checkout"`` (the repository the module was imported from)."""

    origin: str
    fmu: Path
    scenarios: Mapping[str, Path]
    golden: Mapping[str, Path]


def _scenarios(folder_globs, base):
    files = sorted(p for g in folder_globs for p in base.glob(g) if p.is_file())
    return Named("scenario", {p.stem: p for p in files})


def _golden(folder_globs, base):
    folders = sorted(p for g in folder_globs for p in base.glob(g) if (p / "SecureCaev_ref.csv").is_file())
    return Named("golden case", {p.name: p for p in folders})


def is_checkout(root: Path) -> bool:
    """Whether `root` is the project's workspace (its Cargo.toml and the FMU's sources)."""
    return (root / "Cargo.toml").is_file() and (root / "fmu-src" / "fmi" / "Cargo.toml").is_file()


def paths() -> Paths:
    """The FMU, scenario files and golden cases this package carries (or, imported from a
    checkout, the checkout's). Raises FileNotFoundError saying how to get the FMU."""
    if (DATA / FMU_NAME).is_file():
        return Paths("package", DATA / FMU_NAME, _scenarios(["scenarios/*"], DATA), _golden(["golden/*/"], DATA))
    if is_checkout(CHECKOUT):
        fmu = CHECKOUT / "dist" / FMU_NAME
        if not fmu.is_file():
            raise FileNotFoundError(
                f"{fmu} does not exist: secure_caev is imported from the checkout {CHECKOUT} without its "
                "data; build the FMU there (cargo run --release -p caev-harness -- pack) or install the "
                "package (pip install ./harness/python)")
        return Paths("checkout", fmu, _scenarios(CONTENTS["scenarios"], CHECKOUT),
                     _golden(CONTENTS["golden"], CHECKOUT))
    raise FileNotFoundError(
        f"{DATA / FMU_NAME} does not exist: this copy of secure_caev was installed without its data; "
        "reinstall it from the project's checkout (pip install ./harness/python) or pass the FMU's path")
