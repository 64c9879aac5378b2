//! `clfcert.Vehicle`: the vehicle and region parameters a certificate is proved for (a vehicle
//! file's `[vehicle]`, `[region]`, `[path]` and `[footprint]`).

use crate::errors;
use crate::source;
use clfcert_cert::{Disturbance, Footprint, Params, Range};
use pyo3::prelude::*;

/// The parameters: speed v (m/s), wheelbase L (m), steering limit u_max (rad), the Lyapunov
/// region r_in ≤ |x| ≤ r_out, the path curvature κ (1/m) and optionally the car's body.
/// Speed, wheelbase and curvature are a number or a `(lo, hi)` range: every value in it is
/// covered by the proofs.
#[pyclass(frozen, module = "clfcert")]
#[derive(Clone)]
pub struct Vehicle {
    pub params: Params,
}

fn range(obj: &Bound<'_, PyAny>, field: &'static str) -> PyResult<Range> {
    let (lo, hi) = if let Ok(x) = obj.extract::<f64>() {
        (x, x)
    } else if let Ok(t) = obj.extract::<(f64, f64)>() {
        t
    } else {
        return Err(errors::argument(
            field,
            "expected a number or a (lo, hi) pair",
        ));
    };
    Range::checked(lo, hi, field).map_err(|e| errors::argument(e.field, e.problem))
}

fn pair(r: &Range) -> (f64, f64) {
    (r.lo, r.hi)
}

#[pymethods]
impl Vehicle {
    /// `footprint`: `(width, front_overhang, rear_overhang)` in metres, for the mission
    /// funnel (None: the car is a point at its rear axle). `disturbance`: `(d, theta)`, the
    /// bounds on lateral slip (m/s) and yaw-rate error (rad/s) the proofs withstand.
    #[new]
    #[pyo3(signature = (*, speed, wheelbase, max_steer, r_in, r_out, curvature = None, footprint = None, disturbance = None))]
    #[allow(clippy::too_many_arguments)] // Python keyword arguments, one per vehicle-file key
    fn new(
        speed: &Bound<'_, PyAny>,
        wheelbase: &Bound<'_, PyAny>,
        max_steer: f64,
        r_in: f64,
        r_out: f64,
        curvature: Option<&Bound<'_, PyAny>>,
        footprint: Option<(f64, f64, f64)>,
        disturbance: Option<(f64, f64)>,
    ) -> PyResult<Vehicle> {
        let params = Params {
            speed: range(speed, "speed")?,
            wheelbase: range(wheelbase, "wheelbase")?,
            max_steer,
            r_in,
            r_out,
            curvature: match curvature {
                Some(c) => range(c, "curvature")?,
                None => Range { lo: 0.0, hi: 0.0 },
            },
            footprint: footprint.map(|(width, front_overhang, rear_overhang)| Footprint {
                width,
                front_overhang,
                rear_overhang,
            }),
            disturbance: disturbance.and_then(|(d, theta)| Disturbance::nonzero(d, theta)),
        }
        .validated()
        .map_err(|e| errors::argument(e.field, e.problem))?;
        Ok(Vehicle { params })
    }

    /// Reads a vehicle file (TOML), or its text given as bytes.
    #[staticmethod]
    fn from_file(source: &Bound<'_, PyAny>) -> PyResult<Vehicle> {
        let inp = source::input(source, "<vehicle bytes>", false)?;
        let text = String::from_utf8(inp.bytes).map_err(|_| {
            errors::input(&clfcert_input::error::InputError::whole(
                &inp.name,
                "not UTF-8 text",
            ))
        })?;
        let params = clfcert_input::vehicle::parse_vehicle(&inp.name, &text)
            .map_err(|e| errors::input(&e))?;
        Ok(Vehicle { params })
    }

    /// The vehicle file's text.
    fn to_toml(&self) -> String {
        clfcert_input::vehicle::to_toml(&self.params)
    }

    #[getter]
    fn speed(&self) -> (f64, f64) {
        pair(&self.params.speed)
    }

    #[getter]
    fn wheelbase(&self) -> (f64, f64) {
        pair(&self.params.wheelbase)
    }

    #[getter]
    fn curvature(&self) -> (f64, f64) {
        pair(&self.params.curvature)
    }

    #[getter]
    fn max_steer(&self) -> f64 {
        self.params.max_steer
    }

    #[getter]
    fn r_in(&self) -> f64 {
        self.params.r_in
    }

    #[getter]
    fn r_out(&self) -> f64 {
        self.params.r_out
    }

    #[getter]
    fn footprint(&self) -> Option<(f64, f64, f64)> {
        self.params
            .footprint
            .map(|f| (f.width, f.front_overhang, f.rear_overhang))
    }

    /// `(d, theta)`: the disturbance bounds (m/s, rad/s), None without one.
    #[getter]
    fn disturbance(&self) -> Option<(f64, f64)> {
        self.params.disturbance.map(|w| (w.d, w.theta))
    }

    fn __repr__(&self) -> String {
        let p = &self.params;
        format!(
            "Vehicle(speed={:?}, wheelbase={:?}, max_steer={}, r_in={}, r_out={}, curvature={:?})",
            pair(&p.speed),
            pair(&p.wheelbase),
            p.max_steer,
            p.r_in,
            p.r_out,
            pair(&p.curvature)
        )
    }

    fn __eq__(&self, other: &Vehicle) -> bool {
        self.params == other.params
    }
}
