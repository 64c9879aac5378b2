//! The assumptions a reviewer must accept, in plain words: what the certificate does not
//! prove but relies on.

use crate::Subject;
use crate::html::{esc, num, spec_link};
use clfcert_cert::Claim;
use clfcert_monitor::Config;

fn item(text: String) -> String {
    format!("<li>{text}</li>")
}

fn monitor(c: &Config) -> Vec<String> {
    let servo = c.servo_rate.map_or(
        "the steering reaches a commanded angle within the latency (no servo rate stated)"
            .to_string(),
        |r| {
            format!(
                "the servo slews at least {} rad/s between the acting angle and the command",
                num(r)
            )
        },
    );
    vec![
        format!(
            "the state estimate is within {} m of d_e and {} rad of θ_e at every measurement (a hard bound, not a standard deviation)",
            num(c.state_error[0]),
            num(c.state_error[1])
        ),
        format!(
            "a command takes effect at most {} s after its measurement, and measurements come at most {} s apart, jitter included",
            num(c.latency_max),
            num(c.dt_max)
        ),
        servo,
        format!(
            "the speed measurement is within {} m/s of the true speed, the steering sensor within {} rad",
            num(c.speed_error),
            num(c.steer_error)
        ),
        format!(
            "the curvature the car reports lies within {} 1/m of the certified range",
            num(c.kappa_tolerance)
        ),
        if c.latch_emergency {
            "after an Emergency the monitor accepts nothing until a reset".into()
        } else {
            "an Emergency does not latch: the monitor resumes when a proof succeeds again".into()
        },
    ]
}

pub fn section(s: &Subject) -> String {
    let p = &s.cert.parameters;
    let mut items = vec![
        item(format!(
            "The car is the kinematic bicycle in the path's Frenet frame, ḋ = v sin θ, θ̇ = v tan(u)/L − v κ cos θ/(1 − d κ): no tyre slip, no lateral dynamics, the rear axle's distance d_e from the path; valid only where |d κ| &lt; 1 ({}).",
            spec_link("Model")
        )),
        item(format!(
            "Every value in the ranges holds: speed in [{}, {}] m/s, wheelbase in [{}, {}] m, curvature at the foot point in [{}, {}] 1/m, steering within ±{} rad. Values outside them are not covered.",
            num(p.speed.lo),
            num(p.speed.hi),
            num(p.wheelbase.lo),
            num(p.wheelbase.hi),
            num(p.curvature.lo),
            num(p.curvature.hi),
            num(p.max_steer)
        )),
        item(format!(
            "The guarantees are about states in the disc ‖(d_e, θ_e)‖ ≤ {} (the norm mixes metres and radians, as the paper's). A state outside it is not covered ({}).",
            num(p.r_out),
            spec_link("Level sets")
        )),
    ];
    items.push(item(match &s.cert.claim {
        Claim::ClosedLoop => "The car is steered by the stored linear law u = k·x (closed loop), or by any other input that makes V decrease.".to_string(),
        _ => "The car must be steered by an input that makes V decrease (the pointwise minimiser, or steering gated by the runtime monitor); the certificate proves such an input exists, not that the car's own controller chooses one.".to_string(),
    }));
    if let Some(m) = &s.cert.mission {
        items.push(item(format!("The car follows the path in the file with the SHA-256 above ({}); obstacles do not move; the track widths are as the file states; the start pose is the recorded one within the stated box.", esc(&m.path_file))));
        match &s.monitor {
            Some(c) => {
                let list: String = monitor(c).into_iter().map(item).collect();
                items.push(item(format!("The runtime monitor gates the steering with this configuration; the funnel's level covers its first step ({}):<ul>{list}</ul>", spec_link("Sampled control: what the runtime monitor proves"))));
            }
            None => items.push(item("No runtime monitor: the steering itself must keep V decreasing in continuous time.".into())),
        }
    }
    items.push(item(match &p.disturbance {
        Some(w) => format!(
            "Disturbances are covered up to the stated bounds: ḋ and θ̇ may each be off by an unknown, time-varying amount of at most {} m/s (lateral slip) and {} rad/s ({} deg/s: yaw-rate error, steering bias), and every decrease condition holds for all such disturbances ({}). Larger ones, sensing errors beyond the stated bounds and dynamics other than the model are not covered. Numerical error is covered: every bound is an outward-rounded enclosure, and z3 works in exact rational arithmetic (docs/soundness.md).",
            num(w.d),
            num(w.theta),
            num(w.theta.to_degrees()),
            spec_link("Disturbance")
        ),
        None => "Not covered: disturbances (slip, steering bias, wind), sensing errors beyond the stated bounds, dynamics other than the model. Numerical error is covered: every bound is an outward-rounded enclosure, and z3 works in exact rational arithmetic (docs/soundness.md).".into(),
    }));
    format!(
        "<section id=\"assumptions\"><h2>Assumptions the reviewer must accept</h2><ul>{}</ul></section>",
        items.concat()
    )
}
