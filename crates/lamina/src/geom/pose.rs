//! Rigid transforms: `Pose` (an isometry) to and from 4×4 matrices and ZYZ poses.

use super::rotation::{matrix_to_zyz, zyz_to_matrix};
use crate::error::{Error, Result};
use nalgebra::{Isometry3, Matrix3, Matrix4, Rotation3, Translation3, UnitQuaternion, Vector3};

/// A rigid transform `child → parent`; name variables by their frames
/// (`base_from_tool`, `tool_from_laser`).
pub type Pose = Isometry3<f64>;

/// A pose from a position (metres) and ZYZ angles (radians), as a Comau `ODOM` gives it.
pub fn pose_from_zyz(xyz: [f64; 3], zyz: [f64; 3]) -> Pose {
    let r = zyz_to_matrix(zyz[0], zyz[1], zyz[2]);
    pose_from_parts(&r, xyz)
}

/// `[x, y, z, α, β, γ]` (metres, radians ZYZ) of a pose.
pub fn pose_to_zyz(p: &Pose) -> [f64; 6] {
    let t = p.translation.vector;
    let a = matrix_to_zyz(p.rotation.to_rotation_matrix().matrix());
    [t.x, t.y, t.z, a[0], a[1], a[2]]
}

pub(crate) fn pose_from_parts(r: &Matrix3<f64>, t: [f64; 3]) -> Pose {
    let rot = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(*r));
    Isometry3::from_parts(Translation3::new(t[0], t[1], t[2]), rot)
}

/// The homogeneous 4×4 matrix of a pose.
pub fn pose_to_matrix4(p: &Pose) -> Matrix4<f64> {
    p.to_homogeneous()
}

/// A pose from a 4×4 matrix, checking that it is rigid: the rotation block orthonormal
/// with determinant +1 within `tol`, the last row `0 0 0 1`.
///
/// # Errors
/// `Error::Invalid` naming the defect (non-finite entry, not orthonormal, reflection,
/// bad last row).
pub fn pose_from_matrix4(m: &Matrix4<f64>, tol: f64) -> Result<Pose> {
    if !super::all_finite(m.as_slice()) {
        return Err(Error::invalid("transform matrix has a non-finite entry"));
    }
    let last = [m[(3, 0)], m[(3, 1)], m[(3, 2)], m[(3, 3)]];
    if (last[0].abs() + last[1].abs() + last[2].abs() + (last[3] - 1.0).abs()) > tol {
        return Err(Error::invalid(format!(
            "transform matrix last row is {last:?}, expected [0, 0, 0, 1]"
        )));
    }
    let r: Matrix3<f64> = m.fixed_view::<3, 3>(0, 0).into_owned();
    let err = (r.transpose() * r - Matrix3::identity()).abs().max();
    if err > tol {
        return Err(Error::invalid(format!(
            "rotation block is not orthonormal (|RᵀR − I| = {err:.3e} > {tol:.1e})"
        )));
    }
    if r.determinant() < 0.0 {
        return Err(Error::invalid(
            "rotation block has determinant −1 (a reflection, not a rotation)",
        ));
    }
    let t = Vector3::new(m[(0, 3)], m[(1, 3)], m[(2, 3)]);
    Ok(pose_from_parts(&r, [t.x, t.y, t.z]))
}

/// The pose a fraction `f` of the way from `a` to `b`: the position linearly, the
/// orientation along the shortest arc at constant rate (slerp; `a`'s orientation when the
/// two are opposite, where the arc is not unique). `f` outside 0..=1 extrapolates the
/// position and clamps nothing.
pub fn pose_lerp(a: &Pose, b: &Pose, f: f64) -> Pose {
    let p = a.translation.vector.lerp(&b.translation.vector, f);
    let q = a.rotation.try_slerp(&b.rotation, f, 1e-12).unwrap_or(a.rotation);
    Isometry3::from_parts(Translation3::from(p), q)
}
