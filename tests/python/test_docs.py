"""Every page of the documentation (docs/**/*.rst) runs: its ``.. code-block:: python`` blocks
are executed in order in one namespace per page, in a scratch directory, so that the guide
cannot drift from the library."""

import os
import re
import textwrap
from pathlib import Path

import pytest

DOCS = Path(__file__).resolve().parents[2] / "docs"
# docs/gallery/ is generated from examples/*.py by the documentation build (sphinx-gallery).
PAGES = sorted(p for p in DOCS.rglob("*.rst") if p.relative_to(DOCS).parts[0] != "gallery")
# Pages that need an optional package are skipped without it.
OPTIONAL = {"sympy", "matplotlib", "pinocchio", "roboticstoolbox", "PIL", "jax", "torch", "viser", "mujoco"}
# Of those, the ones whose pages fail instead under ROBODYN_REQUIRE_OPTIONAL=1 (scripts/test.sh).
REQUIRED_WITH_ENV = {"jax", "torch"}


def code_blocks(text: str) -> list[tuple[int, str]]:
    """(line number, code) of every ``.. code-block:: python`` block."""
    lines = text.splitlines()
    blocks = []
    i = 0
    while i < len(lines):
        if re.fullmatch(r"\s*\.\. code-block:: python\s*", lines[i]):
            indent = len(lines[i]) - len(lines[i].lstrip()) + 1
            start = i + 1
            j = start
            body = []
            while j < len(lines) and (not lines[j].strip() or len(lines[j]) - len(lines[j].lstrip()) >= indent):
                body.append(lines[j])
                j += 1
            blocks.append((start + 1, textwrap.dedent("\n".join(body))))
            i = j
        else:
            i += 1
    return blocks


def test_every_page_has_code_and_the_parser_finds_it():
    assert len(PAGES) >= 8
    guide = [p for p in PAGES if p.parent.name == "guide"]
    assert guide and all(code_blocks(p.read_text(encoding="utf-8")) for p in guide)
    sample = ".. code-block:: python\n\n    x = 1\n\n    y = x + 1\n\nText\n"
    assert code_blocks(sample) == [(2, "\nx = 1\n\ny = x + 1\n")]


@pytest.mark.parametrize("page", PAGES, ids=[str(p.relative_to(DOCS)) for p in PAGES])
def test_page_runs(page, tmp_path, monkeypatch):
    blocks = code_blocks(page.read_text(encoding="utf-8"))
    if not blocks:
        pytest.skip("no code on this page")
    # Pages that load example-robot-data's URDFs (they look for them as users would:
    # ROBODYN_URDF_DIR or the package's install prefix) need the data installed.
    if any("ROBODYN_URDF_DIR" in code for _, code in blocks):
        import robot_data

        if robot_data.robots_dir() is None:
            pytest.skip("needs example-robot-data's URDFs (pip install example-robot-data)")
        monkeypatch.setenv("ROBODYN_URDF_DIR", robot_data.robots_dir())
    monkeypatch.chdir(tmp_path)
    os.environ.setdefault("MPLBACKEND", "Agg")
    namespace: dict = {"__name__": "__docs__"}
    for line, code in blocks:
        try:
            exec(compile(code, f"{page.relative_to(DOCS)}:{line}", "exec"), namespace)
        except ImportError as e:
            # robodyn's optional modules re-raise a missing package with advice, from it.
            missing = e if isinstance(e, ModuleNotFoundError) else e.__cause__
            name = getattr(missing, "name", None)
            if isinstance(missing, ModuleNotFoundError) and name and name.split(".")[0] in OPTIONAL:
                if name.split(".")[0] in REQUIRED_WITH_ENV and os.environ.get("ROBODYN_REQUIRE_OPTIONAL", "") not in ("", "0"):
                    pytest.fail(f"needs {name}, which is required when ROBODYN_REQUIRE_OPTIONAL is set", pytrace=False)
                pytest.skip(f"needs {name}")
            raise
    try:
        import matplotlib.pyplot as plt

        plt.close("all")
    except ModuleNotFoundError:
        pass
