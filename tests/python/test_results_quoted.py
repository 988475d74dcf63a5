"""Every result README.md and docs/*.md quote is read from the generated results in docs/results/.

`docs/results/` is the output of `caev reproduce`, copied by `python3 docs/results/refresh.py`
(never edited by hand). A writer who quotes a result marks it, so this test finds it:

- **A table** of results: the line before it is `<!-- results: FILE :: HEADING -->`, FILE
  relative to docs/results (`report.md`), HEADING the start of a heading there (`A >> B`: the
  heading B inside section A). The quoted table is a subset of the rows and columns of a table
  in that section: it starts with the source's label columns (the first column, or as many
  leading columns as the source needs to tell its rows apart) and its other headers are the
  source's column headers, in any order. Every cell is checked.
- **A number in prose**: a link into docs/results whose title names the cell,
  `[-1.24](results/report.md "Case 1 :: attack + oracle :: min(d − d_r) [m]")`
  (HEADING :: row label(s) :: column header).

A quoted cell must read like the generated one: the same text around the numbers, and each
number equal to the generated one rounded to the digits quoted (−16.7 quotes −16.684; −16.6 or
−16.6842 do not). The README's Results section may hold no other decimal number.
"""

import re
import sys
from dataclasses import dataclass
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
RESULTS = ROOT / "docs" / "results"
DOCS = [ROOT / "README.md"] + sorted(p for p in (ROOT / "docs").glob("*.md"))

TABLE_MARK = re.compile(r"^<!--\s*results:\s*(\S+)\s*::\s*(.+?)\s*-->\s*$")
LINK = re.compile(r"\[([^\]]+)\]\(([^)\s]*results/[^)\s]+)\s+\"([^\"]+)\"\)")
NUMBER = re.compile(r"-?\d+(?:\.\d+)?(?:[eE][-+]?\d+)?")
HEADING = re.compile(r"^(#+)\s+(.*?)\s*$")


def normal(text):
    """A cell as compared: unescaped pipes, no emphasis or code marks, ASCII minus, one space."""
    text = text.replace("\\|", "|").replace("**", "").replace("`", "").replace("\u2212", "-")
    return " ".join(text.split())


def split_row(line):
    cells = re.split(r"(?<!\\)\|", line.strip())
    return [normal(c) for c in cells[1:-1]]


@dataclass
class Table:
    line: int
    header: list
    rows: list

    @property
    def keys(self):
        """How many leading columns name a row: the fewest that tell every row apart."""
        for k in range(1, len(self.header) + 1):
            labels = [tuple(r[:k]) for r in self.rows]
            if len(set(labels)) == len(labels):
                return k
        return len(self.header)

    def cell(self, key, column):
        """(cell, None) at the row named by `key` (its leading cells) and `column`, or
        (None, what is missing)."""
        if column not in self.header:
            return None, f"no column {column!r} (columns: {self.header})"
        found = [r for r in self.rows if r[:len(key)] == list(key)]
        if not found:
            return None, f"no row {' :: '.join(key)!r} (rows: {[' :: '.join(r[:self.keys]) for r in self.rows]})"
        return found[0][self.header.index(column)], None


def tables(lines):
    """Every table in `lines`; a Table's `line` is the 1-based line of its header in `lines`."""
    out, k = [], 0
    while k < len(lines):
        if lines[k].startswith("|") and k + 1 < len(lines) and re.match(r"^\|\s*:?-", lines[k + 1]):
            j = k + 2
            while j < len(lines) and lines[j].startswith("|"):
                j += 1
            out.append(Table(k + 1, split_row(lines[k]), [split_row(x) for x in lines[k + 2:j]]))
            k = j
        else:
            k += 1
    return out


def section_tables(path, heading):
    """The tables of the section of `path` named by `heading`: the first heading that starts
    with it, up to the next heading of the same or a higher level. `A >> B` is the first
    heading starting with B inside section A."""
    lines = path.read_text(encoding="utf-8").splitlines()
    lo, hi = 0, len(lines)
    for part in heading.split(" >> "):
        for k in range(lo, hi):
            m = HEADING.match(lines[k])
            if m and normal(m.group(2)).startswith(normal(part)):
                level = len(m.group(1))
                lo, hi = k + 1, next((j for j in range(k + 1, hi)
                                      if (h := HEADING.match(lines[j])) and len(h.group(1)) <= level), hi)
                break
        else:
            return None
    return tables(lines[lo:hi])


def resolution(number):
    """The place value of a number's last written digit (0.01 for "-1.24", 1e-4 for "2.5e-3")."""
    mantissa, _, exponent = number.lower().partition("e")
    decimals = len(mantissa.split(".")[1]) if "." in mantissa else 0
    return 10.0 ** (int(exponent or 0) - decimals)


