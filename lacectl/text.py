"""Strings from files, escaped for what lacectl writes them into: a page's <script> and its HTML, Markdown,
matplotlib's text, and the terminal. A name or a failure text from a file someone sent (a demonstration's
policy name, a trajectory's move names) is data wherever it goes: it shows as written and can neither run nor
change the markup around it (docs/security.md). One escaper per context, here, so every writer escapes alike.
"""
from __future__ import annotations

import html
import json
import re

# a JSON text inside <script> must not hold '</script', '<!--' or '-->', which the HTML parser acts on
# before JavaScript sees them, nor a raw U+2028 / U+2029; escaped as \uXXXX they are the same JSON value
_SCRIPT_UNSAFE = {"<": "\\u003c", ">": "\\u003e", "&": "\\u0026", "\u2028": "\\u2028", "\u2029": "\\u2029"}
# line breaks end a Markdown table row or list item: every one a str.splitlines() knows
_LINE_BREAKS = re.compile(r"\r\n|[\n\r\v\f\x1c\x1d\x1e\x85\u2028\u2029]")
# Markdown's inline syntax (emphasis, code, links, a backslash itself) and the HTML a renderer passes through
_MD_PUNCT = re.compile(r"([\\`*_\[\]~])")


def script_json(value) -> str:
    """`value` as JSON that can stand inside an HTML <script> element: the same JSON, with <, >, &, U+2028 and
    U+2029 as \\u escapes, so no string in it can close the element, open a comment or break the script."""
    return re.sub("[<>&\u2028\u2029]", lambda m: _SCRIPT_UNSAFE[m.group()], json.dumps(value))


def html_text(text) -> str:
    """`text` as HTML character data or a quoted attribute value: &, <, >, " and ' as character references."""
    return html.escape(str(text), quote=True)


def md_text(text) -> str:
    """`text` as one line of literal Markdown text (a list item, a heading's words): line breaks become spaces,
    Markdown's inline syntax is backslash-escaped and HTML is written as character references."""
    one_line = _LINE_BREAKS.sub(" ", str(text))
    return _MD_PUNCT.sub(r"\\\1", html.escape(one_line, quote=False))


def md_cell(text) -> str:
    """`text` as the literal content of one Markdown table cell: md_text, and a '|' (as in |Lk|) escaped too."""
    return md_text(text).replace("|", "\\|")


def plot_text(text) -> str:
    """`text` as a matplotlib label or title that shows as written: each '$' escaped, so mathtext never parses it
    (an unbalanced or unknown command between two '$' would otherwise fail the whole figure)."""
    return str(text).replace("$", "\\$")


def console_text(text) -> str:
    """`text` for the terminal: every character that is not printable (escape sequences, carriage returns,
    line breaks, bidirectional overrides) as its Python escape, so a name cannot recolour, clear or rewrite
    what lacectl prints."""
    return "".join(c if c.isprintable() else repr(c)[1:-1] for c in str(text))
