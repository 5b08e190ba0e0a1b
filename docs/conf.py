"""Sphinx configuration of the robodyn documentation (build: see README, "Documentation")."""

import os
import sys

import robodyn

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "_ext"))

project = "robodyn"
author = "the robodyn developers"
copyright = "the robodyn developers; MIT OR Apache-2.0"
version = release = robodyn.__version__

extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.napoleon",
    "sphinx.ext.mathjax",
    # MathJax from the package, copied into the built site: equations render without the network.
    "sphinx-mathjax-offline",
    "sphinx.ext.viewcode",
    "sphinx_gallery.gen_gallery",
]
napoleon_google_docstring = True
napoleon_numpy_docstring = False
napoleon_use_ivar = True
autodoc_default_options = {"members": True, "undoc-members": False}
autodoc_member_order = "bysource"
autodoc_typehints = "none"
autodoc_mock_imports: list = []
exclude_patterns = ["_build"]
html_theme = "furo"
html_title = f"robodyn {release}"
html_static_path = ["_static"]
nitpicky = False

# The examples/*.py scripts as a gallery (examples/ also holds Rust examples, which it
# leaves alone): each runs at build time, its output and figures on its page.
sphinx_gallery_conf = {
    "examples_dirs": "../examples",
    "gallery_dirs": "gallery",
    "filename_pattern": r"\.py$",
    "ignore_pattern": r"__init__\.py",
    "reset_argv": "gallery_args.reset_argv",
    "download_all_examples": False,
    "remove_config_comments": True,
    "within_subsection_order": "FileNameSortKey",
    "matplotlib_animations": False,
    "image_scrapers": ("matplotlib",),
    "capture_repr": (),
    "write_computation_times": False,
}
