"""MkDocs hooks of the docs site (mkdocs.yml).

The FMU folders' READMEs and the changelog live beside what they describe; the site shows
them through small pages (docs/fmus/<block>.md, docs/changelog.md) holding one line,
`--8<-- "fmus/<block>/README.md"`, which is replaced here by that file. Links are kept as
they read on GitHub and pointed at the site's pages: from docs/, `../fmus/<block>/README.md`
becomes `fmus/<block>.md`; between two included READMEs, `../<block>/README.md` becomes
`<block>.md`."""
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
INCLUDE = re.compile(r'^--8<-- "([^"]+)"\s*$', re.M)
FMU_README_FROM_DOCS = re.compile(r"\]\(\.\./fmus/(\w+)/README\.md")
FMUS_README_FROM_DOCS = re.compile(r"\]\(\.\./fmus/README\.md")
SIBLING_README = re.compile(r"\]\(\.\./(\w+)/README\.md")


def _included(match: re.Match) -> str:
    return (ROOT / match.group(1)).read_text()


def on_page_markdown(markdown, page, **_kwargs):
    markdown = INCLUDE.sub(_included, markdown)
    if page.file.src_uri.startswith("fmus/"):
        return SIBLING_README.sub(r"](\1.md", markdown)
    markdown = FMU_README_FROM_DOCS.sub(r"](fmus/\1.md", markdown)
    return FMUS_README_FROM_DOCS.sub(r"](fmus/layout.md", markdown)
