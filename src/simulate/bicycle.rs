//! The kinematic bicycle in the world frame: rear-axle position (x, y) and heading ψ,
//! ẋ = v cos ψ, ẏ = v sin ψ, ψ̇ = v tan(u)/L, the steering u held over each step; a
//! disturbance w = (w_x, w_y, w_ψ) held over the step is added to the three rates.

use clfcert_cert::Pose;

fn rhs(p: &Pose, v: f64, w: f64, dist: &[f64; 3]) -> [f64; 3] {
    [
        v * p.heading.cos() + dist[0],
        v * p.heading.sin() + dist[1],
        w + dist[2],
    ]
}

/// No disturbance (adding it changes no bit of a step).
pub const CALM: [f64; 3] = [0.0; 3];

/// One RK4 step of length `dt` with steering `u` (turn rate v tan(u)/L) and the
/// disturbance `dist` held.
pub fn step(p: Pose, v: f64, l: f64, u: f64, dt: f64, dist: &[f64; 3]) -> Pose {
    let w = v * u.tan() / l;
    let at = |k: [f64; 3], h: f64| Pose {
        x: p.x + h * k[0],
        y: p.y + h * k[1],
        heading: p.heading + h * k[2],
    };
    let k1 = rhs(&p, v, w, dist);
    let k2 = rhs(&at(k1, 0.5 * dt), v, w, dist);
    let k3 = rhs(&at(k2, 0.5 * dt), v, w, dist);
    let k4 = rhs(&at(k3, dt), v, w, dist);
    let c = |i: usize| dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
    Pose {
        x: p.x + c(0),
        y: p.y + c(1),
        heading: p.heading + c(2),
    }
}

/// The exact pose after time t with constant steering: an arc of radius L/tan(u) (a line
/// for u = 0). For tests of [`step`].
pub fn exact(p: Pose, v: f64, l: f64, u: f64, t: f64) -> Pose {
    let w = v * u.tan() / l;
    if w == 0.0 {
        return Pose {
            x: p.x + v * t * p.heading.cos(),
            y: p.y + v * t * p.heading.sin(),
            heading: p.heading,
        };
    }
    let r = v / w;
    let h = p.heading + w * t;
    Pose {
        x: p.x + r * (h.sin() - p.heading.sin()),
        y: p.y - r * (h.cos() - p.heading.cos()),
        heading: h,
    }
}
