"""Fixtures: the repository's shipped models, vehicles and paths, and the clfcert binary
(built by `cargo build --release`; CLFCERT_BIN overrides)."""

import os
import pathlib
import subprocess

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]


def repo(p: str) -> pathlib.Path:
    return ROOT / p


@pytest.fixture(scope="session")
def clfcert_bin() -> pathlib.Path:
    b = pathlib.Path(os.environ.get("CLFCERT_BIN", ROOT / "target" / "release" / "clfcert"))
    if not b.exists():
        pytest.fail(f"the clfcert binary is needed for the comparisons: {b} (cargo build --release)")
    return b


def run_cli(binary, *args, stdin=None):
    return subprocess.run(
        [str(binary), *map(str, args)], input=stdin, capture_output=True, text=True, check=False
    )


@pytest.fixture(scope="session")
def m6():
    import clfcert

    return clfcert.load_model(repo("certificates/paper_car_2x6.json"))


@pytest.fixture(scope="session")
def car():
    import clfcert

    return clfcert.Vehicle.from_file(repo("certificates/paper_car.toml"))
