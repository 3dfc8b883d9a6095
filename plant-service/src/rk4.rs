//! Classic fourth-order Runge–Kutta over one control period with the input held.

use nalgebra::SVector;

/// Integrates `ẋ = f(t, x)` over `[t, t + h]` with `substeps` equal RK4 steps. Sub-step times
/// are computed as `t + i·(h/substeps)`, never accumulated.
#[inline]
pub fn rk4<const N: usize>(
    f: impl Fn(f64, &SVector<f64, N>) -> SVector<f64, N>,
    t: f64,
    x: &SVector<f64, N>,
    h: f64,
    substeps: u32,
) -> SVector<f64, N> {
    let n = substeps.max(1);
    let dt = h / n as f64;
    let mut x = *x;
    for i in 0..n {
        let ti = t + i as f64 * dt;
        let k1 = f(ti, &x);
        let k2 = f(ti + 0.5 * dt, &(x + k1 * (0.5 * dt)));
        let k3 = f(ti + 0.5 * dt, &(x + k2 * (0.5 * dt)));
        let k4 = f(ti + dt, &(x + k3 * dt));
        x += (k1 + (k2 + k3) * 2.0 + k4) * (dt / 6.0);
    }
    x
}
