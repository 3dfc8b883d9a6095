//! A serial arm read from URDF as a plant: `M(q) q̈ + C(q, q̇) q̇ + G(q) + F(q̇) = sat(τ)`,
//! n = 1…MAX_JOINTS joints, state x = [q1…qn, q̇1…q̇n], integrated by RK4 with τ held over each period. The rigid-body terms are
//! `shared_types::rigid_body` (RNEA, CRBA, Cholesky); F(q̇) is the URDF's `<dynamics damping
//! friction>`; sat clips each joint's torque to its `<limit effort>` and counts the clips.

use crate::plant::Plant;
use crate::rk4::rk4;
use nalgebra::{SVector, Vector3};
use shared_types::config::{urdf_layout, PlantLayout, UrdfPlantConfig};
use shared_types::rigid_body::forward_dynamics::forward_dynamics;
use shared_types::rigid_body::{Chain, JointVec};
use shared_types::sample::MAX_DIM;
use shared_types::saved_state::{self, SavedState, StateError};

/// State vector [q1..qn, q̇1..q̇n, 0…] (the first 2n entries used).
pub type UrdfArmState = SVector<f64, MAX_DIM>;

#[derive(Debug, Clone, PartialEq)]
pub struct UrdfArm {
    chain: Chain,
    n: usize,
    layout: PlantLayout,
    gravity: Vector3<f64>,
    pub substeps: u32,
    x: UrdfArmState,
    clips: u64,
}

impl UrdfArm {
    /// The plant of `chain` (n = `chain.joints()`) at rest at q0, q̇0 (their first n entries).
    pub fn new(
        chain: Chain,
        gravity: Vector3<f64>,
        q0: &JointVec,
        dq0: &JointVec,
        substeps: u32,
    ) -> Self {
        let n = chain.joints();
        let mut x = UrdfArmState::zeros();
        for i in 0..n {
            x[i] = q0[i];
            x[n + i] = dq0[i];
        }
        Self {
            chain,
            n,
            layout: urdf_layout(n),
            gravity,
            substeps: substeps.max(1),
            x,
            clips: 0,
        }
    }

    /// The plant of a validated scenario's `[plant]` table: loading the scenario read the URDF
    /// and checked q0, q̇0 against its joints (`UrdfPlantConfig::validate`).
    pub fn from_config(cfg: &UrdfPlantConfig, substeps: u32) -> Self {
        let chain = cfg
            .plant_chain()
            .expect("a validated scenario has its URDF loaded");
        Self::new(
            chain,
            Vector3::from(cfg.gravity),
            &cfg.q0_vec(),
            &cfg.dq0_vec(),
            substeps,
        )
    }

    /// Number of moving joints n.
    pub fn joints(&self) -> usize {
        self.n
    }

    /// How many (period, joint) torques were clipped to the effort limit so far.
    pub fn clips(&self) -> u64 {
        self.clips
    }

    /// q̈ = M⁻¹(τ − C q̇ − G − F(q̇)); NaN when M is singular (the loop then ends as diverged,
    /// naming the state).
    #[inline]
    pub fn acceleration(&self, x: &UrdfArmState, tau: &JointVec) -> JointVec {
        let n = self.n;
        let (mut q, mut dq) = (JointVec::zeros(), JointVec::zeros());
        for i in 0..n {
            q[i] = x[i];
            dq[i] = x[n + i];
        }
        let rhs = tau - self.chain.friction_torque(&dq);
        forward_dynamics(&self.chain, &self.gravity, &q, &dq, &rhs)
            .unwrap_or_else(|_| JointVec::repeat(f64::NAN))
    }

    /// Integrates `[t, t + h]` with the torques `u[..n]` (clipped to the effort limits) held.
    #[inline]
    pub fn step_torque(&mut self, t: f64, h: f64, u: &[f64]) {
        let n = self.n;
        let mut tau = JointVec::zeros();
        for i in 0..n {
            let limit = self.chain.effort(i);
            tau[i] = u[i].clamp(-limit, limit);
            if tau[i] != u[i] {
                self.clips += 1;
            }
        }
        let f = |_t: f64, x: &UrdfArmState| {
            let ddq = self.acceleration(x, &tau);
            let mut dx = UrdfArmState::zeros();
            for i in 0..n {
                dx[i] = x[n + i];
                dx[n + i] = ddq[i];
            }
            dx
        };
        self.x = rk4(f, t, &self.x, h, self.substeps);
    }
}

