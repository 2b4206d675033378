"""The docs the code cites are in the repository and resolve (plain pytest, no ROS).

- every "DESIGN.md §N" (also "§N–M", "§N and §M", "section N") cited in the sources names a section N of
  docs/DESIGN.md, the document those citations mean;
- every relative link in docs/*.md points at a file or directory that exists, and an anchor into a Markdown
  file at one of its headings.
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parent.parent
DOCS = REPO / "docs"
DESIGN = DOCS / "DESIGN.md"

# Where citations are looked for: the packages' sources, messages, parameter files and READMEs, and the
# repository's own Markdown, tests and tools.
CITING_ROOTS = (REPO / "ros_ws" / "src", REPO / "tests", REPO / "bench", REPO / "tools", DOCS)
CITING_FILES = (REPO / "README.md", REPO / "BENCHMARKS.md")
SUFFIXES = {".py", ".msg", ".srv", ".yaml", ".yml", ".md", ".txt", ".cpp", ".h", ".c", ".ino", ".xml"}
SKIP_DIRS = {"__pycache__", ".hypothesis", "install", "log", ".git", ".venv"}

SECTION = r"\d+(?:\.\d+)*"
# "DESIGN.md §2", "DESIGN.md §2–3", "DESIGN.md §2 and §4", "DESIGN.md §1, §2", "DESIGN.md section 2".
CITATION = re.compile(
    rf"DESIGN\.md,?\s*(?:§\s*|sections?\s+)(?P<first>{SECTION})"
    rf"(?P<rest>(?:\s*(?:[–—-]|,|and|or|to)\s*(?:§\s*|sections?\s+)?{SECTION})*)"
)
NUMBER = re.compile(SECTION)
HEADING = re.compile(r"^(#{1,6})\s+(.*?)\s*#*\s*$")
NUMBERED = re.compile(rf"^({SECTION})[.)]?\s")
LINK = re.compile(r"(?<!!)\[[^\]]*\]\(([^)\s]+)(?:\s+\"[^\"]*\")?\)|!\[[^\]]*\]\(([^)\s]+)\)")
EXTERNAL = re.compile(r"^[a-z][a-z0-9+.-]*:", re.IGNORECASE)  # http:, https:, mailto:, ...


def markdown_headings(path: Path) -> list[str]:
    """The headings of a Markdown file, outside fenced code blocks."""
    headings, fenced = [], False
    for line in path.read_text(encoding="utf-8").splitlines():
        if line.lstrip().startswith(("```", "~~~")):
            fenced = not fenced
            continue
        match = None if fenced else HEADING.match(line)
        if match:
            headings.append(match.group(2))
    return headings


def slug(heading: str) -> str:
    """GitHub's anchor for a heading: lower case, punctuation dropped, spaces to hyphens."""
    text = re.sub(r"`|\*\*|__", "", heading).strip().lower()
    text = re.sub(r"[^\w\- ]", "", text)
    return text.replace(" ", "-")


def anchors(path: Path) -> set[str]:
    seen: dict[str, int] = {}
    result = set()
    for heading in markdown_headings(path):
        base = slug(heading)
        count = seen.get(base, 0)
        seen[base] = count + 1
        result.add(base if count == 0 else f"{base}-{count}")
    return result


def design_sections() -> set[str]:
    """Section numbers of docs/DESIGN.md: "## 4. The model" gives "4" ("### 4.2 ..." gives "4.2")."""
    sections = set()
    for heading in markdown_headings(DESIGN):
        match = NUMBERED.match(heading)
        if match:
            sections.add(match.group(1))
    return sections


def citing_files() -> list[Path]:
    files = [path for path in CITING_FILES if path.is_file()]
    for root in CITING_ROOTS:
        for path in sorted(root.rglob("*")):
            relative = path.relative_to(root)
            if any(part in SKIP_DIRS or part.startswith("build") for part in relative.parts[:-1]):
                continue
            if path.is_file() and path.suffix in SUFFIXES and path != Path(__file__).resolve():
                files.append(path)
    return files


def citations() -> list[tuple[str, int, str, str]]:
    """(file, line, section, the citation's text) of every DESIGN.md section citation."""
    found = []
    for path in citing_files():
        try:
            text = path.read_text(encoding="utf-8")
        except (UnicodeDecodeError, OSError):
            continue
        where = str(path.relative_to(REPO))
        found.extend((where, line, number, cited) for line, number, cited in parse_citations(text))
    return found


