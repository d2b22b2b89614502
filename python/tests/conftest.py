"""Shared fixtures: the repository's scenes and the `fair` command built beside this
package (target/release/fair, or $FAIR_BIN)."""

import json
import os
import pathlib
import subprocess

import pytest

REPO = pathlib.Path(__file__).resolve().parents[2]
SCENES = REPO / "scenes"
# The bundled scenes fairing and hole filling are compared on.
FAIR_SCENES = ["noisy-sphere-4.obj", "noisy-torus-64x32.obj", "sphere-cap-4.obj"]
FILL_SCENES = ["torus-hole-64x32.obj", "sphere-cap-4.obj"]


def fair_bin() -> pathlib.Path:
    path = pathlib.Path(os.environ.get("FAIR_BIN", REPO / "target" / "release" / "fair"))
    if not path.exists():
        pytest.fail(f"{path} not found: build it with `cargo build --release` or set FAIR_BIN")
    return path


def run_cli(*args, check=True):
    """Run `fair ARGS…`; returns the CompletedProcess (stdout and stderr as text)."""
    result = subprocess.run([str(fair_bin()), *map(str, args)], capture_output=True, text=True)
    if check and result.returncode != 0:
        raise AssertionError(f"fair {' '.join(map(str, args))} failed:\n{result.stderr}")
    return result


def cli_json(*args):
    """`fair ARGS… --json -q`, parsed."""
    return json.loads(run_cli(*args, "--json", "-q").stdout)


@pytest.fixture
def scene():
    """The path of a bundled scene by name."""
    return lambda name: SCENES / name
