//! The two-link planar elbow arm of chapter 3 as a plant:
//! `M(q) q̈ + Vm(q, q̇) q̇ + F(q̇) + G(q) + τ_d(t) = τ`, state x = [q1, q2, q̇1, q̇2],
//! integrated by RK4 with τ held over each period.

use crate::plant::Plant;
use crate::rk4::rk4;
use nalgebra::SVector;
use shared_types::config::{
    ArmPlantConfig, DisturbanceConfig, FrictionConfig, TWO_LINK_ARM_LAYOUT,
};
use shared_types::saved_state::{self, SavedState, StateError};
use shared_types::two_link_arm::{sgn, solve2, ArmParams};
use shared_types::Vec2;

/// State vector [q1, q2, q̇1, q̇2].
pub type ArmState = SVector<f64, 4>;

#[derive(Debug, Clone, PartialEq)]
pub struct TwoLinkArm {
    pub params: ArmParams,
    pub friction: Option<FrictionConfig>,
    pub disturbance: Option<DisturbanceConfig>,
    pub substeps: u32,
    x: ArmState,
    /// The loads at (t, x) that [`Plant::prepare`] evaluated, for the first RK4 stage of the
    /// step from that exact t and state.
    prepared: Option<(f64, ArmState, Loads)>,
}

/// Everything q̈ = M⁻¹(τ − Vm q̇ − F(q̇) − G − τ_d) needs at (t, q, q̇) besides τ: the sines and
/// cosines of the angles are here, so a stage whose point is known before τ can be evaluated
/// early. [`Loads::acceleration`] applies τ in the order of the formula, so the result is
/// the same bit for bit however the loads were obtained.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Loads {
    vm_dq: Vec2,
    gravity: Vec2,
    /// F(q̇) = F_v q̇ + F_c sgn(q̇), if the scenario has friction.
    friction: Option<Vec2>,
    /// τ_d(t), if it has a disturbance.
    disturbance: Option<Vec2>,
    mass: shared_types::Mat2,
}

impl Loads {
    #[inline]
    fn acceleration(&self, tau: &Vec2) -> Vec2 {
        let mut rhs = tau - self.vm_dq - self.gravity;
        if let Some(f) = &self.friction {
            for i in 0..2 {
                rhs[i] -= f[i];
            }
        }
        if let Some(d) = &self.disturbance {
            for i in 0..2 {
                rhs[i] -= d[i];
            }
        }
        solve2(&self.mass, &rhs)
    }
}

/// Bitwise equality (a prepared stage is used for exactly its point, signed zeros included).
#[inline]
fn same_bits(a: &ArmState, b: &ArmState) -> bool {
    a.iter()
        .zip(b.iter())
        .all(|(x, y)| x.to_bits() == y.to_bits())
}

impl TwoLinkArm {
    pub fn new(params: ArmParams, q0: Vec2, dq0: Vec2, substeps: u32) -> Self {
        Self {
            params,
            friction: None,
            disturbance: None,
            substeps: substeps.max(1),
            x: ArmState::new(q0[0], q0[1], dq0[0], dq0[1]),
            prepared: None,
        }
    }

    pub fn from_config(cfg: &ArmPlantConfig, substeps: u32) -> Self {
        let mut arm = Self::new(
            cfg.params(),
            Vec2::from(cfg.q0),
            Vec2::from(cfg.dq0),
            substeps,
        );
        arm.friction = cfg.friction;
        arm.disturbance = cfg.disturbance;
        arm
    }

    pub fn q(&self) -> Vec2 {
        Vec2::new(self.x[0], self.x[1])
    }

    pub fn dq(&self) -> Vec2 {
        Vec2::new(self.x[2], self.x[3])
    }

    pub fn set_state(&mut self, q: Vec2, dq: Vec2) {
        self.x = ArmState::new(q[0], q[1], dq[0], dq[1]);
    }

    /// Joint accelerations q̈ = M⁻¹(τ − Vm q̇ − F(q̇) − G − τ_d).
    #[inline]
    pub fn acceleration(&self, t: f64, q: &Vec2, dq: &Vec2, tau: &Vec2) -> Vec2 {
        self.loads(t, q, dq).acceleration(tau)
    }

