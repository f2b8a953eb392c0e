"""The design notes the code cites ship with it (issue 19): every "spec section X.Y" (or
"section 7, item N") that a docstring or comment of the package cites names a heading of
``docs/design.md`` (or a row of its section 7 table, an item of a numbered list), one to one.

Citations are read from the comments and string literals of every module (:mod:`tokenize`),
so code such as ``_common(spec, 20.0, 10.0)`` is no citation. The pattern also reads the
wording the citations may be rewritten to ("design notes section X", "design.md section X",
"Design notes (``docs/design.md``), section X").
"""

from __future__ import annotations

import io
import re
import tokenize
from collections.abc import Iterator
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
NOTES = ROOT / "docs" / "design.md"

_NUMBER = r"\d+(?:\.\d+)?"
CITATION = re.compile(
    r"\b(?:design\s+)?(?:spec(?:ification)?|design(?:\.md)?(?:\s+notes)?)(?:'s)?"
    r"(?:\s*\([^()]{0,40}\))?,?\s*(?:sections?\s*|§\s*)?"
    rf"(?P<numbers>{_NUMBER}(?:\s*(?:,|and|to|-|–)\s*{_NUMBER})*)"
    rf"(?:,?\s*\(?\s*items?\s+(?P<items>\d+(?:\s*(?:,|and)\s*\d+)*))?",
    re.IGNORECASE,
)


def _texts(path: Path) -> Iterator[tuple[int, str]]:
    """(line, text) of every comment and string literal of a module."""
    source = path.read_text(encoding="utf-8")
    kinds = {tokenize.COMMENT, tokenize.STRING}
    kinds |= {getattr(tokenize, "FSTRING_MIDDLE", tokenize.STRING)}
    for tok in tokenize.generate_tokens(io.StringIO(source).readline):
        if tok.type in kinds:
            yield tok.start[0], tok.string


def citations(folder: Path) -> dict[str, list[str]]:
    """Cited section numbers ("2.5", "7") and items ("7/24", "3/1") -> where cited."""
    found: dict[str, list[str]] = {}
    for path in sorted(folder.rglob("*.py")):
        if path.name == Path(__file__).name:
            continue
        for line, text in _texts(path):
            for m in CITATION.finditer(" ".join(text.split())):
                numbers = re.findall(_NUMBER, m.group("numbers"))
                keys = list(numbers)
                if m.group("items"):
                    keys += [f"{numbers[-1]}/{i}" for i in re.findall(r"\d+", m.group("items"))]
                for key in keys:
                    found.setdefault(key, []).append(f"{path.relative_to(ROOT)}:{line}")
    return found


def targets(text: str) -> set[str]:
    """What the notes define: section headings ("1", "1.11", also read as item "1/11"), the
    rows of the section 7 table ("7/24") and the items of numbered lists ("3/1"), each under
    its section."""
    out: set[str] = set()
    section = ""
    for line in text.splitlines():
        heading = re.match(r"#{2,3} (\d+(?:\.\d+)?)[ .]", line)
        if heading:
            number = heading.group(1)
            out |= {number, number.replace(".", "/")}  # "section 6, item 4" is heading 6.4
            section = number.split(".")[0]
            continue
        row = re.match(r"\| (\d+) \|", line)
        item = re.match(r"(\d+)\. \S", line)
        for found in (row, item):
            if found and section:
                out.add(f"{section}/{found.group(1)}")
    return out


def test_the_notes_exist_and_number_their_sections_as_the_code_cites_them() -> None:
    text = NOTES.read_text(encoding="utf-8")
    defined = targets(text)
    for section in ("1.1", "1.11", "2.8", "3", "4", "5.4", "6.6", "7", "8.10", "9"):
        assert section in defined, section
    assert {f"7/{i}" for i in range(1, 25)} <= defined


@pytest.mark.parametrize("folder", ["src/spacerobot", "tests"])
def test_every_cited_section_is_in_the_notes(folder: str) -> None:
    cited = citations(ROOT / folder)
    if folder == "src/spacerobot":  # the pattern reads the citations at all
        assert sum(len(v) for v in cited.values()) >= 150, cited
    defined = targets(NOTES.read_text(encoding="utf-8"))
    missing = {key: where[:3] for key, where in cited.items() if key not in defined}
    assert not missing, f"cited but not in docs/design.md: {missing}"


def test_the_pattern_reads_the_forms_the_code_uses() -> None:
    forms = {
        "design specification sections 2.4, 2.5 and 2.8": {"2.4", "2.5", "2.8"},
        "spec 7, item 24": {"7", "7/24"},
        "spec section 7 item 9": {"7", "7/9"},
        "sections 1.11, 4 and 7 (items 9 and 10)": set(),
        "design specification sections 1.11, 4 and 7 (items 9 and 10)": {"1.11", "4", "7", "7/9", "7/10"},
        "Spec 2.7: 'paper'": {"2.7"},
        "design notes section 5.3": {"5.3"},
        "docs/design.md section 6.4": {"6.4"},
        "Design notes (``docs/design.md``), section 2.9 (sampled-data control)": {"2.9"},
        "spec decision, section 3": set(),
        "_common(spec, 20.0, 10.0)": {"20.0", "10.0"},  # why only literals and comments count
    }  # fmt: skip
    for text, expected in forms.items():
        keys: set[str] = set()
        for m in CITATION.finditer(text):
            numbers = re.findall(_NUMBER, m.group("numbers"))
            keys |= set(numbers)
            if m.group("items"):
                keys |= {f"{numbers[-1]}/{i}" for i in re.findall(r"\d+", m.group("items"))}
        assert keys == expected, (text, keys)
