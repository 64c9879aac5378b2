"""clfcert.Monitor decides as `clfcert monitor` does on the same JSON lines."""

import json
import math

import pytest

import clfcert
from conftest import repo, run_cli

CERT = repo("crates/monitor/tests/data/circle.cert.json")
CIRCLE = repo("paths/circle.toml")


def lines():
    # Heading away from the path at 0.2 rad: hard left is accepted at first and vetoed near
    # the set's edge; now and then a jump (an Emergency, then a reset).
    out = []
    for k in range(200):
        d = 0.0009933 * k + (0.2 if k % 53 == 52 else 0.0)
        u = 0.785 if k % 2 == 0 else 0.0749
        req = {"d": d, "theta": 0.2, "speed": 0.5, "kappa": 0.25, "t": 0.01 * k, "err_d": 0.001, "u": u}
        if k % 17 == 16:
            req["steer"] = 0.06
            req["err_steer"] = 0.01
        out.append(req)
        if k % 53 == 52:
            out.append({"reset": True})
    return out


def test_the_monitor_object_decides_as_the_cli(clfcert_bin, m6, car):
    reqs = lines()
    stdin = "\n".join(json.dumps(r) for r in reqs) + "\n"
    out = run_cli(clfcert_bin, "monitor", "--certificate", CERT, "--model", repo("certificates/paper_car_2x6.json"), "--vehicle", repo("certificates/paper_car.toml"), "--path", CIRCLE, stdin=stdin)
    assert out.returncode == 0, out.stderr
    answers = [json.loads(l) for l in out.stdout.splitlines()]
    mon = clfcert.Monitor(CERT, m6, car, CIRCLE)
    seen = set()
    for req, ans in zip(reqs, answers, strict=True):
        if req.get("reset"):
            mon.reset()
            assert ans["reset"] is True
            continue
        kw = {k: req[k] for k in ("err_d", "steer", "err_steer") if k in req}
        d = mon.check(req["d"], req["theta"], req["speed"], req["kappa"], req["t"], req["u"], **kw)
        assert (d.verdict, d.reason, d.proof, d.steer, d.command) == (
            ans["verdict"], ans["reason"], ans["proof"], ans["steer"], ans["command"]
        ), (req, ans)
        seen.add(d.verdict)
    assert seen == {"accept", "veto", "emergency"}


def test_a_monitor_from_a_mission_result_and_its_errors(m6, car, tmp_path):
    r = clfcert.mission(CIRCLE, m6, car)
    mon = clfcert.Monitor(r, m6, car, CIRCLE)
    assert mon.level == r.c_m and mon.summary["start_covered"]
    d = mon.check(0.0, 0.0, 0.5, 0.25, 1.0, 0.0747)
    assert d.verdict == "accept" and d.command == 1
    # The Emergency latches; a session id is used once, and increases.
    assert mon.check(math.nan, 0.0, 0.5, 0.25, 1.01, 0.0).verdict == "emergency"
    assert mon.check(0.0, 0.0, 0.5, 0.25, 1.02, 0.0747).reason == "latched"
    mon.reset()
    assert mon.check(0.0, 0.0, 0.5, 0.25, 1.03, 0.0747).verdict == "accept"
    mon.new_session(1)
    with pytest.raises(clfcert.UsageError):
        mon.new_session(1)
    assert mon.check(0.0, 0.0, 0.5, 0.25, 0.0, 0.0747).verdict == "accept"
    # A certificate for another model, a mission without its path, a bad configuration.
    m16 = clfcert.load_model(repo("certificates/paper_car_2x16x16.json"))
    with pytest.raises(clfcert.InputError):
        clfcert.Monitor(CERT, m16, car, CIRCLE)
    with pytest.raises(clfcert.InputError):
        clfcert.Monitor(CERT, m6, car)
    cfg = tmp_path / "m.toml"
    cfg.write_text("dt_max = -1\n")
    with pytest.raises(clfcert.InputError) as e:
        clfcert.Monitor(CERT, m6, car, CIRCLE, config=cfg)
    assert "dt_max" in str(e.value)