def mismatch(quoted, generated):
    """Why the quoted cell does not read like the generated one (None when it does)."""
    q, g = normal(quoted), normal(generated)
    qn, gn = NUMBER.findall(q), NUMBER.findall(g)
    if NUMBER.sub("#", q) != NUMBER.sub("#", g) or len(qn) != len(gn):
        return f"{quoted!r} is not {generated!r}"
    for a, b in zip(qn, gn):
        if resolution(a) < resolution(b):
            return f"{quoted!r} quotes more digits than the generated {generated!r}"
        if abs(float(a) - float(b)) > 0.5 * resolution(a) * (1 + 1e-9):
            return f"{quoted!r} is not {generated!r} rounded to the digits quoted"
    return None


def source_tables(doc, line, file, heading):
    """(tables of the named section, None) or (None, why they cannot be found)."""
    path = (RESULTS / file).resolve()
    if RESULTS.resolve() not in path.parents or not path.is_file():
        return None, f"{doc.name}:{line}: docs/results/{file} does not exist"
    found = section_tables(path, heading)
    if found is None:
        return None, f"{doc.name}:{line}: no heading starting with {heading!r} in docs/results/{file}"
    return found, None


def quoted_tables(doc):
    """(line, FILE, HEADING, Table) of every marked table in `doc`."""
    lines = doc.read_text(encoding="utf-8").splitlines()
    out = []
    for k, line in enumerate(lines):
        m = TABLE_MARK.match(line)
        if m:
            found = tables(lines[k + 1:])
            assert found and found[0].line == 1, f"{doc.name}:{k + 1}: no table right after the results mark"
            out.append((k + 1, m.group(1), m.group(2), Table(k + 2, found[0].header, found[0].rows)))
    return out


def quoted_links(doc):
    """(line, text, FILE, HEADING, row key, column) of every result link in `doc`."""
    out = []
    for k, line in enumerate(doc.read_text(encoding="utf-8").splitlines()):
        for m in LINK.finditer(line):
            parts = [normal(p) for p in m.group(3).split("::")]
            assert len(parts) >= 3, f"{doc.name}:{k + 1}: title {m.group(3)!r} is not 'HEADING :: row :: column'"
            target = (doc.parent / m.group(2).split("#")[0]).resolve()
            assert target.is_file(), f"{doc.name}:{k + 1}: the link {m.group(2)} leads nowhere"
            file = target.relative_to(RESULTS.resolve()).as_posix()
            out.append((k + 1, m.group(1), file, parts[0], tuple(parts[1:-1]), parts[-1]))
    return out


def check_table(doc, line, file, heading, quoted):
    candidates, why = source_tables(doc, line, file, heading)
    if why:
        return [why]
    fits = [t for t in candidates if quoted.header[:t.keys] == t.header[:t.keys] and set(quoted.header) <= set(t.header)]
    if not fits:
        return [f"{doc.name}:{line}: no table under {heading!r} in docs/results/{file} has the columns {quoted.header}"]
    src, errors = fits[0], []
    for r, row in enumerate(quoted.rows):
        key = row[:src.keys]
        for c, column in enumerate(quoted.header[src.keys:], start=src.keys):
            generated, why = src.cell(key, column)
            why = why or mismatch(row[c], generated)
            if why:
                errors.append(f"{doc.name}:{quoted.line + 2 + r}: {' :: '.join(key)} :: {column}: {why}")
            if generated is None:
                break
    return errors


def check_link(doc, line, text, file, heading, key, column):
    candidates, why = source_tables(doc, line, file, heading)
    if why:
        return [why]
    for t in candidates:
        generated, why = t.cell(key, column) if len(key) == t.keys else (None, "")
        if generated is not None:
            why = mismatch(text, generated)
            return [f"{doc.name}:{line}: {' :: '.join(key)} :: {column}: {why}"] if why else []
    return [f"{doc.name}:{line}: no cell {' :: '.join(key + (column,))!r} under {heading!r} in docs/results/{file}"]


def check_doc(doc):
    errors = [e for q in quoted_tables(doc) for e in check_table(doc, *q)]
    return errors + [e for q in quoted_links(doc) for e in check_link(doc, *q)]


@pytest.mark.parametrize("doc", DOCS, ids=lambda p: p.relative_to(ROOT).as_posix())
def test_quoted_results_match_the_generated_files(doc):
    errors = check_doc(doc)
    assert not errors, "quoted results differ from docs/results (rerun docs/results/refresh.py or fix the quote):\n" \
        + "\n".join(errors)


def test_the_readme_quotes_results_and_every_decimal_of_its_results_section_is_checked():
    doc = ROOT / "README.md"
    assert quoted_tables(doc), "README.md quotes no results table"
    section = doc.read_text(encoding="utf-8").split("\n## Results", 1)[1].split("\n## ", 1)[0]
    unmarked, in_marked_table = [], False
    for line in section.splitlines():
        if TABLE_MARK.match(line):
            in_marked_table = True
            continue
        in_marked_table = in_marked_table and line.startswith("|")
        if not in_marked_table:
            unmarked += [f"{n} in {line.strip()!r}" for n in re.findall(r"\d+\.\d+", LINK.sub("", line))]
    assert not unmarked, f"README.md's Results section quotes numbers without a results mark: {unmarked}"


