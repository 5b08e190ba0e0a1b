"""Sphinx configuration of the robodyn documentation (build: see README, "Documentation")."""

import robodyn

project = "robodyn"
author = "the robodyn developers"
copyright = "the robodyn developers; MIT OR Apache-2.0"
version = release = robodyn.__version__

extensions = ["sphinx.ext.autodoc", "sphinx.ext.napoleon", "sphinx.ext.mathjax", "sphinx.ext.viewcode"]
napoleon_google_docstring = True
napoleon_numpy_docstring = False
napoleon_use_ivar = True
autodoc_default_options = {"members": True, "undoc-members": False}
autodoc_member_order = "bysource"
autodoc_typehints = "none"
autodoc_mock_imports: list = []
exclude_patterns = ["_build"]
html_theme = "alabaster"
html_static_path: list = []
nitpicky = False
