//! PassThrough (one axis, inclusive limits) and CropBox (an axis-aligned box).

use super::finite;
use crate::error::{Error, Result};

/// A coordinate axis.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Axis {
    X,
    Y,
    Z,
}

impl Axis {
    pub fn index(self) -> usize {
        self as usize
    }
    pub fn parse(s: &str) -> Result<Axis> {
        match s {
            "x" | "X" => Ok(Axis::X),
            "y" | "Y" => Ok(Axis::Y),
            "z" | "Z" => Ok(Axis::Z),
            o => Err(Error::invalid(format!("axis '{o}' is not x, y or z"))),
        }
    }
}

/// PCL `PassThrough`: keep points with `min ≤ p[axis] ≤ max` (or, with `negative`, the
/// others); non-finite points are dropped in both modes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PassThroughParams {
    pub axis: Axis,
    pub min: f64,
    pub max: f64,
    pub negative: bool,
}

impl Default for PassThroughParams {
    fn default() -> Self {
        PassThroughParams {
            axis: Axis::Z,
            min: f64::MIN,
            max: f64::MAX,
            negative: false,
        }
    }
}

/// Indices of the points PassThrough keeps, in order.
///
/// # Errors
/// `Error::Invalid` if a limit is NaN or `min > max`.
pub fn pass_through(points: &[[f64; 3]], p: &PassThroughParams) -> Result<Vec<usize>> {
    if p.min.is_nan() || p.max.is_nan() || p.min > p.max {
        return Err(Error::invalid(format!(
            "pass-through limits [{}, {}] are not an interval",
            p.min, p.max
        )));
    }
    let a = p.axis.index();
    Ok((0..points.len())
        .filter(|&i| {
            let q = &points[i];
            finite(q) && ((q[a] >= p.min && q[a] <= p.max) != p.negative)
        })
        .collect())
}

/// PCL `CropBox` (without its transform): keep points inside `[min, max]` (inclusive,
/// per axis), or the others with `negative`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CropBoxParams {
    pub min: [f64; 3],
    pub max: [f64; 3],
    pub negative: bool,
}

impl Default for CropBoxParams {
    fn default() -> Self {
        CropBoxParams {
            min: [-1.0; 3],
            max: [1.0; 3],
            negative: false,
        }
    }
}

pub fn crop_box(points: &[[f64; 3]], p: &CropBoxParams) -> Result<Vec<usize>> {
    if (0..3).any(|k| p.min[k].is_nan() || p.max[k].is_nan() || p.min[k] > p.max[k]) {
        return Err(Error::invalid(format!("crop box {:?}…{:?} is not a box", p.min, p.max)));
    }
    Ok((0..points.len())
        .filter(|&i| {
            let q = &points[i];
            finite(q) && ((0..3).all(|k| q[k] >= p.min[k] && q[k] <= p.max[k]) != p.negative)
        })
        .collect())
}