    #[inline]
    fn loads(&self, t: f64, q: &Vec2, dq: &Vec2) -> Loads {
        let p = &self.params;
        Loads {
            vm_dq: p.coriolis_matrix(q, dq) * dq,
            gravity: p.gravity(q),
            friction: self
                .friction
                .as_ref()
                .map(|fr| Vec2::from_fn(|i, _| fr.viscous[i] * dq[i] + fr.coulomb[i] * sgn(dq[i]))),
            disturbance: self.disturbance.as_ref().map(|d| {
                let s = (d.omega * t).sin();
                Vec2::from_fn(|i, _| d.constant[i] + d.amplitude[i] * s)
            }),
            mass: p.mass_matrix(q),
        }
    }

    /// Total mechanical energy (kinetic + potential).
    pub fn energy(&self) -> f64 {
        let (q, dq) = (self.q(), self.dq());
        self.params.kinetic_energy(&q, &dq) + self.params.potential_energy(&q)
    }

    /// Integrates `[t, t + h]` with `tau` held.
    #[inline]
    pub fn step_torque(&mut self, t: f64, h: f64, tau: &Vec2) {
        let prepared = self.prepared.take();
        let f = |ti: f64, x: &ArmState| {
            let q = Vec2::new(x[0], x[1]);
            let dq = Vec2::new(x[2], x[3]);
            let loads = match &prepared {
                Some((at, ax, l)) if at.to_bits() == ti.to_bits() && same_bits(ax, x) => *l,
                _ => self.loads(ti, &q, &dq),
            };
            let ddq = loads.acceleration(tau);
            ArmState::new(dq[0], dq[1], ddq[0], ddq[1])
        };
        self.x = rk4(f, t, &self.x, h, self.substeps);
    }
}

impl Plant for TwoLinkArm {
    fn kind(&self) -> &'static str {
        "two_link_arm"
    }
    fn state_names(&self) -> &'static [&'static str] {
        TWO_LINK_ARM_LAYOUT.state_names
    }
    fn input_names(&self) -> &'static [&'static str] {
        TWO_LINK_ARM_LAYOUT.input_names
    }
    fn output_names(&self) -> &'static [&'static str] {
        TWO_LINK_ARM_LAYOUT.output_names
    }
    fn state(&self) -> &[f64] {
        self.x.as_slice()
    }
    fn outputs(&self, out: &mut [f64]) {
        out[0] = self.x[0];
        out[1] = self.x[1];
    }
    fn step(&mut self, t: f64, h: f64, u: &[f64]) {
        self.step_torque(t, h, &Vec2::new(u[0], u[1]));
    }
    /// The first RK4 stage's loads at (t_k, x_k): 4 of the step's 16 sines and cosines.
    fn prepare(&mut self, t: f64) {
        let (q, dq) = (self.q(), self.dq());
        self.prepared = Some((t, self.x, self.loads(t, &q, &dq)));
    }
    /// x = [q1, q2, q̇1, q̇2].
    fn save_state(&self) -> SavedState {
        saved_state::save_state_vector(self.kind(), self.x.as_slice())
    }
    fn restore_state(&mut self, s: &SavedState) -> Result<(), StateError> {
        let x: [f64; 4] = saved_state::restore_state_vector(self.kind(), s)?;
        self.x = ArmState::from(x);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use shared_types::config::{DisturbanceConfig, FrictionConfig};

    /// A step after `prepare` gives the state of a step without it bit for bit, with friction
    /// and a disturbance too; a prepare for another t or another state is not used.
    #[test]
    fn prepare_changes_no_bit() {
        let mut plain =
            TwoLinkArm::new(ArmParams::default(), Vec2::new(0.1, -0.2), Vec2::zeros(), 2);
        plain.friction = Some(FrictionConfig {
            viscous: [0.3, 0.2],
            coulomb: [0.1, 0.05],
        });
        plain.disturbance = Some(DisturbanceConfig {
            constant: [0.5, -0.2],
            amplitude: [1.0, 0.4],
            omega: 3.0,
        });
        let mut prepared = plain.clone();
        let h = 1e-3;
        for k in 0..3000u64 {
            let t = k as f64 * h;
            match k % 4 {
                0 => prepared.prepare(t + h), // another t: not used
                1 => {
                    let x = prepared.x;
                    prepared.x[0] += 1e-3; // another state: not used
                    prepared.prepare(t);
                    prepared.x = x;
                }
                _ => prepared.prepare(t),
            }
            let tau = [20.0 * (3.0 * t).sin(), 8.0 * t.cos()];
            plain.step(t, h, &tau);
            prepared.step(t, h, &tau);
            assert!(
                same_bits(&plain.x, &prepared.x),
                "k = {k}: {} vs {}",
                plain.x,
                prepared.x
            );
        }
        assert!(plain.x[0].abs() > 1e-3, "the arm moved: {}", plain.x);
    }
}
