//! The plate's horizontal motion x_p(t) = a sin(w t), and the plate-frame <-> lab-frame maps.

use crate::scenario::{Derived, DriveMethod, Scenario};

/// The drive of the plate.
#[derive(Debug, Clone, Copy)]
pub struct Drive {
    /// Amplitude a, in d.
    pub amplitude: f64,
    /// Angular frequency w, in sqrt(g/d).
    pub omega: f64,
    pub method: DriveMethod,
}

impl Drive {
    pub fn of(s: &Scenario) -> Drive {
        Drive {
            amplitude: s.drive.amplitude,
            omega: Derived::of(s).omega,
            method: s.drive.method,
        }
    }

    /// Plate position x_p(t) = a sin(w t), in d.
    pub fn position(&self, t: f64) -> f64 {
        self.amplitude * (self.omega * t).sin()
    }

    /// Plate velocity a w cos(w t).
    pub fn velocity(&self, t: f64) -> f64 {
        self.amplitude * self.omega * (self.omega * t).cos()
    }

    /// Plate acceleration -a w^2 sin(w t).
    pub fn acceleration(&self, t: f64) -> f64 {
        -self.amplitude * self.omega * self.omega * (self.omega * t).sin()
    }

    /// The inertial body force per unit mass in the plate frame, g_x = -x_p''(t) = a w^2 sin(w t).
    pub fn frame_force(&self, t: f64) -> f64 {
        -self.acceleration(t)
    }

    /// Offset and velocity to add to a simulated x and v_x to get lab-frame values.
    pub fn to_lab(&self, t: f64) -> (f64, f64) {
        match self.method {
            DriveMethod::BodyForce => (self.position(t), self.velocity(t)),
            DriveMethod::KinematicPlate => (0.0, 0.0),
        }
    }
}
