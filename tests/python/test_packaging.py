"""The installed package: version on the command line, the extension built for the stable ABI."""

import importlib.metadata
import subprocess
import sys

import robodyn
import robodyn._robodyn
from robodyn import cli


def test_version_option_prints_the_package_version(capsys):
    try:
        cli.main(["--version"])
    except SystemExit as e:
        assert e.code == 0
    out = capsys.readouterr().out.strip()
    assert out == f"robodyn {importlib.metadata.version('robodyn')}"
    assert robodyn.__version__ == importlib.metadata.version("robodyn")


def test_version_option_of_the_module_entry_point():
    out = subprocess.run([sys.executable, "-m", "robodyn", "--version"], capture_output=True, text=True, check=True, timeout=120)
    assert out.stdout.strip() == f"robodyn {robodyn.__version__}"


def test_extension_module_uses_the_stable_abi():
    # One wheel for every CPython from 3.10 on: the module is named for the stable ABI
    # (*.abi3.so), not for one interpreter (*.cpython-311-*.so).
    path = robodyn._robodyn.__file__
    assert ".abi3." in path, path
