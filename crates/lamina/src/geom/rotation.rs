//! Rotation matrices from and to ZYZ Euler angles, roll-pitch-yaw and quaternions.

use nalgebra::{Matrix3, Quaternion, Rotation3, UnitQuaternion};

/// Rotation by `a` radians about x.
pub fn rot_x(a: f64) -> Matrix3<f64> {
    let (s, c) = a.sin_cos();
    Matrix3::new(1.0, 0.0, 0.0, 0.0, c, -s, 0.0, s, c)
}

/// Rotation by `a` radians about y.
pub fn rot_y(a: f64) -> Matrix3<f64> {
    let (s, c) = a.sin_cos();
    Matrix3::new(c, 0.0, s, 0.0, 1.0, 0.0, -s, 0.0, c)
}

/// Rotation by `a` radians about z.
pub fn rot_z(a: f64) -> Matrix3<f64> {
    let (s, c) = a.sin_cos();
    Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0)
}

/// ZYZ Euler angles (Comau convention, radians) to a rotation: R = Rz(α)·Ry(β)·Rz(γ).
///
/// # Example
/// ```
/// use lamina::frames::{zyz_to_matrix, rot_y};
/// let r = zyz_to_matrix(0.0, 0.5, 0.0);
/// assert!((r - rot_y(0.5)).norm() < 1e-15);
/// ```
pub fn zyz_to_matrix(alpha: f64, beta: f64, gamma: f64) -> Matrix3<f64> {
    rot_z(alpha) * rot_y(beta) * rot_z(gamma)
}

/// Rotation to ZYZ Euler angles `[α, β, γ]` in radians, β ∈ [0, π], α, γ ∈ (−π, π].
///
/// At the singularities (β = 0 or β = π, where only α ± γ is defined) γ is set to 0,
/// so `zyz_to_matrix(matrix_to_zyz(r))` equals `r` everywhere.
pub fn matrix_to_zyz(r: &Matrix3<f64>) -> [f64; 3] {
    let sb = (r[(0, 2)] * r[(0, 2)] + r[(1, 2)] * r[(1, 2)]).sqrt();
    let beta = sb.atan2(r[(2, 2)]);
    if sb > 1e-12 {
        let alpha = r[(1, 2)].atan2(r[(0, 2)]);
        let gamma = r[(2, 1)].atan2(-r[(2, 0)]);
        [alpha, beta, gamma]
    } else if r[(2, 2)] > 0.0 {
        // β = 0: R = Rz(α + γ)
        [r[(1, 0)].atan2(r[(0, 0)]), 0.0, 0.0]
    } else {
        // β = π: R = Rz(α)·Ry(π)·Rz(γ) = [[-c(α-γ), -s(α-γ), 0], [-s(α-γ), c(α-γ), 0], [0, 0, -1]]
        [(-r[(1, 0)]).atan2(-r[(0, 0)]), std::f64::consts::PI, 0.0]
    }
}

/// Roll-pitch-yaw (ROS `tf` convention, radians): R = Rz(yaw)·Ry(pitch)·Rx(roll).
pub fn rpy_to_matrix(roll: f64, pitch: f64, yaw: f64) -> Matrix3<f64> {
    rot_z(yaw) * rot_y(pitch) * rot_x(roll)
}

/// Rotation to `[roll, pitch, yaw]` (radians), pitch ∈ [−π/2, π/2]; at the
/// singularity (pitch = ±π/2) roll is set to 0.
pub fn matrix_to_rpy(r: &Matrix3<f64>) -> [f64; 3] {
    let cp = (r[(0, 0)] * r[(0, 0)] + r[(1, 0)] * r[(1, 0)]).sqrt();
    let pitch = (-r[(2, 0)]).atan2(cp);
    if cp > 1e-12 {
        [r[(2, 1)].atan2(r[(2, 2)]), pitch, r[(1, 0)].atan2(r[(0, 0)])]
    } else {
        // pitch = ±π/2: with roll = 0, R's second column is (−sin yaw, cos yaw, 0)
        [0.0, pitch, (-r[(0, 1)]).atan2(r[(1, 1)])]
    }
}

/// Quaternion `[x, y, z, w]` (ROS order, need not be normalised; must not be zero) to a rotation.
pub fn quaternion_to_matrix(q: [f64; 4]) -> Option<Matrix3<f64>> {
    let n = (q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]).sqrt();
    if !(n.is_finite() && n > 1e-12) {
        return None;
    }
    let uq = UnitQuaternion::from_quaternion(Quaternion::new(q[3], q[0], q[1], q[2]));
    Some(*uq.to_rotation_matrix().matrix())
}

/// Rotation to a unit quaternion `[x, y, z, w]` with w ≥ 0.
pub fn matrix_to_quaternion(r: &Matrix3<f64>) -> [f64; 4] {
    let uq = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(*r));
    let q = uq.quaternion();
    let s = if q.w < 0.0 { -1.0 } else { 1.0 };
    [s * q.i, s * q.j, s * q.k, s * q.w]
}

/// Two unit vectors that make a right-handed orthonormal frame (a, b, d) with the unit
/// vector `d`: a = d × h / |d × h| with h the x axis (the y axis when d is within ≈ 26° of
/// x), b = d × a.
pub fn perpendicular_pair(d: &nalgebra::Vector3<f64>) -> (nalgebra::Vector3<f64>, nalgebra::Vector3<f64>) {
    let h = if d.x.abs() < 0.9 {
        nalgebra::Vector3::x()
    } else {
        nalgebra::Vector3::y()
    };
    let a = d.cross(&h).normalize();
    (a, d.cross(&a))
}
