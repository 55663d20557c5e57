//! Which vehicle model a swarm flies: the paper's point mass (eq. 10), the kinematic
//! swarm (eq. 9) or the double integrator of issue 14.

/// Which vehicle model the agents follow.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Model {
    /// Eq. (10) under sliding-mode control.
    PointMass,
    /// Eq. (9): `ẋ_i = −∇_i J + ẋ_cmd`.
    Kinematic,
    /// `ẍ = u + f(t)`, `‖u‖ ≤ a_max`, `‖ẋ‖ ≤ v_max` under the same sliding surface
    /// (eq. 15), with the law in the inertial frame: a holonomic vehicle that may hover
    /// ([`crate::dynamics::double_integrator`]). Its `a_max` is carried as both
    /// `Limits::u1_max` and `Limits::u2_max`, and `Limits::v_min` is 0.
    DoubleIntegrator,
}

impl Model {
    /// Whether the agents have a velocity state and fly under the sliding-mode law
    /// (everything but the kinematic swarm).
    pub fn is_second_order(self) -> bool {
        self != Model::Kinematic
    }
}
