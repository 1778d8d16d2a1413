"""The claims report's documents: the self-contained ``report.html``, the markdown table the
README's "Results in brief" carries (between :data:`BEGIN` and :data:`END`), and the check that
the README's table is the one of a ``claims.json``. Formatting only: the verdicts are
:mod:`tactile_servo.reproduce.claims`'.
"""
from __future__ import annotations

import base64
import html
from pathlib import Path

__all__ = ["BEGIN", "END", "PAPER_TITLES", "claims_markdown", "readme_table",
           "with_readme_table", "report_html"]

BEGIN = "<!-- claims table: made by `tactile-servo reproduce --readme README.md`; do not edit -->"
END = "<!-- end of the claims table -->"
PAPER_TITLES = {"000": "paper 000: robust data-driven MPC, the bottle on the forearm",
                "001": "paper 001: the tactile servo with a dynamic Jacobian",
                "beyond": "beyond both papers"}


def _cell(text: str) -> str:
    return str(text).replace("|", "\\|").replace("\n", " ")


def claims_markdown(claims: list[dict]) -> str:
    """The README's table: one row per claim (paper, where, our measure's result, target,
    verdict, runs)."""
    lines = ["| paper | claim | measured | target | holds | runs |",
             "|---|---|---|---|---|---|"]
    for c in claims:
        holds = "yes" if c["holds"] else "**no**"
        lines.append(f"| {c['paper']} | {_cell(c['source'])}: {_cell(c['id'].replace('_', ' '))} "
                     f"| {_cell(c['measured_text'])} | {_cell(c['target'])} | {holds} "
                     f"| {c['runs']} |")
    return "\n".join(lines) + "\n"


def readme_table(readme: str) -> str:
    """The table between the README's markers (ValueError when they are missing)."""
    start, end = readme.find(BEGIN), readme.find(END)
    if start < 0 or end < start:
        raise ValueError("the README has no claims table (its markers are missing)")
    return readme[start + len(BEGIN):end].strip("\n") + "\n"


def with_readme_table(readme: str, claims: list[dict]) -> str:
    """The README with its claims table replaced by ``claims``'."""
    start, end = readme.find(BEGIN), readme.find(END)
    if start < 0 or end < start:
        raise ValueError("the README has no claims table (its markers are missing)")
    return readme[:start + len(BEGIN)] + "\n" + claims_markdown(claims) + readme[end:]


def _image(path: Path) -> str:
    data = base64.b64encode(path.read_bytes()).decode("ascii")
    return (f'<figure><img src="data:image/png;base64,{data}" alt="{html.escape(path.name)}">'
            f"<figcaption>{html.escape(path.name)}</figcaption></figure>")


STYLE = """body{font-family:sans-serif;max-width:1300px;margin:auto;padding:1em;color:#222}
table{border-collapse:collapse;width:100%;font-size:14px}td,th{border:1px solid #ccc;
padding:4px 6px;vertical-align:top}th{background:#eee}.yes{background:#e3f6e3}
.no{background:#fbe3e3}blockquote{margin:0;font-style:italic}img{max-width:100%}
figure{display:inline-block;margin:6px;max-width:48%}figcaption{font-size:12px;color:#555}
code{font-size:13px}"""


def report_html(claims: list[dict], ran: dict, figures: Path) -> str:
    """The whole report in one file (the figures inlined): the claims' table per paper, each
    claim's figures, what ran."""
    e = html.escape
    held = sum(c["holds"] for c in claims)
    parts = [f"<!DOCTYPE html><html><head><meta charset='utf-8'><title>tactile_servo: the "
             f"papers' claims</title><style>{STYLE}</style></head><body>",
             "<h1>Does the simulation show what the papers showed?</h1>",
             f"<p>{held} of {len(claims)} claims hold. Each row: the paper's statement, what "
             f"was measured here and how, the target, the measured value with its spread, the "
             f"runs it rests on and the verdict. Made by <code>{e(ran['command'])}</code>.</p>"]
    for paper, title in PAPER_TITLES.items():
        mine = [c for c in claims if c["paper"] == paper]
        if not mine:
            continue
        parts.append(f"<h2>{e(title)}</h2><table><tr><th>claim</th><th>the paper</th>"
                     f"<th>measured here, and how</th><th>target</th><th>measured</th>"
                     f"<th>spread</th><th>runs</th><th>holds</th></tr>")
        for c in mine:
            verdict = "yes" if c["holds"] else "no"
            parts.append(f"<tr class='{verdict}'><td><code>{e(c['id'])}</code></td>"
                         f"<td><blockquote>\u201c{e(c['claim'])}\u201d</blockquote>"
                         f"{e(c['source'])}</td><td>{e(c['measure'])}</td>"
                         f"<td>{e(c['target'])}</td><td>{e(c['measured_text'])}</td>"
                         f"<td>{e(c['spread'])}</td><td>{c['runs']}</td>"
                         f"<td><b>{verdict}</b></td></tr>")
        parts.append("</table>")
        shown: set[str] = set()
        for c in mine:  # each figure once, under the first claim that reads it
            files = [figures / f for f in c["figures"]
                     if f not in shown and (figures / f).is_file()]
            shown.update(f.name for f in files)
            if files:
                parts.append(f"<h3><code>{e(c['id'])}</code> ({e(c['source'])})</h3>"
                             + "".join(_image(f) for f in files))
    parts.append("<h2>What ran</h2><table>")
    for key, value in ran.items():
        text = (", ".join(f"{k}: {v}" for k, v in value.items()) if isinstance(value, dict)
                else str(value))
        parts.append(f"<tr><th>{e(key)}</th><td>{e(text)}</td></tr>")
    parts.append("</table></body></html>")
    return "\n".join(parts)
