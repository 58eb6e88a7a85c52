"""Every relative link in the README, the changelog and docs/ resolves to an existing file and,
where it names one, to an existing heading anchor of that file.

Anchors follow GitHub's rule for Markdown headings: the heading's rendered text, lower-cased,
with every character that is not a letter, mark, number, connector punctuation (``_``), space
or hyphen removed, spaces turned into hyphens, and ``-1``, ``-2`` … appended to repeats.
"""
from __future__ import annotations

import re
import unicodedata
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

_FENCE = re.compile(r"^\s*(```|~~~)")
_HEADING = re.compile(r"^(#{1,6})\s+(.*?)\s*#*\s*$")
_LINK = re.compile(r"(?<!!)\[(?:[^\]\[]|\[[^\]]*\])*\]\(([^()\s]+)(?:\s+\"[^\"]*\")?\)")
_INLINE_CODE = re.compile(r"`[^`]*`")


def _rendered(text: str) -> str:
    """A heading's text as GitHub renders it: links by their text, code and emphasis unmarked."""
    text = re.sub(r"\[([^\]]*)\]\([^)]*\)", r"\1", text)
    return text.replace("`", "")


def slug(heading: str) -> str:
    """GitHub's anchor of a Markdown heading's text (without the repeat suffix)."""
    out = []
    for ch in _rendered(heading).lower():
        cat = unicodedata.category(ch)
        if ch in " -" or cat[0] in "LMN" or cat == "Pc":
            out.append("-" if ch == " " else ch)
    return "".join(out)


def _prose_lines(text: str):
    """(line number, line) of the lines outside fenced code blocks."""
    fenced = False
    for n, line in enumerate(text.splitlines(), 1):
        if _FENCE.match(line):
            fenced = not fenced
            continue
        if not fenced:
            yield n, line


def anchors(path: Path) -> set[str]:
    """Every heading anchor of a Markdown file, repeats numbered as GitHub numbers them."""
    seen: dict[str, int] = {}
    out = set()
    for _, line in _prose_lines(path.read_text(encoding="utf-8")):
        m = _HEADING.match(line)
        if not m:
            continue
        s = slug(m.group(2))
        k = seen.get(s, 0)
        out.add(s if k == 0 else f"{s}-{k}")
        seen[s] = k + 1
    return out


def broken_links(path: Path) -> list[str]:
    """The relative links of a Markdown file that name a missing file or a missing anchor."""
    bad = []
    for n, line in _prose_lines(path.read_text(encoding="utf-8")):
        for target in _LINK.findall(_INLINE_CODE.sub("", line)):
            if re.match(r"^[a-z][a-z0-9+.-]*:", target):  # http:, https:, mailto: …
                continue
            file_part, _, anchor = target.partition("#")
            dest = (path.parent / file_part).resolve() if file_part else path
            if not dest.exists():
                bad.append(f"{path.name}:{n}: {target} (no file {file_part})")
            elif anchor and dest.suffix == ".md" and anchor not in anchors(dest):
                bad.append(f"{path.name}:{n}: {target} (no heading with anchor #{anchor})")
    return bad


DOCS = [ROOT / "README.md", ROOT / "CHANGELOG.md", *sorted((ROOT / "docs").glob("*.md"))]


@pytest.mark.parametrize("path", [p for p in DOCS if p.exists()], ids=lambda p: p.name)
def test_every_relative_link_resolves(path):
    assert broken_links(path) == []


def test_slug_follows_githubs_rule():
    assert slug("μ(I) (Fig. 9)") == "μi-fig-9"
    assert slug("The plug and τ_c (Figs. 10–13, eqs. 17–18)") == "the-plug-and-τ_c-figs-1013-eqs-1718"
    assert slug("Steady flows (`deep_steady`, 14 + 4 runs)") == "steady-flows-deep_steady-14--4-runs"
    assert slug("See [the run file](run-format.md) here") == "see-the-run-file-here"
    assert slug("γ̇_b grows") == "γ̇_b-grows"  # the combining dot is a mark, and kept


def test_a_missing_file_and_a_missing_anchor_are_reported(tmp_path):
    (tmp_path / "other.md").write_text("# A title\n\n## Part one\n\n## Part one\n", encoding="utf-8")
    page = tmp_path / "page.md"
    page.write_text(
        "# Page\n\n"
        "[ok](other.md) [ok](other.md#part-one) [ok](other.md#part-one-1) [ok](#page)\n"
        "[gone](missing.md) [bad anchor](other.md#part-two) [bad self](#nowhere)\n"
        "`[in code](missing2.md)` [web](https://example.org/x.md)\n"
        "```\n[in a fence](missing3.md)\n```\n",
        encoding="utf-8")
    bad = broken_links(page)
    assert len(bad) == 3
    assert "missing.md" in bad[0] and "other.md#part-two" in bad[1] and "#nowhere" in bad[2]
    assert all(":4:" in b for b in bad)
