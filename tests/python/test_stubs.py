"""The type stubs of the compiled module (python/robodyn/_robodyn.pyi) and its docstrings."""

import ast
import inspect
import subprocess
import sys
from pathlib import Path

import pytest

from robodyn import _robodyn

ROOT = Path(__file__).resolve().parents[2]
STUB = ROOT / "python" / "robodyn" / "_robodyn.pyi"
ALLOWLIST = ROOT / "python" / "stubtest-allowlist.txt"

# Public class members whose Rust getter has no `///` doc comment yet (the stub documents
# them). Shrink this set as the bindings gain docs; it must not grow.
KNOWN_UNDOCUMENTED = {
    *(
        f"DHLink.{name}"
        for name in (
            "a", "alpha", "d", "theta", "offset", "joint", "mass", "com", "inertia",
            "motor_inertia", "gear_ratio", "qlim", "name", "B", "Tc",
        )
    ),
    "Robot.name",
    *(f"SimulationResult.{name}" for name in ("t", "q", "qd", "qdd", "tau")),
}


def public_classes():
    return [(name, obj) for name, obj in vars(_robodyn).items() if not name.startswith("_") and inspect.isclass(obj)]


def test_stubtest_passes():
    pytest.importorskip("mypy")
    cmd = [sys.executable, "-m", "mypy.stubtest", "robodyn._robodyn"]
    if ALLOWLIST.exists():
        cmd += ["--allowlist", str(ALLOWLIST)]
    proc = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, f"{' '.join(cmd)} failed:\n{proc.stdout}\n{proc.stderr}"


def test_public_names_have_docstrings():
    names = [name for name in dir(_robodyn) if not name.startswith("_")]
    assert names, "the compiled module exports no public names"
    missing = [name for name in names if not (getattr(_robodyn, name).__doc__ or "").strip()]
    assert not missing, f"public names of robodyn._robodyn without a docstring: {missing}"


def test_public_members_have_docstrings():
    missing = set()
    for cname, cls in public_classes():
        for name, member in vars(cls).items():
            if not name.startswith("_") and not (getattr(member, "__doc__", None) or "").strip():
                missing.add(f"{cname}.{name}")
    new = sorted(missing - KNOWN_UNDOCUMENTED)
    assert not new, f"class members without a docstring (add a /// doc comment in python/src): {new}"


def test_stub_has_a_docstring_everywhere():
    tree = ast.parse(STUB.read_text(encoding="utf-8"))
    documented: dict[str, bool] = {}

    def visit(body, prefix=""):
        for node in body:
            if isinstance(node, (ast.ClassDef, ast.FunctionDef)):
                key = prefix + node.name
                # An overloaded function needs the docstring on one of its overloads.
                documented[key] = documented.get(key, False) or ast.get_docstring(node) is not None
                if isinstance(node, ast.ClassDef):
                    visit(node.body, key + ".")

    visit(tree.body)
    missing = sorted(k for k, ok in documented.items() if not ok)
    assert not missing, f"stub definitions without a docstring: {missing}"
    # Every runtime class and public member appears in the stub.
    for cname, cls in public_classes():
        assert cname in documented, f"{cname} is missing from the stub"
        for name in vars(cls):
            if not name.startswith("__"):
                assert f"{cname}.{name}" in documented, f"{cname}.{name} is missing from the stub"
