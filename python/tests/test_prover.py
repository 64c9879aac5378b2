"""certify, audit, analyze and mission from Python agree with the command line; results
carry numpy counterexamples; the GIL is released during a proof and Ctrl-C interrupts it."""

import json
import threading
import time

import numpy as np
import pytest

import clfcert
from conftest import repo, run_cli

MODELS = ["paper_car_2x6", "paper_car_2x16x16", "trained_2x6", "trained_2x16x16", "trained_2x6_k04"]


def vehicle_of(name):
    v = repo(f"certificates/{name}.toml")
    return v if v.exists() else repo("certificates/paper_car.toml")


@pytest.mark.parametrize("name", MODELS)
def test_verdicts_of_the_shipped_models_equal_the_clis(clfcert_bin, name):
    model = clfcert.load_model(repo(f"certificates/{name}.json"))
    car = clfcert.Vehicle.from_file(vehicle_of(name))
    r = clfcert.certify(model, car)
    out = run_cli(clfcert_bin, "certify", repo(f"certificates/{name}.json"), "--vehicle", vehicle_of(name), "--json", "-q")
    cli = json.loads(out.stdout)
    assert r.verdict == cli["verdict"] and r.claim == cli["claim"]
    assert [(c.name, c.verdict) for c in r.conditions] == [
        (c["name"], c["verdict"]) for c in cli["conditions"]
    ]
    for c, d in zip(r.conditions, cli["conditions"]):
        assert c.margin == (tuple(d["margin"]) if d.get("margin") else None)
    assert r.report["verdict"] == r.verdict


def test_certify_writes_a_certificate_that_audits_and_the_cli_agrees(tmp_path, clfcert_bin, m6, car):
    r = clfcert.certify(m6, car)
    assert r and r.certified and r.counterexamples.shape == (0, 2)
    cert = tmp_path / "m6.cert.json"
    r.write_certificate(cert)
    a = clfcert.audit(cert, m6, car)
    assert a.valid and a.claim_holds and a.problems == [] and a
    assert clfcert.audit(r, m6, car).valid  # the result object itself
    assert clfcert.audit(cert.read_text(), m6, car).valid  # JSON text
    assert clfcert.audit(cert.read_bytes(), m6, car).valid
    out = run_cli(clfcert_bin, "audit", cert, "--model", repo("certificates/paper_car_2x6.json"), "--vehicle", repo("certificates/paper_car.toml"))
    assert out.returncode == 0, out.stdout + out.stderr
    # An edited certificate does not audit.
    edited = json.loads(cert.read_text())
    edited["conditions"] = [c for c in edited["conditions"] if c["name"] != "decrease"]
    bad = clfcert.audit(json.dumps(edited), m6, car)
    assert not bad.valid and not bad.claim_holds and bad.problems
    # A time budget: what it leaves is not re-checked (neither valid nor a problem).
    short = clfcert.audit(cert, m6, car, timeout=1e-9)
    assert short.out_of_time and not short.valid and short.problems == []
    assert short.report["leaves_out_of_time"] > 0
    assert clfcert.audit(cert, m6, car, timeout=600).valid
    with pytest.raises(clfcert.UsageError, match="timeout"):
        clfcert.audit(cert, m6, car, timeout=-1)


def test_a_refuted_condition_carries_a_counterexample_as_numpy(m6):
    # u_max too small to steer back: decrease is refuted.
    weak = clfcert.Vehicle(speed=0.5, wheelbase=0.3, max_steer=0.3, r_in=0.2, r_out=0.8)
    r = clfcert.certify(m6, weak, conditions=["decrease"])
    assert r.verdict == "refuted" and not r
    (c,) = r.conditions
    x = c.counterexample
    assert isinstance(x, np.ndarray) and x.shape == (2,)
    assert c.counterexample_value[0] > 0  # D > 0 there: the wrong side
    assert r.counterexamples.shape == (1, 2) and np.array_equal(r.counterexamples[0], x)
    assert 0.2 <= float(np.hypot(*x)) <= 0.8 + 1e-9


def test_claims_conditions_and_usage_errors(m6, car):
    r = clfcert.certify(m6, car, conditions=["positivity"])
    assert r.claim == "positivity" and [c.name for c in r.conditions] == ["positivity"]
    assert clfcert.certify(m6, car, claim="invariance").claim == "invariance"
    for bad in [
        dict(claim="invariance", conditions=["decrease"]),
        dict(claim="everything"),
        dict(conditions=["speed"]),
        dict(timeout=-1),
        dict(threads=0),
        dict(min_width=0),
        dict(controller="learned"),
    ]:
        with pytest.raises(clfcert.UsageError):
            clfcert.certify(m6, car, **bad)
    # A timeout leaves the claim inconclusive, never certified.
    big = clfcert.load_model(repo("certificates/paper_car_2x64x64.json"))
    r = clfcert.certify(big, car, timeout=0.01)
    assert r.verdict == "inconclusive"


