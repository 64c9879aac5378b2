"""What the Python layer costs (a benchmark, not a test; medians on this machine):

- certify on the shipped 2-6-1: the whole Python call against the Rust proof's own time
  (`CertifyResult.seconds`), over 200 calls;
- Monitor.check on the circle mission: per call, over 100,000 calls.

    python python/benches/overhead.py
"""

import pathlib
import statistics
import time

import clfcert

ROOT = pathlib.Path(__file__).resolve().parents[2]


def main():
    m = clfcert.load_model(ROOT / "certificates/paper_car_2x6.json")
    car = clfcert.Vehicle.from_file(ROOT / "certificates/paper_car.toml")
    total, proof = [], []
    for _ in range(200):
        t0 = time.perf_counter()
        r = clfcert.certify(m, car)
        total.append(time.perf_counter() - t0)
        proof.append(r.seconds)
    over = [a - b for a, b in zip(total, proof)]
    print(
        "certify 2-6-1: median call %.3f ms, median proof (Rust) %.3f ms, median overhead %.3f ms"
        % (1e3 * statistics.median(total), 1e3 * statistics.median(proof), 1e3 * statistics.median(over))
    )
    mon = clfcert.Monitor(
        ROOT / "crates/monitor/tests/data/circle.cert.json", m, car, ROOT / "paths/circle.toml"
    )
    ts, t = [], 0.0
    for _ in range(100_000):
        t += 0.01
        t0 = time.perf_counter_ns()
        mon.check(0.0, 0.0, 0.5, 0.25, t, 0.0747)
        ts.append(time.perf_counter_ns() - t0)
    print("Monitor.check: median %.2f us per call (100,000 calls)" % (statistics.median(ts) / 1e3))


if __name__ == "__main__":
    main()
