"""Sphinx configuration of the diffdrive documentation site (``make docs``).

Why Sphinx: the API reference must come from the *runtime* docstrings of the
compiled extension (pyo3 sets ``__doc__`` and ``__text_signature__``), and Sphinx's
autodoc imports the installed package and reads exactly those; MkDocs' mkdocstrings
reads source files statically, which for a compiled module means the stubs, not what
``help()`` shows. The guide pages are Markdown (myst-parser), and their code runs when
the site builds through matplotlib's own ``plot`` directive, which executes each block
and embeds the figures it draws — no Jupyter kernel needed, so the build stays fast.
Every warning fails the build (``-W --keep-going -n`` in the Makefile).

Two pages are written on other branches and may be absent: ``distributed.md`` (Dask
rollouts) and the benchmark workloads page ``crates/core/doc/benchmarks.md``; each is
added to the table of contents only when its file exists, so the build never fails
for want of them.
"""

from __future__ import annotations

import re
from pathlib import Path

import diffdrive
from sphinx.ext.napoleon import Config as NapoleonConfig
from sphinx.ext.napoleon.docstring import GoogleDocstring

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent

project = "diffdrive"
author = "the diffdrive developers"
copyright = "the diffdrive developers"
release = diffdrive.__version__
version = release

extensions = [
    "myst_parser",
    "sphinx.ext.autodoc",
    "matplotlib.sphinxext.plot_directive",
]

source_suffix = {".md": "markdown"}
root_doc = "index"
exclude_patterns = ["_build", "README.md", "tests"]
html_theme = "furo"
html_title = f"diffdrive {release}"
html_static_path: list[str] = []

myst_enable_extensions = ["dollarmath", "colon_fence"]
myst_heading_anchors = 3

# autodoc: the runtime docstrings of the installed package, members in source order.
autodoc_default_options = {
    "members": True,
    "undoc-members": False,
    "show-inheritance": True,
    "member-order": "bysource",
}
autodoc_typehints = "signature"
autodoc_preserve_defaults = True
# The docstrings are written for help() first: Google-style sections (Args:,
# Returns:, Raises:) in functions and classes, which napoleon turns into fields, and
# one-line "what it is, unit" texts on properties and constants, which napoleon would
# misread as "type: description" — so napoleon runs on the former only (see
# _docstring below), and plain-text |x| (an absolute value) is escaped for rST.
NAPOLEON = NapoleonConfig(napoleon_google_docstring=True, napoleon_numpy_docstring=False)
# No intersphinx (the build must not need the network): names from other packages
# are not cross-referenced.
nitpick_ignore_regex = [
    (r"py:.*", r"(numpy|matplotlib|os|pathlib|collections\.abc|typing|control)(\..*)?"),
    (r"py:.*", r"(ArrayLike|NDArray|Array|Figure|SubFigure|Axes|Path|Callable|Sequence)"),
]

# matplotlib's plot directive: run each guide block, embed a PNG, show the source.
plot_include_source = True
plot_html_show_source_link = False
plot_html_show_formats = False
plot_formats = [("png", 110)]
plot_rcparams = {"figure.figsize": (7.0, 4.0), "savefig.bbox": "tight"}
plot_apply_rcparams = True
plot_working_directory = str(HERE)

# Optional pages written elsewhere: added to the toctree only when present.
OPTIONAL_PAGES = {
    "distributed": HERE / "distributed.md",
    "benchmarks": ROOT / "crates" / "core" / "doc" / "benchmarks.md",
}


def _present_optional_pages() -> list[str]:
    return [name for name, path in OPTIONAL_PAGES.items() if path.exists()]


if not (ROOT / "crates" / "core" / "doc" / "benchmarks.md").exists():
    exclude_patterns.append("benchmarks.md")


# rustdoc intra-doc links (`[x](crate::module::Item)`) in the pages shared with the
# crate become links into the rustdoc copied under the site (rustdoc/).
_RUSTDOC_LINK = re.compile(r"\[([^\]]+)\]\(crate::([A-Za-z0-9_:]+)\)")


def _rustdoc_link(match: re.Match[str]) -> str:
    text, path = match.group(1), match.group(2).split("::")
    # Modules are lower case; the first capitalised segment is the item.
    modules = [p for p in path if p[:1].islower()]
    rest = path[len(modules):]
    base = "rustdoc/diffdrive_core/" + "".join(m + "/" for m in modules)
    if not rest:
        target = base + "index.html"
    else:
        target = base + f"struct.{rest[0]}.html"
        if len(rest) > 1:
            target += f"#method.{rest[1]}"
    return f'<a href="{target}">{text.strip("`")}</a>'


def _rewrite(text: str) -> str:
    return _RUSTDOC_LINK.sub(_rustdoc_link, text)


def _include_read(app, relative_path, parent_docname, content):  # type: ignore[no-untyped-def]
    content[0] = _rewrite(content[0])


def _source_read(app, docname, source):  # type: ignore[no-untyped-def]
    if docname == "index":
        extra = "\n".join(_present_optional_pages())
        source[0] = source[0].replace("<!-- optional pages -->", extra)
    source[0] = _plot_blocks(docname, _rewrite(source[0]))


_ABS = re.compile(r"(?<![`\\|])\|([^|`\n]+)\|(?![`|])")


def _docstring(app, what, name, obj, options, lines):  # type: ignore[no-untyped-def]
    text = "\n".join(lines)
    # Outside ``code``, |x| is an absolute value, not an rST substitution.
    parts = re.split(r"(``[^`]*``)", text)
    text = "".join(p if p.startswith("``") else _ABS.sub(r"\\|\1\\|", p) for p in parts)
    lines[:] = text.split("\n")
    if what not in ("attribute", "data", "property"):
        lines[:] = GoogleDocstring(lines, NAPOLEON, app, what, name, obj, options).lines()


# The guide pages write ```{plot} blocks in Markdown; matplotlib's plot directive
# inserts reST into the document, which only the reST parser supports, so each block
# is handed to it as an eval-rst block.
_PLOT = re.compile(r"^```\{plot\}\n((?::[^\n]*\n)*)(.*?)^```$", re.S | re.M)


def _plot_blocks(docname: str, text: str) -> str:
    # Each eval-rst block is parsed on its own, so the directive's per-document
    # counter would name every figure "<page>-1": name them here instead.
    count = 0

    def block(match: re.Match[str]) -> str:
        nonlocal count
        count += 1
        prefix = f"{docname.replace('/', '-')}-{count}"
        options = "".join(f"   {line}\n" for line in match.group(1).splitlines())
        options += f"   :filename-prefix: {prefix}\n"
        code = "".join(f"   {line}\n" if line else "\n" for line in match.group(2).strip("\n").splitlines())
        return f"```{{eval-rst}}\n.. plot::\n{options}\n{code}```"

    return _PLOT.sub(block, text)


def setup(app):  # type: ignore[no-untyped-def]
    app.connect("autodoc-process-docstring", _docstring)
    app.connect("source-read", _source_read)
    app.connect("include-read", _include_read)
    return {"parallel_read_safe": True}
