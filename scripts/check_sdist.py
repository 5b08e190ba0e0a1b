"""Checks that a source distribution holds what `pip install` needs to build it: the
workspace manifests, both crates' sources, the Python package and the licences."""

import sys
import tarfile

REQUIRED = [
    "pyproject.toml",
    "PKG-INFO",
    "Cargo.toml",
    "Cargo.lock",
    "LICENSE-MIT",
    "LICENSE-APACHE",
    "src/lib.rs",
    "python/Cargo.toml",
    "python/src/lib.rs",
    "python/robodyn/__init__.py",
    "python/robodyn/_robodyn.pyi",
    "python/robodyn/py.typed",
]


def main(path: str) -> int:
    with tarfile.open(path) as tar:
        names = {n.split("/", 1)[1] for n in tar.getnames() if "/" in n}
    missing = [r for r in REQUIRED if r not in names]
    for m in missing:
        print(f"error: {path} lacks {m}", file=sys.stderr)
    if not missing:
        print(f"{path}: {len(names)} files, the workspace and the Python package")
    return 1 if missing else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1]))
