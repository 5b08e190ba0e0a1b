"""Checks the core crate as a dependency sees it: a plain rlib with no pyo3 in its
dependency tree, and with `default-features = false` none of the optional dependencies
(roxmltree; rayon once the `parallel` feature gates it)."""

import json
import subprocess
import sys


def cargo(*args: str) -> str:
    return subprocess.run(["cargo", *args], check=True, capture_output=True, text=True).stdout


def tree(*args: str) -> set[str]:
    out = cargo("tree", "-p", "robodyn", "-e", "normal,build", "--prefix", "none", *args)
    return {line.split()[0] for line in out.splitlines() if line.strip()}


def main() -> int:
    meta = json.loads(cargo("metadata", "--no-deps", "--format-version", "1"))
    core = next(p for p in meta["packages"] if p["name"] == "robodyn")
    lib = next(t for t in core["targets"] if "lib" in t["kind"] or "rlib" in t["kind"] or "cdylib" in t["kind"])
    errors = []
    if lib["crate_types"] != ["lib"]:
        errors.append(f"robodyn's library is built as {lib['crate_types']}, expected ['lib'] (an rlib only)")
    full = tree()
    if any(name.startswith("pyo3") or name == "numpy" for name in full):
        errors.append("pyo3 is in robodyn's dependency tree")
    optional = {"urdf": "roxmltree", "parallel": "rayon", "serde": "serde"}
    lean = tree("--no-default-features")
    for feature, crate in optional.items():
        if feature in core["features"] and crate in lean:
            errors.append(f"{crate} is built with default-features = false (feature {feature!r})")
    for e in errors:
        print("error:", e, file=sys.stderr)
    if not errors:
        print(f"robodyn: an rlib; without default features it depends on {', '.join(sorted(lean - {'robodyn'}))}")
    return 1 if errors else 0


if __name__ == "__main__":
    sys.exit(main())