def test_the_gil_is_released_during_a_proof(m6, car):
    big = clfcert.load_model(repo("certificates/paper_car_2x64x64.json"))
    ticks = []
    stop = threading.Event()

    def tick():
        while not stop.is_set():
            ticks.append(time.perf_counter())
            time.sleep(0.001)

    t = threading.Thread(target=tick)
    t.start()
    t0 = time.perf_counter()
    # All five conditions on one thread: about 0.7 s here (decrease alone had become 0.19 s,
    # under the 0.2 s this test needs to mean anything).
    r = clfcert.certify(big, car, threads=1)
    t1 = time.perf_counter()
    stop.set()
    t.join()
    during = [x for x in ticks if t0 < x < t1]
    # The other thread ran all along (a held GIL would give it no tick at all).
    assert r.seconds > 0.2 and len(during) > 0.2 * (t1 - t0) / 0.001, (len(during), t1 - t0)


def test_ctrl_c_interrupts_the_proofs(m6, car):
    import _thread

    big = clfcert.load_model(repo("certificates/paper_car_2x64x64.json"))
    timer = threading.Timer(0.3, _thread.interrupt_main)
    t0 = time.perf_counter()
    timer.start()
    with pytest.raises(KeyboardInterrupt):
        # About 7 s of proofs here (a certify of this model had become 0.3-0.4 s, and then
        # finished before the interrupt).
        clfcert.analyze(big, car, direct=False)
    elapsed = time.perf_counter() - t0
    timer.cancel()
    assert elapsed < 1.5, elapsed


def test_analyze_gives_the_figures_as_enclosures(m6, car, clfcert_bin):
    a = clfcert.analyze(m6, car, direct=False)
    bs = a.figures["beta_star"]
    assert bs.certified == "lower" and bs.lo <= bs.hi and tuple(bs) == (bs.lo, bs.hi)
    assert a.figures["beta_in"].certified == "upper"
    assert a.analysis["decrease"] == "certified"
    out = run_cli(clfcert_bin, "analyze", repo("certificates/paper_car_2x6.json"), "--vehicle", repo("certificates/paper_car.toml"), "--no-direct", "--json")
    cli = json.loads(out.stdout)
    assert cli["beta_star"]["value"] == [bs.lo, bs.hi]
    # Its certificate carries the figures and audits.
    assert clfcert.audit(a.certificate, m6, car).valid


def test_analyze_at_a_level_reproduces_the_missions_limit(m6, car):
    r = clfcert.mission(repo("paths/circle.toml"), m6, car)
    c_m = r.report["funnel"]["c_m"]
    a = clfcert.analyze(m6, car, level=c_m)
    assert a.analysis["level"]["c"] == c_m
    assert a.figures["curvature.direct.level"].lo == r.report["curvature"]["limit"]["value"]
    with pytest.raises(clfcert.InputError):
        clfcert.analyze(m6, car, level=float("nan"))


def test_missions_certified_rejected_and_audited(m6, car, tmp_path):
    circle = repo("paths/circle.toml")
    r = clfcert.mission(circle, m6, car)
    assert r.certified and r.c_m > 0 and r.deviation[0] < 0 < r.deviation[1]
    out = tmp_path / "circle.mission.json"
    r.write_certificate(out)
    assert clfcert.audit(out, m6, car, path=circle).claim_holds
    s = clfcert.mission(repo("paths/straight.toml"), m6, car)
    assert s.verdict == "rejected" and any("monitor" in x for x in s.reasons)
    assert clfcert.mission(repo("paths/straight.toml"), m6, car, monitor_config=False).certified
    with pytest.raises(clfcert.UsageError):
        s.write_certificate(tmp_path / "none.json")
    with pytest.raises(clfcert.InputError):
        clfcert.mission(tmp_path / "missing.toml", m6, car)


def test_disturbance_margin_and_a_disturbed_vehicle(m6, car):
    a = clfcert.analyze(m6, car, direct=False)
    m = a.analysis["disturbance"]
    f = m["A"]["fraction"]
    assert m["default_direction"] and 0 < f[0] <= f[1]
    d = a.figures["disturbance.A.d"]
    assert d.certified == "lower" and d.lo == f[0] * m["direction"]["d"]
    assert clfcert.audit(a.certificate, m6, car).valid
    w = (0.5 * d.lo, 0.5 * a.figures["disturbance.A.theta"].lo)
    kw = dict(speed=0.5, wheelbase=0.3, max_steer=car.max_steer, r_in=0.2, r_out=0.8)
    disturbed = clfcert.Vehicle(**kw, disturbance=w)
    assert disturbed.disturbance == w
    assert "[disturbance]" in disturbed.to_toml()
    r = clfcert.certify(m6, disturbed)
    assert next(c for c in r.conditions if c.name == "decrease").verdict == "certified"
    assert clfcert.Vehicle(**kw, disturbance=(0.0, 0.0)).disturbance is None
    with pytest.raises(clfcert.InputError):
        clfcert.Vehicle(**kw, disturbance=(-1.0, 0.0))
    with pytest.raises(clfcert.InputError):
        clfcert.analyze(m6, car, disturbance_direction=(0.0, 0.0))
