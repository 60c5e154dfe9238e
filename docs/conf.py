"""Sphinx configuration of the momaslope site (``make docs``: ``sphinx-build -W --keep-going -n``)."""

from __future__ import annotations

import os
import sys
from pathlib import Path

DOCS = Path(__file__).resolve().parent
ROOT = DOCS.parent
sys.path.insert(0, str(DOCS / "_ext"))

import momaslope  # noqa: E402  (the package under documentation, installed in the venv)

project = "momaslope"
author = "momaslope maintainers"
copyright = "momaslope maintainers"
release = version = momaslope.__version__

extensions = [
    "myst_parser",
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.mathjax",
    "numpydoc",
    "sphinx_click",
    "sphinx_gallery.gen_gallery",
    "momaslope_docs",  # docs/_ext: schema tables, metrics keys, output files, tables from JSON files
]

# Quotes and ellipses, not dashes: "--no-meshes" in the CLI's help must stay two hyphens.
smartquotes_action = "qe"
source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
root_doc = "index"
exclude_patterns = [
    "_build",
    "auto_examples/*.ipynb",
    "auto_examples/*.py",
    "auto_examples/*.zip",
    "auto_examples/*.json",
    "auto_examples/*.codeobj.json",
    "**/sg_execution_times.rst",
]
templates_path = ["_templates"]


def _submodules() -> dict[str, list[str]]:
    """{package: its public modules and subpackages} (a package's ``__all__`` lists names, not its modules)."""
    import pkgutil
    found: dict[str, list[str]] = {}

    def walk(package: str, path):
        found[package] = []
        for info in pkgutil.iter_modules(path):
            if info.name.startswith("_") or info.name == "data":
                continue
            name = f"{package}.{info.name}"
            found[package].append(name)
            if info.ispkg:
                walk(name, [str(Path(path[0]) / info.name)])
    walk("momaslope", momaslope.__path__)
    return found


# the module pages: every package's modules, and the names documented on the public API page left out
autosummary_context = {"public": list(momaslope.__all__), "submodules": _submodules()}
momaslope_repo_root = str(ROOT)

# -- MyST --------------------------------------------------------------------------------------------------
myst_enable_extensions = ["colon_fence", "deflist", "dollarmath", "amsmath", "attrs_inline"]
myst_heading_anchors = 3

# -- autodoc / autosummary / numpydoc -----------------------------------------------------------------------
autosummary_generate = True
autosummary_ignore_module_all = False  # the API page lists momaslope.__all__
autodoc_default_options = {"members": True, "member-order": "bysource"}
autodoc_typehints = "signature"
numpydoc_show_class_members = False  # the class template lists the members itself
numpydoc_xref_param_type = False
numpydoc_validation_checks: set[str] = set()

# No network, so no intersphinx. References to *external* packages' types in momaslope's signatures and
# docstrings cannot resolve; ignore exactly those (never a momaslope name: those must resolve).
nitpick_ignore_regex = [
    # the Python standard library and builtins
    (r"py:.*", r"(int|float|str|bool|bytes|dict|list|tuple|set|object|type|None|callable|Callable|"
               r"Iterable|Iterator|Sequence|Mapping|Any|Optional|Union|Literal|Path|pathlib\..*|"
               r"collections\.abc\..*|typing\..*|os\..*|subprocess\..*|contextlib\..*|threading\..*|"
               r"ValueError|RuntimeError|OSError|KeyError|TypeError|LookupError|Exception|"
               r"enum\..*|dataclasses\..*|numbers\..*|Enum|StrEnum|IntEnum)"),
    # NumPy and SciPy
    (r"py:.*", r"(np|numpy|scipy)(\..*)?|ndarray|ArrayLike|NDArray"),
    # pydantic (Scenario is a pydantic model), Pinocchio, MuJoCo, Dask/distributed, click, matplotlib
    (r"py:.*", r"(pydantic|annotated_types|pinocchio|pin|mujoco|distributed|dask|click|matplotlib|gymnasium)(\..*)?"),
    (r"py:.*", r"(BaseModel|ConfigDict|FieldInfo|Client|LocalCluster|Figure|Axes)"),
]
nitpicky = True

# -- sphinx-click ---------------------------------------------------------------------------------------------
# (the CLI page uses ``.. click:: momaslope.cli:cli``; importing momaslope.cli registers every command)

# -- sphinx-gallery -----------------------------------------------------------------------------------------------
#: Where the examples write their run folders during the build (the examples read it; standalone they use runs/).
GALLERY_RUNS = DOCS / "_build" / "gallery-runs"
#: Files the examples produce for the site (the animation): copied into the built HTML as they are.
GALLERY_EXTRA = DOCS / "_build" / "gallery-extra"
GALLERY_RUNS.mkdir(parents=True, exist_ok=True)
GALLERY_EXTRA.mkdir(parents=True, exist_ok=True)
os.environ["MOMASLOPE_GALLERY_RUNS"] = str(GALLERY_RUNS)
os.environ["MOMASLOPE_GALLERY_EXTRA"] = str(GALLERY_EXTRA)
html_extra_path = [str(GALLERY_EXTRA)]

sphinx_gallery_conf = {
    "examples_dirs": str(ROOT / "examples"),
    "gallery_dirs": "auto_examples",
    "filename_pattern": r"/plot_",          # every example runs at build time
    "ignore_pattern": r"/_",
    "abort_on_example_error": False,         # run all of them, then
    "only_warn_on_example_error": False,     # fail the build if any raised
    "within_subsection_order": "FileNameSortKey",
    "download_all_examples": False,
    "remove_config_comments": True,
    "min_reported_time": 0,
    "show_memory": False,
    "capture_repr": (),
    "matplotlib_animations": False,
    "image_scrapers": ("matplotlib",),
    "reset_modules": ("matplotlib",),
    "write_computation_times": True,
}

# -- HTML -----------------------------------------------------------------------------------------------------------
html_theme = "furo"
html_title = f"momaslope {release}"
html_static_path = ["_static"]
html_css_files = ["momaslope.css"]
html_show_sourcelink = False
html_theme_options = {"navigation_with_keys": True}
