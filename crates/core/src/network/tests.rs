use super::*;
use crate::activation::Order;
use crate::arith::{F64, Ivl, Portable};
use clfcert_input::activation::Activation;
use clfcert_input::network::{Layer, Network};

/// A small 2-3-2-1 network with mixed activations.
fn sample_net(act: Activation) -> Network {
    Network::new(vec![
        Layer {
            inputs: 2,
            outputs: 3,
            weight: vec![1.3, -0.7, 0.4, 2.1, -1.5, 0.2],
            bias: vec![0.1, -0.3, 0.05],
            activation: act,
        },
        Layer {
            inputs: 3,
            outputs: 2,
            weight: vec![0.9, -1.1, 0.6, 0.3, 0.8, -0.4],
            bias: vec![0.2, 0.0],
            activation: act,
        },
        Layer {
            inputs: 2,
            outputs: 1,
            weight: vec![1.2, -0.9],
            bias: vec![0.3],
            activation: Activation::Tanh,
        },
    ])
    .unwrap()
}

fn jet_f64(net: &Network, x: [f64; 2]) -> Jet<f64> {
    let mut ws = Workspace::new(net, 0.0);
    net.eval(&mut F64, x, Order::Hessian, &mut ws)
}

#[test]
fn derivatives_match_finite_differences() {
    for act in [
        Activation::Tanh,
        Activation::Sigmoid,
        Activation::Softplus,
        Activation::Identity,
    ] {
        let net = sample_net(act);
        for x in [[0.3, -0.2], [-0.7, 0.5], [0.0, 0.0]] {
            let j = jet_f64(&net, x);
            let h = 1e-5;
            for k in 0..2 {
                let mut xp = x;
                let mut xm = x;
                xp[k] += h;
                xm[k] -= h;
                let (jp, jm) = (jet_f64(&net, xp), jet_f64(&net, xm));
                let fd = (jp.v - jm.v) / (2.0 * h);
                assert!(
                    (fd - j.g[k]).abs() < 1e-7,
                    "{act:?} grad {k}: {fd} vs {}",
                    j.g[k]
                );
                for l in 0..2 {
                    let c = match (k.min(l), k.max(l)) {
                        (0, 0) => 0,
                        (0, 1) => 1,
                        _ => 2,
                    };
                    let fd2 = (jp.g[l] - jm.g[l]) / (2.0 * h);
                    assert!(
                        (fd2 - j.h[c]).abs() < 1e-6,
                        "{act:?} hess {k}{l}: {fd2} vs {}",
                        j.h[c]
                    );
                }
            }
        }
    }
}

#[test]
fn interval_jets_contain_point_jets() {
    for act in [
        Activation::Tanh,
        Activation::Sigmoid,
        Activation::Softplus,
        Activation::Relu,
    ] {
        let net = sample_net(act);
        let (d, t) = ((-0.4, -0.1), (0.2, 0.45));
        let mut pws = Workspace::new(&net, Ivl::ZERO);
        let pb = net.eval(
            &mut Portable,
            [Ivl::new(d.0, d.1), Ivl::new(t.0, t.1)],
            Order::Hessian,
            &mut pws,
        );
        for i in 0..=20 {
            for k in 0..=20 {
                let x = [
                    d.0 + (d.1 - d.0) * i as f64 / 20.0,
                    t.0 + (t.1 - t.0) * k as f64 / 20.0,
                ];
                let j = jet_f64(&net, x);
                let tol = 1e-12;
                let inside_p = |e: Ivl, v: f64| e.lo - tol <= v && v <= e.hi + tol;
                assert!(inside_p(pb.v, j.v), "{act:?} value");
                for c in 0..2 {
                    assert!(inside_p(pb.g[c], j.g[c]), "{act:?} grad");
                }
                if !act.is_piecewise_linear() {
                    for c in 0..3 {
                        assert!(inside_p(pb.h[c], j.h[c]), "{act:?} hess");
                    }
                }
            }
        }
    }
}
