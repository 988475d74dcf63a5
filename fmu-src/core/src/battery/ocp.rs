//! Open-circuit potential fits of both electrodes (value and slope).

/// Anode (MCMB) open-circuit potential U_n(θ) [V] and dU_n/dθ [SPEC §4].
#[inline]
pub fn ocp_anode(theta: f64) -> (f64, f64) {
    let s = theta.sqrt();
    let inv = 1.0 / theta;
    let rs = s * inv; // θ^−½
    let e1 = (0.9 - 15.0 * theta).exp();
    let e2 = (0.4465 * theta - 0.4108).exp();
    let u =
        0.7222 + 0.1387 * theta + 0.029 * s - 0.0172 * inv + 0.0019 * inv * rs + 0.2808 * e1 - 0.7984 * e2;
    let du = 0.1387 + 0.0145 * rs + 0.0172 * inv * inv
        - 0.00285 * inv * inv * rs
        - 15.0 * 0.2808 * e1
        - 0.4465 * 0.7984 * e2;
    (u, du)
}

/// Cathode (LiCoO₂) open-circuit potential U_p(θ) [V] and dU_p/dθ, with y = 1.13θ [SPEC §4].
#[inline]
pub fn ocp_cathode(theta: f64) -> (f64, f64) {
    const N: [f64; 6] = [-4.656, 88.669, -401.119, 342.909, -462.471, 433.434];
    const D: [f64; 6] = [-1.0, 18.933, -79.532, 37.311, -73.083, 95.96];
    let y = 1.13 * theta;
    let z = y * y;
    // Horner in z = y² for the value and d/dz.
    let (mut n, mut dn, mut d, mut dd) = (N[5], 0.0, D[5], 0.0);
    for k in (0..5).rev() {
        dn = dn * z + n;
        n = n * z + N[k];
        dd = dd * z + d;
        d = d * z + D[k];
    }
    let rd = 1.0 / d;
    let u = n * rd;
    // dU/dθ = dU/dz · dz/dy · dy/dθ = (dn − u·dd)/d · 2y · 1.13
    let du = (dn - u * dd) * rd * (2.0 * 1.13) * y;
    (u, du)
}
