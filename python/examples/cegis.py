"""CEGIS with clfcert from Python: a training loop that calls the prover, adds the
counterexamples it returns to its training set, and stops at a certified model.

The learner is a 2-6-1 tanh network V(d, theta) in numpy (PyTorch is not needed). It starts
from a damaged CLF (the shipped trained 2-6-1 with noise added to its weights, so that the
decrease condition is refuted) and minimises the Lyapunov risk of the exact "exists u" form
of decrease,

    D(x) = V_d v sin(theta) - |V_theta| v tan(u_max) / L   (straight path, kappa = 0),

a hinge max(0, D(x) + margin) over the region r_in <= |x| <= r_out, with hinges for
positivity (V > 0 there) and the ROA condition (V on the outer circle above V on the inner
disc), on a grid plus every counterexample clfcert has found, with plain gradient descent
(central differences on the 25 parameters). After each round of descent `clfcert.certify` proves or refutes the invariance
claim; a refutation's counterexamples join the training set.

    python python/examples/cegis.py [--rounds N] [--seed S] [--out DIR]

Exit status 0 when a certified model is reached (and written, with its certificate, to
DIR), 1 when the rounds run out.
"""

import argparse
import pathlib
import sys

import numpy as np

import clfcert

ROOT = pathlib.Path(__file__).resolve().parents[2]


def forward(params, x):
    """V and its input gradient (V_d, V_theta) at points x (n x 2)."""
    w1, b1, w2, b2 = params
    z = x @ w1.T + b1  # n x 6
    h = np.tanh(z)
    v = h @ w2[0] + b2[0]  # identity output
    g = ((1.0 - h * h) * w2[0]) @ w1  # n x 2
    return v, g


def circle(r, n=64):
    a = np.linspace(0.0, 2.0 * np.pi, n, endpoint=False)
    return r * np.column_stack([np.cos(a), np.sin(a)])


def risk(params, x, car, margin):
    """The Lyapunov risk of the three conditions of the invariance claim: decrease on the
    region, positivity (V > 0) on it, and the ROA condition (V on the outer circle above V
    on the inner disc), as hinges."""
    v_speed, length, umax, r_in, r_out = car
    v, g = forward(params, x)
    d = g[:, 0] * v_speed * np.sin(x[:, 1]) - np.abs(g[:, 1]) * v_speed * np.tan(umax) / length
    inner, _ = forward(params, np.vstack([circle(r_in), np.zeros((1, 2))]))
    outer, _ = forward(params, circle(r_out))
    return float(
        np.mean(np.maximum(0.0, d + margin))
        + np.mean(np.maximum(0.0, margin - v))
        + max(0.0, inner.max() - outer.min() + margin)
    )


def flat(params):
    return np.concatenate([p.ravel() for p in params])


def unflat(theta, like):
    out, i = [], 0
    for p in like:
        out.append(theta[i : i + p.size].reshape(p.shape))
        i += p.size
    return out


def descend(params, x, car, steps=60, lr=0.05, margin=0.02):
    theta = flat(params)
    for _ in range(steps):
        grad = np.zeros_like(theta)
        for k in range(theta.size):
            e = np.zeros_like(theta)
            e[k] = 1e-5
            grad[k] = (
                risk(unflat(theta + e, params), x, car, margin)
                - risk(unflat(theta - e, params), x, car, margin)
            ) / 2e-5
        theta -= lr * grad
    return unflat(theta, params)


def region_grid(r_in, r_out, n=40):
    d, t = np.meshgrid(np.linspace(-r_out, r_out, n), np.linspace(-r_out, r_out, n))
    x = np.column_stack([d.ravel(), t.ravel()])
    r = np.hypot(x[:, 0], x[:, 1])
    return x[(r >= r_in) & (r <= r_out)]


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=12)
    ap.add_argument("--seed", type=int, default=3)
    ap.add_argument("--out", type=pathlib.Path, default=pathlib.Path("cegis-out"))
    a = ap.parse_args(argv)

    car = clfcert.Vehicle.from_file(ROOT / "certificates" / "paper_car.toml")
    start = clfcert.load_model(ROOT / "certificates" / "trained_2x6.json")
    (w1, b1, _), (w2, b2, _) = start.layers()
    rng = np.random.default_rng(a.seed)
    params = [w1 + 0.6 * rng.normal(size=w1.shape), b1, w2, b2]
    consts = (car.speed[0], car.wheelbase[0], car.max_steer, car.r_in, car.r_out)
    train = region_grid(car.r_in, car.r_out)
    for k in range(a.rounds):
        model = clfcert.Model.from_layers(
            [(params[0], params[1], "tanh"), (params[2], params[3], "identity")]
        )
        result = clfcert.certify(model, car, controller=False, timeout=30)
        margins = {c.name: c.margin for c in result.conditions}
        print(f"round {k}: {result.verdict}; margins {margins}; {len(train)} training points")
        if result.certified:
            a.out.mkdir(parents=True, exist_ok=True)
            model.save(a.out / "cegis.json")
            result.write_certificate(a.out / "cegis.cert.json")
            print(f"certified: {a.out / 'cegis.json'} and its certificate")
            return 0
        cex = result.counterexamples
        if len(cex):
            # Each counterexample and a few points around it join the training set.
            near = cex[:, None, :] + 0.01 * rng.normal(size=(len(cex), 8, 2))
            train = np.vstack([train, cex, near.reshape(-1, 2)])
        params = descend(params, train, consts)
    print("no certified model within the rounds")
    return 1


if __name__ == "__main__":
    sys.exit(main())
