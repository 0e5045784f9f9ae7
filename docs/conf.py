"""Sphinx configuration: Markdown pages (MyST) and an API reference from the docstrings."""

project = "sb3-hgat"
author = "the sb3-hgat developers"
extensions = ["myst_parser", "sphinx.ext.autodoc", "sphinx.ext.napoleon", "sphinx.ext.viewcode"]
source_suffix = {".md": "markdown"}
exclude_patterns = ["_build", "examples/README.md"]
html_theme = "alabaster"
autodoc_member_order = "bysource"
autodoc_default_options = {"members": True, "show-inheritance": True}
autodoc_typehints = "description"
# links to files outside docs/ (benchmarks/results/, the code) are not Sphinx documents; the test
# tests/test_docs.py checks that every relative link of every page points at a file that exists
suppress_warnings = ["myst.xref_missing"]
nitpicky = False