def test_provenance_lists_exactly_the_generated_files():
    text = (RESULTS / "PROVENANCE.md").read_text(encoding="utf-8")
    for key in ("commit", "command", "machine", "date", "wall time"):
        assert re.search(rf"^\| {key} \| .+ \|$", text, re.M), f"PROVENANCE.md has no {key}"
    listed = set(re.findall(r"^- `([^`]+)`$", text, re.M))
    # defenders/ is written by `caev train --study`, with its own provenance (checked below).
    present = {p.relative_to(RESULTS).as_posix() for p in RESULTS.rglob("*")
               if p.is_file() and p.name not in ("refresh.py", "PROVENANCE.md") and "__pycache__" not in p.parts
               and p.relative_to(RESULTS).parts[0] != "defenders"}
    assert "report.md" in listed and listed == present, (sorted(listed ^ present))


def test_defender_study_has_its_provenance():
    text = (RESULTS / "defenders" / "PROVENANCE.md").read_text(encoding="utf-8")
    for key in ("command: `caev train --study", "commit: ", "seeds: "):
        assert key in text, f"defenders/PROVENANCE.md has no {key!r}"
    assert (RESULTS / "defenders" / "report.md").is_file()


REPORT = """# Report

## Case 1: Δa = +10 m/s²

| run | min(d − d_r) [m] | collision | paper reward |
|---|---|---|---|
| attack, no defender | -16.684 | yes | -5994950 |
| attack + oracle | -1.242 | no | -5972730 |

## Case 2

| defender | Δa | \\|ΔI\\| |
|---|---|---|
| off | 0.00 ± 0.01 | unsafe at 0 |

## Noise

### Case 2, d > 0

| defender | channel | none |
|---|---|---|
| off | delta_a | 3.23 |
| off | delta_i | 8.02 |
"""

DOC = """# Doc

<!-- results: report.md :: Case 1 -->
| run | collision | min(d − d_r) [m] |
|---|---|---|
| attack + oracle | no | −1.24 |

The oracle leaves [−1.2](results/report.md "Case 1 :: attack + oracle :: min(d − d_r) [m]") m;
the step is [0.00 ± 0.01](results/report.md "Case 2 :: off :: Δa") m/s² and
[unsafe at 0](results/report.md "Case 2 :: off :: |ΔI|").

<!-- results: report.md :: Noise >> Case 2, d > 0 -->
| defender | channel | none |
|---|---|---|
| off | delta_i | 8.0 |

Or [8.02](results/report.md "Noise >> Case 2 :: off :: delta_i :: none").
"""


@pytest.mark.parametrize("edit, expect", [
    (("| no | −1.24 |", "| no | −1.25 |"), "rounded to the digits"),
    (("| no | −1.24 |", "| no | −1.2415 |"), "more digits"),
    (("| no | −1.24 |", "| yes | −1.24 |"), "'yes' is not 'no'"),
    (("[−1.2](", "[−1.3]("), "rounded to the digits"),
    (("[0.00 ± 0.01]", "[0.00 ± 0.02]"), "rounded to the digits"),
    (("[unsafe at 0]", "[0.00]"), "is not 'unsafe at 0'"),
    (("| attack + oracle | no", "| attack + ppo | no"), "no row 'attack + ppo'"),
    (("| run | collision |", "| run | crash |"), "has the columns"),
    (("results: report.md :: Case 1", "results: report.md :: Case 3"), "no heading starting with 'Case 3'"),
    (("Case 2 :: off :: Δa", "Case 2 :: on :: Δa"), "no cell 'on"),
    (("| off | delta_i | 8.0 |", "| off | delta_i | 8.1 |"), "rounded to the digits"),
    (("| off | delta_i | 8.0 |", "| off | delta_x | 8.0 |"), "no row 'off :: delta_x'"),
    (("| defender | channel | none |\n|---|---|---|\n| off | delta_i", "| defender | none |\n|---|---|\n| off"),
     "has the columns"),
    (("Noise >> Case 2 :: off :: delta_i", "Noise >> Case 2 :: off :: delta_a"), "rounded to the digits"),
    (("Noise >> Case 2 :: off :: delta_i", "Noise >> Case 3 :: off :: delta_i"), "no heading"),
])
def test_the_check_fails_when_a_quoted_number_is_edited(tmp_path, monkeypatch, edit, expect):
    """The checker itself: the sample document passes, and each edit of it is caught."""
    results = tmp_path / "docs" / "results"
    results.mkdir(parents=True)
    (results / "report.md").write_text(REPORT, encoding="utf-8")
    doc = tmp_path / "docs" / "page.md"
    monkeypatch.setattr(sys.modules[__name__], "RESULTS", results)
    doc.write_text(DOC, encoding="utf-8")
    assert check_doc(doc) == []
    doc.write_text(DOC.replace(*edit), encoding="utf-8")
    errors = check_doc(doc)
    assert len(errors) == 1 and expect in errors[0], errors