def parse_citations(text: str) -> list[tuple[int, str, str]]:
    """(line, section, the citation's text) of each section a text cites; a range gives each section in it."""
    found = []
    for match in CITATION.finditer(text):
        line = text.count("\n", 0, match.start()) + 1
        numbers = [match.group("first"), *NUMBER.findall(match.group("rest"))]
        ranged = re.search(r"[–—-]|\bto\b", match.group("rest"))
        if ranged and len(numbers) == 2 and numbers[0].isdigit() and numbers[1].isdigit():
            numbers = [str(n) for n in range(int(numbers[0]), int(numbers[1]) + 1)]
        found.extend((line, number, match.group(0)) for number in numbers)
    return found


def relative_links(path: Path) -> list[tuple[int, str]]:
    links, fenced = [], False
    for number, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1):
        if line.lstrip().startswith(("```", "~~~")):
            fenced = not fenced
            continue
        if fenced:
            continue
        line = re.sub(r"`[^`]*`", "", line)  # inline code is not a link
        for match in LINK.finditer(line):
            target = match.group(1) or match.group(2)
            if not EXTERNAL.match(target):
                links.append((number, target))
    return links


def test_design_has_the_sections_the_code_cites_and_says_it_is_that_document():
    assert DESIGN.is_file(), "docs/DESIGN.md is missing"
    assert {str(n) for n in range(1, 8)} <= design_sections()
    opening = " ".join(DESIGN.read_text(encoding="utf-8").splitlines()[:6])
    assert '"DESIGN.md §N"' in opening, "DESIGN.md's first lines must say it is the document the code cites"


@pytest.mark.parametrize(
    ("text", "sections"),
    [
        ("angles (DESIGN.md §2).", ["2"]),
        ("DESIGN.md §2–3", ["2", "3"]),
        ("DESIGN.md §2 and §4", ["2", "4"]),
        ("(DESIGN.md §1 and §4 name it", ["1", "4"]),
        ("tendon_5 (DESIGN.md section 2); one", ["2"]),
        ("DESIGN.md §4, paper §III.A", ["4"]),
        ("as DESIGN.md states", []),
    ],
)
def test_the_citation_pattern(text: str, sections: list[str]):
    assert [number for _, number, _ in parse_citations(text)] == sections


def test_the_citations_are_found():
    found = citations()
    assert len(found) >= 20, f"only {len(found)} citations found: has the citation pattern changed?"


def test_every_cited_section_exists():
    sections = design_sections()
    missing = [
        f"{where}:{line}: {text!r} cites §{number}"
        for where, line, number, text in citations()
        if number not in sections
    ]
    assert not missing, "citations of sections docs/DESIGN.md does not have:\n" + "\n".join(missing)


@pytest.mark.parametrize("doc", sorted(DOCS.glob("*.md")), ids=lambda path: path.name)
def test_every_relative_link_in_the_docs_resolves(doc: Path):
    broken = []
    for line, target in relative_links(doc):
        file_part, _, anchor = target.partition("#")
        resolved = (doc.parent / file_part).resolve() if file_part else doc
        if not resolved.exists():
            broken.append(f"{doc.name}:{line}: {target} ({resolved} does not exist)")
        elif anchor and resolved.suffix == ".md" and anchor not in anchors(resolved):
            broken.append(f"{doc.name}:{line}: {target} (no heading #{anchor} in {resolved.name})")
    assert not broken, "broken links:\n" + "\n".join(broken)


def test_the_docs_index_links_every_package_readme_and_the_protocol():
    index = DOCS / "README.md"
    linked = {(index.parent / target.partition("#")[0]).resolve() for _, target in relative_links(index)}
    readmes = sorted((REPO / "ros_ws" / "src").glob("*/README.md"))
    expected = [*readmes, REPO / "ros_ws" / "src" / "wrist_driver" / "PROTOCOL.md", DESIGN]
    missing = [str(path.relative_to(REPO)) for path in expected if path.resolve() not in linked]
    assert not missing, f"docs/README.md does not link {missing}"


def test_the_top_level_readme_points_at_the_docs():
    assert re.search(r"\]\(docs/(README\.md|DESIGN\.md)?\)", (REPO / "README.md").read_text(encoding="utf-8"))
