//! The numbers of the §5.2.1 flexible beam **[rec]** shared by the plant (`plant-service`'s
//! `flexible_link`) and the Table 5.3.1 controller, which needs the beam's M and K for the
//! quasi-steady manifold and the fast design: a horizontal uniform Euler–Bernoulli beam
//! (ℓ = 1 m, ρ = 1 kg/m, hub J_h = 0.1 kg·m², no tip mass) with two clamped–free modes
//! normalised to φ_i(ℓ) = 1 (β_iℓ = 1.8751, 4.6941).

/// The beam's mass matrix (§5.2.1, sheet): `M_rr = J_h + ρℓ³/3 = 0.43333`, `M_rf = ρ∫xφ_i`,
/// `M_ff = ρ∫φ_i² = ℓ/4` for φ_i(ℓ) = 1, the modes orthogonal.
pub const BEAM_MASS: [[f64; 3]; 3] = [
    [0.43333, 0.28441, -0.04538],
    [0.28441, 0.25, 0.0],
    [-0.04538, 0.0, 0.25],
];

/// Modal stiffness per unit EI, `∫φ_i''² = (β_iℓ)⁴/4` for φ_i(ℓ) = 1: K = EI·diag(0, 3.0906,
/// 121.3797).
pub const MODAL_STIFFNESS_PER_EI: [f64; 2] = [3.0906, 121.3797];

/// The book's ε of EI **[rec]**: ε² = 1/k_min with k_min = 3.0906·EI.
pub fn epsilon_of_ei(ei: f64) -> f64 {
    (1.0 / (MODAL_STIFFNESS_PER_EI[0] * ei)).sqrt()
}
