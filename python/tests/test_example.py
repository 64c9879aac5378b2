"""The CEGIS example reaches a certified model, whose certificate audits."""

import pathlib
import subprocess
import sys

import clfcert
from conftest import repo


def test_the_cegis_example_ends_certified(tmp_path):
    out = subprocess.run(
        [sys.executable, str(repo("python/examples/cegis.py")), "--out", str(tmp_path)],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert out.returncode == 0, out.stdout + out.stderr
    assert "certified" in out.stdout.splitlines()[-1]
    model = clfcert.load_model(tmp_path / "cegis.json")
    car = clfcert.Vehicle.from_file(repo("certificates/paper_car.toml"))
    a = clfcert.audit(tmp_path / "cegis.cert.json", model, car)
    assert a.valid and a.claim_holds and a.claim == "invariance"
    # It really learned: the first round was refuted.
    assert "round 0: refuted" in out.stdout
