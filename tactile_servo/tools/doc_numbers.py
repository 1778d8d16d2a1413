"""``tactile-servo doc-numbers``: every number in the README and ``docs/`` that nothing keeps
true.

A number in prose is accounted for when it is one of:

- **generated**: between ``<!-- generated ...`` (or ``<!-- claims table ...``) and
  ``<!-- end ... -->``; a test regenerates the block and fails when it differs;
- **checked**: a fact of ``doc_facts.FACTS``, compared with the code's or the configuration's
  value by this same audit (a fact whose number is no longer true is listed as stale);
- **a dated record**: in a paragraph, list item or table that names a date (``2026-12-24``);
  in a section whose first paragraph says it is a record and when (``*A record, last revised
  2026-12-17...*``: the section and its subsections; under the page's title, the text before
  the first heading); or between ``<!-- record YYYY-MM-DD ... -->`` and ``<!-- end record -->``
  (or the end of the file: at the top, the whole page);
- **a name, not a quantity**: an equation, figure, section, object, seed, paper or the like
  (``eq. (5)-(10)``, ``Fig. 7``, ``object 3``; never a number with a unit after it), or a
  paper's words quoted (``the paper's "more than 50 sec"``).

Code (fenced, indented and inline) is what a reader types, not a result, and is not scanned.
Everything else is listed, one line each, and the command exits 1.
"""
from __future__ import annotations

import argparse
import re
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Iterator

from tactile_servo.tools.doc_facts import FACTS

__all__ = ["Unit", "Finding", "Audit", "units", "audit", "audit_tree", "doc_files",
           "add_arguments", "main"]

DATE = re.compile(r"\b20\d\d-\d\d-\d\d\b")
# units a number may be written against ("20s", "250Hz"): still a number
_UNITS = r"(?:%|x|mm|ms|s|Hz|kHz|N|kPa|Pa|rad|mrad|deg|kg|g|m|cm|µs|us|ns|GB|MB|KB|min|h)"
# a number: also the far end of a range ("0.06-0.15") and either side of a slash ("25/60")
_NUMBER = re.compile(r"(?<![\w.])(?<![A-Za-z_]-)[-+]?\d+(?:[.,]\d+)*(?:[eE][-+]?\d+)?"
                     r"(?:" + _UNITS + r"(?!\w))?(?![\w])")
_LINK_TARGET = re.compile(r"\]\([^)]*\)")
_IMAGE = re.compile(r"!\[[^\]]*\]")
_INLINE_CODE = re.compile(r"`[^`]*`")
_COMMENT = re.compile(r"<!--.*?-->", re.S)
_DATE_OR_TIME = re.compile(r"\b20\d\d-\d\d-\d\d\b|\b\d\d:\d\d(?::\d\d)?\b")
# what a number names rather than measures; a list ("eqs. (5)-(7)", "objects 1 and 2") too;
# never a number with a unit after it ("step (22 s)" is a time) or a decimal
_NAMED = r"\(?\d+(?:,\d+)*(?![\d.,]*\d)\)?(?!\s*" + _UNITS + r"(?!\w))"
_NAMES = re.compile(
    r"(?i)\b(?:eqs?\.|equations?|figs?\.|figures?|sec\.|sections?|tables?|algorithm|lemma|"
    r"steps?|objects?|papers?|issues?|seeds?|claims?|tiers?|ros|jazzy|python|cases?)"
    r"\s*" + _NAMED + r"(?:\s*(?:-|–|,|\band\b|\bor\b|\bto\b)\s*" + _NAMED + r")*"
    r"|^\s*\d+\.\s"  # a numbered list's item
    r"|\b\d+\.\d+\.\d+\.\d+\b"  # an address
    r"|\b00[01]\b"  # the papers' own numbers
    r"|[<>]=?\s*0(?![.,]?\d)")  # a sign convention (> 0), not a bound (>= 0.9)
# a quotation of a paper: quoted words with "paper" close before or after
_QUOTE = re.compile(r"paper[^\"]{0,40}\"[^\"]{1,120}\"|\"[^\"]{1,120}\"[^\"]{0,40}paper")
_OPEN_GENERATED = re.compile(r"<!--\s*(?:generated|claims table)\b")
_OPEN_RECORD = re.compile(r"<!--\s*record\s+(20\d\d-\d\d-\d\d)\b")
_END = re.compile(r"<!--\s*end\b")
_MARKS = re.compile(f"(?P<generated>{_OPEN_GENERATED.pattern})|(?P<record>"
                    f"{_OPEN_RECORD.pattern})|(?P<end>{_END.pattern})")
_RECORD_NOTE = re.compile(r"(?i)^\W*(?:a\s+)?record\b[^.]*\b20\d\d-\d\d-\d\d")


@dataclass(frozen=True)
class Unit:
    """A paragraph, list item, heading or table of one file, code removed."""

    path: str
    line: int
    text: str
    region: str = ""  # "generated", "record" or "" (prose)


@dataclass(frozen=True)
class Finding:
    path: str
    line: int
    number: str
    context: str

    def __str__(self) -> str:
        return f"{self.path}:{self.line}: {self.number}  in \"{self.context}\""


@dataclass
class Audit:
    """What the audit found: every number it met, by how it is accounted for."""

    unaccounted: list[Finding] = field(default_factory=list)
    stale: list[str] = field(default_factory=list)
    counts: dict[str, int] = field(default_factory=lambda: dict.fromkeys(
        ("generated", "checked", "record", "name", "unaccounted"), 0))