impl Plant for UrdfArm {
    fn kind(&self) -> &'static str {
        "urdf"
    }
    fn state_names(&self) -> &'static [&'static str] {
        self.layout.state_names
    }
    fn input_names(&self) -> &'static [&'static str] {
        self.layout.input_names
    }
    fn output_names(&self) -> &'static [&'static str] {
        self.layout.output_names
    }
    fn state(&self) -> &[f64] {
        &self.x.as_slice()[..2 * self.n]
    }
    fn outputs(&self, out: &mut [f64]) {
        out[..self.n].copy_from_slice(&self.x.as_slice()[..self.n]);
    }
    fn step(&mut self, t: f64, h: f64, u: &[f64]) {
        self.step_torque(t, h, u);
    }
    /// x = [q, q̇] (the clip count is a statistic of the run, not state).
    fn save_state(&self) -> SavedState {
        saved_state::save_state_vector(self.kind(), self.state())
    }
    /// `effort_clips`: (period, joint) torques clipped to `<limit effort>` over the run.
    fn run_figures(&self, out: &mut dyn FnMut(&'static str, f64)) {
        out("effort_clips", self.clips as f64);
    }
    /// A state of another joint count is refused naming both counts of states.
    fn restore_state(&mut self, s: &SavedState) -> Result<(), StateError> {
        let values: Vec<f64> = saved_state::decode(self.kind(), s)?;
        if values.len() != 2 * self.n {
            return Err(StateError::Dimension {
                kind: self.kind(),
                saved: values.len(),
                expected: 2 * self.n,
            });
        }
        self.x.as_mut_slice()[..2 * self.n].copy_from_slice(&values);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use shared_types::rigid_body::urdf::parse_urdf;

    fn arm(effort: &str, dynamics: &str) -> UrdfArm {
        let text = format!(
            r#"<robot name="r"><link name="base"/>
            <joint name="a" type="revolute"><parent link="base"/><child link="l1"/>
              <axis xyz="0 0 1"/>{effort}{dynamics}</joint>
            <link name="l1"><inertial><origin xyz="0.5 0 0"/><mass value="1"/>
              <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial></link>
            <joint name="b" type="revolute"><parent link="l1"/><child link="l2"/>
              <origin xyz="1 0 0"/><axis xyz="0 0 1"/>{effort}{dynamics}</joint>
            <link name="l2"><inertial><origin xyz="0.5 0 0"/><mass value="1"/>
              <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial></link>
            </robot>"#
        );
        let chain = parse_urdf(&text, "t.urdf").unwrap();
        UrdfArm::new(
            chain,
            Vector3::zeros(),
            &JointVec::zeros(),
            &JointVec::zeros(),
            1,
        )
    }

    fn planar3() -> UrdfArm {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../robots/planar3.urdf");
        let chain = parse_urdf(&std::fs::read_to_string(path).unwrap(), path).unwrap();
        let mut q0 = JointVec::zeros();
        q0[2] = 0.5;
        UrdfArm::new(
            chain,
            Vector3::new(0.0, 0.0, -9.81),
            &q0,
            &JointVec::zeros(),
            1,
        )
    }

    #[test]
    fn a_three_joint_arm_has_six_states_and_falls_under_gravity() {
        let mut a = planar3();
        assert_eq!(a.joints(), 3);
        assert_eq!(a.state(), &[0.0, 0.0, 0.5, 0.0, 0.0, 0.0]);
        assert_eq!(a.state_names(), &["q1", "q2", "q3", "dq1", "dq2", "dq3"]);
        assert_eq!(a.input_names(), &["tau1", "tau2", "tau3"]);
        a.step(0.0, 0.01, &[0.0; 3]);
        assert!(a.state()[3..].iter().all(|v| *v != 0.0), "{:?}", a.state());
    }

    #[test]
    fn a_state_of_another_joint_count_is_refused() {
        let saved = arm("", "").save_state();
        let e = planar3().restore_state(&saved).unwrap_err();
        assert!(
            matches!(
                e,
                StateError::Dimension {
                    saved: 4,
                    expected: 6,
                    ..
                }
            ),
            "{e:?}"
        );
    }

    #[test]
    fn torques_beyond_the_effort_limit_are_clipped_and_counted() {
        let (mut clipped, mut exact) = (
            arm(r#"<limit effort="2"/>"#, ""),
            arm(r#"<limit effort="2"/>"#, ""),
        );
        clipped.step(0.0, 0.01, &[5.0, -1.0]);
        exact.step(0.0, 0.01, &[2.0, -1.0]);
        assert_eq!(clipped.state(), exact.state());
        assert_eq!(clipped.clips(), 1);
        clipped.step(0.01, 0.01, &[-9.0, 9.0]);
        assert_eq!(clipped.clips(), 3);
        assert_eq!(exact.clips(), 0);
    }

    #[test]
    fn damping_and_friction_slow_the_arm() {
        let mut free = arm("", "");
        let mut damped = arm("", r#"<dynamics damping="0.5" friction="0.2"/>"#);
        let mut x0 = UrdfArmState::zeros();
        x0[2] = 1.0;
        x0[3] = -1.0;
        free.x = x0;
        damped.x = x0;
        let tau = JointVec::zeros();
        let (a, b) = (free.acceleration(&x0, &tau), damped.acceleration(&x0, &tau));
        // F = [0.7, -0.7] opposes q̇ = [1, -1]: a ≠ b, and the power q̇ᵀ M (b − a) = −q̇ᵀ F < 0.
        let m = shared_types::rigid_body::crba::crba(&damped.chain, &JointVec::zeros());
        let mut dq = JointVec::zeros();
        dq[0] = 1.0;
        dq[1] = -1.0;
        let power = dq.dot(&(m * (b - a)));
        assert!((power + 1.4).abs() < 1e-12, "{power}");
        free.step(0.0, 0.1, &[0.0, 0.0]);
        damped.step(0.0, 0.1, &[0.0, 0.0]);
        assert!(damped.state()[2].abs() < free.state()[2].abs());
    }

    #[test]
    fn state_round_trips() {
        let mut a = arm("", "");
        a.step(0.0, 0.01, &[1.0, 2.0]);
        let s = a.save_state();
        let mut b = arm("", "");
        b.restore_state(&s).unwrap();
        assert_eq!(a.state(), b.state());
    }
}
