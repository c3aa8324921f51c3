"""Sphinx configuration of the fricsym book (``python -m fricsym book --out DIR``).

``fricsym.book`` lays out the sources (these pages, the executed notebooks, the generated
formula and API references) in a staging folder and builds them with this configuration.
The site works offline: MathJax is bundled (sphinx-mathjax-offline), the book theme
(sphinx-book-theme, on the PyData theme) ships its fonts and icons in ``_static``, and the
notebooks are rendered from their stored outputs, never re-executed.
"""
project = "fricsym"
author = "fricsym contributors"
copyright = "fricsym contributors; thesis by Cs. Budai (BME, 2017)"

extensions = [
    "myst_nb",
    "sphinx.ext.autodoc",
    "sphinx.ext.napoleon",
    "sphinx.ext.mathjax",
    "sphinx-mathjax-offline",
]

# the notebooks are committed (or produced by the main job) with their outputs
nb_execution_mode = "off"
nb_merge_streams = True
myst_enable_extensions = ["dollarmath", "amsmath"]
myst_heading_anchors = 3

# the bundled MathJax 3 (sphinx-mathjax-offline copies it into _static/mathjax)
mathjax_path = "mathjax/tex-chtml.js"

# each object once, in the module that defines it (packages re-export through __all__)
autodoc_default_options = {"members": True, "undoc-members": False, "ignore-module-all": True}
autodoc_member_order = "bysource"
autodoc_typehints = "description"
napoleon_numpy_docstring = True
napoleon_google_docstring = False
napoleon_use_ivar = True  # "Attributes" as fields: no second description of dataclass fields

# a side navigation by chapter (the index's toctree captions), a page outline on the right, search
html_theme = "sphinx_book_theme"
html_theme_options = {
    "home_page_in_toc": True,
    "show_navbar_depth": 1,
    "show_toc_level": 2,
    "use_download_button": False,  # the download menu links to the sources, which the book does not copy
    "use_fullscreen_button": False,
    "navigation_with_keys": False,
    "extra_footer": "",
}
html_title = "fricsym — friction in sampled position loops"
html_show_sourcelink = False
html_show_sphinx = False  # the footer links to the web; the book stays offline
html_copy_source = False

exclude_patterns = ["_build", ".doctrees", "**.ipynb_checkpoints"]
# docstrings are numpy style and partly plain text: their markup warnings are not the book's errors
suppress_warnings = ["myst.header", "docutils", "autodoc", "ref.python", "misc.highlighting_failure"]


# Docstrings write |x| for absolute values; reStructuredText would read it as a substitution
# reference (rendered as an error). Escape bars outside literals, roles and table lines.
import re  # noqa: E402

_LITERAL = re.compile(r"(``.*?``|`[^`]*`)")


def _escape_bars(app, what, name, obj, options, lines):
    for i, line in enumerate(lines):
        bare = line.strip()
        table_line = bare.startswith("|") and bare.endswith("|") and len(bare) > 1 and bare.count("|") > 2
        if "|" not in line or bare.startswith("+") or table_line:
            continue
        parts = _LITERAL.split(line)
        lines[i] = "".join(p if k % 2 else p.replace("|", r"\|") for k, p in enumerate(parts))


def _split_attributes(app, what, name, obj, options, lines):
    from fricsym.book import split_shared_attributes

    split_shared_attributes(lines)


def setup(app):
    app.connect("autodoc-process-docstring", _escape_bars)
    # before napoleon (priority 500) turns the Attributes into :ivar: fields
    app.connect("autodoc-process-docstring", _split_attributes, priority=400)