def _blocks(lines: list[str]) -> Iterator[tuple[int, list[str]]]:
    """(first line number, lines) of each block: paragraphs, list items, headings, tables;
    code blocks dropped."""
    block: list[str] = []
    start = 0
    fenced = False
    previous_blank = True

    def flush():
        nonlocal block
        if block:
            yield start, block
        block = []

    for number, line in enumerate(lines, 1):
        stripped = line.strip()
        if stripped.startswith("```"):
            yield from flush()
            fenced = not fenced
            previous_blank = False
            continue
        if fenced:
            continue
        indented_code = line.startswith("    ") and (previous_blank or not block) \
            and not stripped.startswith(("-", "*", "|"))
        heading = not indented_code and re.match(r"#+\s", line) is not None
        marker = stripped.startswith("<!--") and stripped.endswith("-->")
        if not stripped or indented_code or heading or marker:
            yield from flush()
            if heading:
                yield number, [line]
            previous_blank = not stripped
            if indented_code:
                previous_blank = True  # the next indented line is code too
            continue
        is_item = re.match(r"\s*(?:[-*+]|\d+\.)\s", line) is not None
        is_table = stripped.startswith("|")
        if block and (is_item or (is_table != block[0].strip().startswith("|"))):
            yield from flush()
        if not block:
            start = number
        block.append(line)
        previous_blank = False
    yield from flush()


def units(path: str, text: str) -> list[Unit]:
    """The file's units, each with the region (generated, record) it lies in."""
    lines = text.splitlines()
    region_of_line: dict[int, str] = {}
    region = ""
    for number, line in enumerate(lines, 1):
        inside = region
        for m in _MARKS.finditer(line):  # in their order: a region may open and end on a line
            if m.lastgroup == "end":
                region = ""
            else:
                region = inside = "generated" if m.group("generated") else "record"
        region_of_line[number] = inside
    out = []
    record_below: int | None = None  # the heading level a record note made a record
    after_heading: int | None = 0  # the level of the heading just before (0: the file's top)
    for start, block in _blocks(lines):
        text_ = " ".join(line.strip() for line in block)
        heading = re.match(r"(#+)\s", text_)
        if heading:
            level = len(heading.group(1))
            if record_below is not None and level <= record_below:
                record_below = None
            # a note under the title is the preamble's; any heading ends it
            after_heading = level if level > 1 else 6
        elif after_heading is not None and _RECORD_NOTE.search(_COMMENT.sub("", text_)):
            record_below = after_heading
            if out and not out[-1].region:  # the heading is the record's too
                out[-1] = Unit(out[-1].path, out[-1].line, out[-1].text, "record")
        region = region_of_line.get(start, "") or ("record" if record_below is not None
                                                   else "")
        if not heading:
            after_heading = None
        out.append(Unit(path, start, text_, region))
    return out


def _prose(text: str) -> str:
    """The unit's text as a reader reads it: no comments, code or link targets."""
    text = _COMMENT.sub(" ", text)
    text = _INLINE_CODE.sub(" ", text)
    text = _IMAGE.sub(" ", text)
    return _LINK_TARGET.sub("]", text)


def audit(documents: dict[str, str], facts=None) -> Audit:
    """Account for every number in ``documents`` (path -> markdown text)."""
    facts = FACTS if facts is None else facts
    result = Audit()
    matched = dict.fromkeys(range(len(facts)), 0)
    for path, text in documents.items():
        for unit in units(path, text):
            prose = _prose(unit.text)
            dated = DATE.search(prose) is not None
            # a date or a clock time is not a quantity
            prose = _DATE_OR_TIME.sub(lambda m: " " * len(m.group()), prose)
            tokens = list(_NUMBER.finditer(prose))
            if not tokens:
                continue
            # a fact is checked wherever it is stated, a record's sentences too: a record may
            # keep an old number, not an old statement of what the code does
            covered: list[tuple[int, int]] = []
            for index, fact in enumerate(facts):
                for span, stale in fact.spans(path, prose):
                    matched[index] += 1
                    covered.append(span)
                    if stale:
                        result.stale.append(f"{path}:{unit.line}: {stale}")
            if unit.region or dated:
                result.counts[unit.region or "record"] += len(tokens)
                continue
            names = [m.span() for m in _NAMES.finditer(prose)]
            names += [m.span() for m in _QUOTE.finditer(prose)]
            for token in tokens:
                where = token.start()
                if any(a <= where < b for a, b in covered):
                    result.counts["checked"] += 1
                elif any(a <= where < b for a, b in names):
                    result.counts["name"] += 1
                else:
                    result.counts["unaccounted"] += 1
                    lo = max(0, token.start() - 50)
                    context = prose[lo:token.end() + 30].strip()
                    result.unaccounted.append(Finding(path, unit.line, token.group(), context))
    for index, fact in enumerate(facts):
        if not matched[index] and fact.required:
            result.stale.append(f"fact {fact.name!r} found nowhere (its sentence changed?)")
    return result


def doc_files(root: Path) -> list[Path]:
    """The README and every page under docs/."""
    return [root / "README.md", *sorted((root / "docs").glob("*.md"))]


def audit_tree(root: Path, facts=None) -> Audit:
    files = {str(p.relative_to(root)): p.read_text() for p in doc_files(root)}
    return audit(files, facts)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--root", type=Path, default=Path(__file__).resolve().parents[2],
                        help="the source tree whose README.md and docs/ are audited "
                             "(default: this package's)")


def main(args: argparse.Namespace) -> int:
    result = audit_tree(args.root)
    for finding in result.unaccounted:
        print(finding)
    for stale in result.stale:
        print(f"stale: {stale}")
    counts = ", ".join(f"{k} {v}" for k, v in result.counts.items())
    print(f"{counts}; stale {len(result.stale)}", file=sys.stderr)
    return 1 if result.unaccounted or result.stale else 0
