//! The plant's mechanical energy E = T + V: kinetic T = ½q̇ᵀM(q)q̇ (rotor inertia included) and
//! potential V(q) = −Σᵢ mᵢ gᵀ ⁰cᵢ (`codegen::energy`), in J, and its drift over a run.
//!
//! A frictionless arm under zero torque conserves E, so its drift measures the integration error
//! of the open-loop free fall; under a controller, E changes by the work of τ, friction and the
//! disturbance.

use codegen::Model;
use controllers::DOF;
use serde::Serialize;

use crate::model::RigidBodyModel;

/// Kinetic and potential energy at one state (J).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct Energy {
    /// T = ½q̇ᵀM(q)q̇ (J).
    pub kinetic: f64,
    /// V(q) (J), zero with every centre of mass in the base's horizontal plane.
    pub potential: f64,
}

impl Energy {
    /// E = T + V (J).
    pub fn total(&self) -> f64 {
        self.kinetic + self.potential
    }
}

/// Evaluates the plant's energy: its mass matrix and its robot's potential energy.
#[derive(Clone, Debug)]
pub struct EnergyProbe {
    plant: RigidBodyModel,
    potential: Model,
}

impl EnergyProbe {
    /// The probe of a plant model and the (varied) robot it was built from.
    pub fn new(plant: RigidBodyModel, robot: &codegen::Robot) -> Self {
        EnergyProbe {
            plant,
            potential: Model::new(robot),
        }
    }

    /// T and V at (q, q̇) (rad, rad/s).
    pub fn energy(&self, q: &[f64; DOF], qd: &[f64; DOF]) -> Energy {
        let m = self.plant.mass_matrix(q);
        let mut kinetic = 0.0;
        for i in 0..DOF {
            let mut row = 0.0;
            for j in 0..DOF {
                row += m[i][j] * qd[j];
            }
            kinetic += 0.5 * qd[i] * row;
        }
        Energy {
            kinetic,
            potential: codegen::energy::potential_energy_at(&self.potential, q),
        }
    }
}

/// The energy of a run: its first value and its largest change (J).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct EnergyDrift {
    /// E at the first sample (J).
    pub initial: f64,
    /// E at the last sample (J).
    pub last: f64,
    /// max over the run of |E(t) − E(0)| (J).
    pub max_abs_change: f64,
    /// The largest kinetic energy of the run (J): the scale of the motion, against which the
    /// drift is read.
    pub max_kinetic: f64,
}

impl EnergyDrift {
    /// The drift of a run that starts with `e`.
    pub fn start(e: Energy) -> Self {
        EnergyDrift {
            initial: e.total(),
            last: e.total(),
            max_abs_change: 0.0,
            max_kinetic: e.kinetic,
        }
    }

    /// Adds one sample.
    pub fn push(&mut self, e: Energy) {
        self.last = e.total();
        self.max_abs_change = self.max_abs_change.max((self.last - self.initial).abs());
        self.max_kinetic = self.max_kinetic.max(e.kinetic);
    }

    /// max|E − E(0)| / max T, `None` for a run that held still (max T at most 1e-9 of
    /// max(|E(0)|, 1 J): a ratio to rounding-level motion says nothing).
    pub fn relative(&self) -> Option<f64> {
        (self.max_kinetic > 1e-9 * self.initial.abs().max(1.0))
            .then(|| self.max_abs_change / self.max_kinetic)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_drift_is_relative_to_the_motion_and_missing_for_an_arm_that_held_still() {
        let at = |kinetic, potential| Energy { kinetic, potential };
        let mut d = EnergyDrift::start(at(0.0, 12.5));
        d.push(at(1e-28, 12.5 + 3e-13));
        assert_eq!(d.relative(), None, "rounding-level motion");
        assert!(
            (d.max_abs_change - 3e-13).abs() < 4e-15,
            "{}",
            d.max_abs_change
        );
        d.push(at(50.0, -37.5 + 1e-6));
        assert_eq!(d.max_kinetic, 50.0);
        let r = d.relative().unwrap();
        assert!(
            (r - (d.max_abs_change / 50.0)).abs() < 1e-20 && r > 0.0,
            "{r}"
        );
        assert!((d.last - (12.5 + 1e-6)).abs() < 1e-12, "{}", d.last);
    }
}
