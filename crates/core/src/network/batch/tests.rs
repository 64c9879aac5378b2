//! The batch gives the bits of the generic evaluation in `F64`, point by point, whatever the
//! batch's size and the point's place in it.

use super::*;
use crate::activation::Order;
use crate::arith::F64;
use crate::network::{Evaluate, Workspace};

fn model(stem: &str) -> Network {
    let path = format!(
        "{}/../../certificates/{stem}.json",
        env!("CARGO_MANIFEST_DIR")
    );
    clfcert_input::model::load_model(std::path::Path::new(&path))
        .unwrap()
        .network
}

/// Every activation and the identity, hidden and first, and a layer wider than a block.
fn mixed() -> Network {
    let layer = |inputs: usize, outputs: usize, activation, seed: f64| Layer {
        inputs,
        outputs,
        weight: (0..inputs * outputs)
            .map(|k| float::sin(seed * (k as f64 + 1.0)) * 1.7)
            .collect(),
        bias: (0..outputs)
            .map(|k| float::cos(seed + k as f64) * 0.3)
            .collect(),
        activation,
    };
    Network::new(vec![
        layer(2, 11, Activation::Identity, 0.7),
        layer(11, 9, Activation::Sigmoid, 1.3),
        layer(9, 13, Activation::Softplus, 2.1),
        layer(13, 7, Activation::Relu, 0.4),
        layer(7, 6, Activation::LeakyRelu { alpha: 0.1 }, 3.3),
        layer(6, 5, Activation::Identity, 1.9),
        layer(5, 1, Activation::Tanh, 0.9),
    ])
    .unwrap()
}

/// 150 points over the square [−1.2, 1.2]², the origin among them, and far points where tanh
/// saturates.
fn points() -> Vec<[f64; 2]> {
    let mut pts: Vec<[f64; 2]> = (0..147)
        .map(|i| {
            let t = i as f64 * 0.618_033_988_749_895;
            [2.4 * t.fract() - 1.2, 2.4 * (t * 1.37).fract() - 1.2]
        })
        .collect();
    pts.extend([[0.0, 0.0], [40.0, -3.0], [-1e3, 7.0]]);
    pts
}

fn same_bits(a: &Jet<f64>, b: &Jet<f64>, gradient: bool) -> bool {
    let eq = |x: f64, y: f64| x.to_bits() == y.to_bits();
    eq(a.v, b.v) && (!gradient || (eq(a.g[0], b.g[0]) && eq(a.g[1], b.g[1])))
}

#[test]
fn a_batch_gives_the_bits_of_the_generic_evaluation() {
    let nets = [
        model("paper_car_2x6"),
        model("paper_car_2x16x16"),
        model("trained_2x64x64x64"),
        mixed(),
    ];
    let pts = points();
    for net in &nets {
        let mut batch = Batch::new(net);
        let mut ws = Workspace::new(net, 0.0);
        // The gradient first: V alone afterwards, on the same batch, has zero gradients, not
        // the buffers' last ones (regression: it had those).
        for (gradient, order) in [(true, Order::Gradient), (false, Order::Value)] {
            // All at once (three passes, the last part-filled), then in odd-sized batches.
            let all = batch.eval(net, &pts, gradient).to_vec();
            assert_eq!(all.len(), pts.len());
            for (p, got) in pts.iter().zip(&all) {
                let want = net.eval(&mut F64, *p, order, &mut ws);
                assert!(
                    same_bits(got, &want, gradient),
                    "{p:?}: {got:?} against {want:?}"
                );
                if !gradient {
                    assert_eq!((got.g, got.h), ([0.0; 2], [0.0; 3]));
                }
            }
            for size in [1, 3, 8, 9, 63] {
                let mut k = 0;
                for part in pts.chunks(size) {
                    for got in batch.eval(net, part, gradient) {
                        assert!(same_bits(got, &all[k], gradient), "size {size}, point {k}");
                        k += 1;
                    }
                }
            }
        }
    }
}

#[test]
fn no_points_give_no_jets() {
    let net = mixed();
    assert!(Batch::new(&net).eval(&net, &[], true).is_empty());
}
