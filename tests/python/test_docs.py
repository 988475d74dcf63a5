"""The front door stays a front door: README.md at most 150 lines with short table cells, the
documentation pages it links exist, and no product text (README, docs, the Python package and
its tests) carries a tracker's issue number."""

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
PAGES = [ROOT / "README.md"] + sorted((ROOT / "docs").glob("*.md"))
PRODUCT = PAGES + sorted((ROOT / "harness" / "python").rglob("*.py")) + sorted((ROOT / "tests" / "python").glob("*.py"))
ISSUE = re.compile(r"\bissues?\s+#?\d+|(?<![\w&])#\d+\b", re.I)


def cells(path):
    for k, line in enumerate(path.read_text(encoding="utf-8").splitlines(), start=1):
        if line.startswith("|"):
            for cell in re.split(r"(?<!\\)\|", line.strip())[1:-1]:
                yield k, cell.strip()


def test_readme_is_short():
    lines = (ROOT / "README.md").read_text(encoding="utf-8").splitlines()
    assert len(lines) <= 150, len(lines)
    text = "\n".join(lines)
    for command in ("cargo run --release -p caev-harness -- reproduce", "bash tests/run"):
        assert f"\n    {command}\n" in text, f"README does not show `{command}` as a command"


@pytest.mark.parametrize("page", PAGES, ids=lambda p: p.relative_to(ROOT).as_posix())
def test_table_cells_are_short(page):
    long = [(k, len(c)) for k, c in cells(page) if len(c) > 200]
    assert not long, f"{page.name}: cells over 200 characters at (line, length) {long}"


def test_every_page_the_readme_names_exists():
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    named = set(re.findall(r"`((?:docs|fmu-src|harness|tests)/[^`\s]*\.md)`", text)) | {"BENCHMARKS.md"}
    missing = [n for n in sorted(named) if not (ROOT / n).is_file() and n != "docs/ARCHITECTURE.md"]
    assert not missing, missing
    assert {p.relative_to(ROOT).as_posix() for p in PAGES[1:]} - {"docs/ARCHITECTURE.md"} <= named, \
        "a docs/ page the README does not link"


@pytest.mark.parametrize("page", PAGES, ids=lambda p: p.relative_to(ROOT).as_posix())
def test_every_path_a_page_names_exists(page):
    """A file or folder of the repository named in backticks exists (placeholders such as
    `tests/golden/<case>/` and build outputs under dist/ and out/ aside)."""
    names = set(re.findall(r"`([^`\s]+)`", page.read_text(encoding="utf-8")))
    paths = {n.rstrip("/").split(":")[0] for n in names}
    paths = {p for p in paths if re.match(r"^(fmu-src|harness|tests|docs|modelDescription)/", p)
             and not re.search(r"[<*…{]", p)}
    missing = sorted(p for p in paths if not (ROOT / p).exists())
    assert not missing, f"{page.name} names paths that do not exist: {missing}"


@pytest.mark.parametrize("path", PRODUCT, ids=lambda p: p.relative_to(ROOT).as_posix())
def test_no_issue_numbers_in_product_text(path):
    hits = [f"{k}: {line.strip()}" for k, line in enumerate(path.read_text(encoding="utf-8").splitlines(), start=1)
            if ISSUE.search(line)]
    assert not hits, f"{path.relative_to(ROOT)}: {hits}"
