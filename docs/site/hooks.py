"""MkDocs hook: pages may link to files elsewhere in the repository (results.md shows benchmarks/results/*.png).

Such a link, relative to its page, is resolved in the repository; where the file exists it is copied into the
site under repo/ and the link rewritten to it; where it does not, the link is left alone and MkDocs's strict
build fails on it as on any broken link.
"""
from __future__ import annotations

import posixpath
import re
from pathlib import Path

from mkdocs.structure.files import File, InclusionLevel

LINK = re.compile(r"(\]\()([^)\s#]+)([^)]*\))")
PREFIX = "repo"


def _outside(docs: Path, page_src: str, target: str):
    """The repository file `target` (relative to the page) names, where it lies outside the docs folder."""
    if "://" in target or target.startswith(("/", "mailto:")):
        return None
    path = (docs / posixpath.dirname(page_src) / target).resolve()
    root = docs.parent
    if docs in path.parents or not path.is_file() or root not in path.parents:
        return None
    return path.relative_to(root).as_posix()


def on_files(files, config):
    docs = Path(config["docs_dir"]).resolve()
    for f in list(files.documentation_pages()):
        text = Path(f.abs_src_path).read_text(encoding="utf-8")
        for _, target, _ in LINK.findall(text):
            rel = _outside(docs, f.src_uri, target)
            if rel and files.get_file_from_path(f"{PREFIX}/{rel}") is None:
                extra = File.generated(config, f"{PREFIX}/{rel}", abs_src_path=str(docs.parent / rel))
                extra.inclusion = InclusionLevel.NOT_IN_NAV      # a page of its own only where linked to
                files.append(extra)
    return files


def on_page_markdown(markdown, page, config, files):
    docs = Path(config["docs_dir"]).resolve()

    def swap(m):
        rel = _outside(docs, page.file.src_uri, m.group(2))
        if rel is None:
            return m.group(0)
        up = "../" * page.file.src_uri.count("/")
        return f"{m.group(1)}{up}{PREFIX}/{rel}{m.group(3)}"
    return LINK.sub(swap, markdown)
