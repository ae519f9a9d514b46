//! The pipeline's configuration file: one table per stage with PCL's parameter names,
//! read and written by serde. Missing keys keep the `Default` values below (the thesis's
//! chain, docs/pipeline.md); unknown stages and keys are refused; `--print-config` is
//! the serialised `Default`, so the printed defaults cannot drift from the code.
//!
//! This file only turns text into parameters (`PipelineConfig`); it runs nothing.

use super::euclidean_cluster::ClusterParams;
use super::pipeline::{NeighborMethod, PipelineConfig};
use super::prism::PrismParams;
use super::ransac_plane::PlaneParams;
use crate::config::{number, numbers, whole, OneOrThree};
use crate::error::{Error, Result};
use crate::filter::{
    Axis, CropBoxParams, MlsParams, NormalParams, PassThroughParams, RadiusOutlierParams, SorParams, Upsampling,
    VoxelGridParams, VoxelMode,
};
use serde::{Deserialize, Serialize};

/// The file as written: one table per stage, in the order the chain runs them.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PipelineFile {
    pub neighbors: NeighborsSection,
    pub passthrough: PassThroughSection,
    pub crop_box: CropBoxSection,
    pub sor: SorSection,
    pub radius_outlier: RadiusOutlierSection,
    pub mls: MlsSection,
    pub voxel_grid: VoxelGridSection,
    pub normals: NormalsSection,
    pub plane: PlaneSection,
    pub prism: PrismSection,
    pub cluster: ClusterSection,
}

/// The stages' table names, in chain order (what `set` accepts before the dot).
pub const STAGES: [&str; 11] = [
    "neighbors",
    "passthrough",
    "crop_box",
    "sor",
    "radius_outlier",
    "mls",
    "voxel_grid",
    "normals",
    "plane",
    "prism",
    "cluster",
];

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum NeighborKind {
    Kdtree,
    Graph,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct NeighborsSection {
    pub method: NeighborKind,
    #[serde(deserialize_with = "whole")]
    pub v: usize,
}

impl Default for NeighborsSection {
    fn default() -> Self {
        NeighborsSection {
            method: NeighborKind::Kdtree,
            v: 10,
        }
    }
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PassThroughSection {
    pub enabled: bool,
    pub field: String,
    #[serde(deserialize_with = "numbers")]
    pub limits: [f64; 2],
    pub negative: bool,
}

impl Default for PassThroughSection {
    fn default() -> Self {
        PassThroughSection {
            enabled: false,
            field: "z".into(),
            limits: [-1e9, 1e9],
            negative: false,
        }
    }
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CropBoxSection {
    pub enabled: bool,
    #[serde(deserialize_with = "numbers")]
    pub min: [f64; 3],
    #[serde(deserialize_with = "numbers")]
    pub max: [f64; 3],
    pub negative: bool,
}

impl Default for CropBoxSection {
    fn default() -> Self {
        CropBoxSection {
            enabled: false,
            min: [-1.0; 3],
            max: [1.0; 3],
            negative: false,
        }
    }
}

/// SOR only removes clear outliers (k = 20, 3σ).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SorSection {
    pub enabled: bool,
    #[serde(deserialize_with = "whole")]
    pub mean_k: usize,
    #[serde(deserialize_with = "number")]
    pub stddev_mul: f64,
    pub negative: bool,
}

impl Default for SorSection {
    fn default() -> Self {
        SorSection {
            enabled: true,
            mean_k: 20,
            stddev_mul: 3.0,
            negative: false,
        }
    }
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RadiusOutlierSection {
    pub enabled: bool,
    #[serde(deserialize_with = "number")]
    pub radius: f64,
    #[serde(deserialize_with = "whole")]
    pub min_neighbors: usize,
    pub negative: bool,
}

impl Default for RadiusOutlierSection {
    fn default() -> Self {
        RadiusOutlierSection {
            enabled: false,
            radius: 0.01,
            min_neighbors: 5,
            negative: false,
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum UpsamplingKind {
    None,
    SampleLocalPlane,
}

/// MLS spans two rays (1.5 cm).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MlsSection {
    pub enabled: bool,
    #[serde(deserialize_with = "number")]
    pub search_radius: f64,
    #[serde(deserialize_with = "whole")]
    pub polynomial_order: usize,
    pub upsampling: UpsamplingKind,
    #[serde(deserialize_with = "number")]
    pub upsampling_radius: f64,
    #[serde(deserialize_with = "number")]
    pub upsampling_step: f64,
}

impl Default for MlsSection {
    fn default() -> Self {
        MlsSection {
            enabled: true,
            search_radius: 0.015,
            polynomial_order: 2,
            upsampling: UpsamplingKind::None,
            upsampling_radius: 0.005,
            upsampling_step: 0.003,
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DownsampleKind {
    Centroid,
    Center,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct VoxelGridSection {
    pub enabled: bool,
    /// One edge for all axes, or three.
    pub leaf: OneOrThree,
    pub downsample: DownsampleKind,
    #[serde(deserialize_with = "whole")]
    pub min_points_per_voxel: usize,
}

impl Default for VoxelGridSection {
    fn default() -> Self {
        VoxelGridSection {
            enabled: true,
            leaf: OneOrThree::One(0.003),
            downsample: DownsampleKind::Centroid,
            min_points_per_voxel: 0,
        }
    }
}

/// `radius_search` > 0 takes a radius, else `k_search` neighbours.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct NormalsSection {
    pub enabled: bool,
    #[serde(deserialize_with = "whole")]
    pub k_search: usize,
    #[serde(deserialize_with = "number")]
    pub radius_search: f64,
}

impl Default for NormalsSection {
    fn default() -> Self {
        NormalsSection {
            enabled: false,
            k_search: 20,
            radius_search: 0.0,
        }
    }
}

/// The plane threshold covers the sensor's noise and per-scan bias (12 mm); an `axis`
/// other than zero constrains the normal to within `eps_angle_deg` of it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PlaneSection {
    pub enabled: bool,
    #[serde(deserialize_with = "number")]
    pub threshold: f64,
    #[serde(deserialize_with = "whole")]
    pub iterations: usize,
    #[serde(deserialize_with = "number")]
    pub probability: f64,
    /// Planes to take out (the first is the table).
    #[serde(deserialize_with = "whole")]
    pub count: usize,
    pub optimize: bool,
    #[serde(deserialize_with = "numbers")]
    pub axis: [f64; 3],
    #[serde(deserialize_with = "number")]
    pub eps_angle_deg: f64,
    #[serde(deserialize_with = "whole")]
    pub seed: usize,
}

impl Default for PlaneSection {
    fn default() -> Self {
        PlaneSection {
            enabled: true,
            threshold: 0.012,
            iterations: 1000,
            probability: 0.99,
            count: 1,
            optimize: true,
            axis: [0.0; 3],
            eps_angle_deg: 10.0,
            seed: 0,
        }
    }
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PrismSection {
    pub enabled: bool,
    #[serde(deserialize_with = "number")]
    pub height_min: f64,
    #[serde(deserialize_with = "number")]
    pub height_max: f64,
}

impl Default for PrismSection {
    fn default() -> Self {
        PrismSection {
            enabled: true,
            height_min: 0.01,
            height_max: 0.5,
        }
    }
}

/// Clusters bridge occlusion gaps up to 3 cm (objects stand ≥ 5 cm apart).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ClusterSection {
    pub enabled: bool,
    #[serde(deserialize_with = "number")]
    pub tolerance: f64,
    #[serde(deserialize_with = "whole")]
    pub min_size: usize,
    #[serde(deserialize_with = "whole")]
    pub max_size: usize,
}

impl Default for ClusterSection {
    fn default() -> Self {
        ClusterSection {
            enabled: true,
            tolerance: 0.03,
            min_size: 100,
            max_size: 10_000_000,
        }
    }
}

impl PipelineFile {
    /// Parses a configuration file's text; `file` names it in messages.
    pub fn from_toml_str(text: &str, file: &str) -> Result<Self> {
        toml::from_str(text).map_err(|e| Error::toml(file, text, &e))
    }

    /// The file as TOML, written by the serializer.
    pub fn to_toml_string(&self) -> String {
        toml::to_string(self).unwrap_or_else(|e| format!("# not serialisable: {e}\n"))
    }

    /// Sets `STAGE.PARAM` to `value` (TOML syntax; a bare word is a string).
    pub fn set(&mut self, key: &str, value: &str) -> Result<()> {
        let bad = |m: String| Error::Config {
            file: "--set".into(),
            msg: m,
        };
        let (stage, param) = key
            .split_once('.')
            .ok_or_else(|| bad(format!("'{key}' is not STAGE.PARAM")))?;
        let parsed: toml::Value = match format!("x = {value}").parse::<toml::Table>() {
            Ok(mut t) => t.remove("x").unwrap_or(toml::Value::String(value.to_string())),
            Err(_) => toml::Value::String(value.to_string()),
        };
        let mut raw = toml::Table::try_from(&*self).map_err(|e| bad(e.to_string()))?;
        let Some(toml::Value::Table(dst)) = raw.get_mut(stage) else {
            return Err(bad(format!("unknown stage '{stage}' (stages: {})", STAGES.join(", "))));
        };
        if !dst.contains_key(param) {
            let known: Vec<&str> = dst.keys().map(String::as_str).collect();
            return Err(bad(format!(
                "{stage}.{param}: unknown parameter (known: {})",
                known.join(", ")
            )));
        }
        dst.insert(param.to_string(), parsed);
        *self = PipelineFile::deserialize(toml::Value::Table(raw))
            .map_err(|e| bad(format!("{stage}.{param}: {}", Error::toml_message(&e))))?;
        Ok(())
    }

    /// The stages' parameters (what the chain runs), checked beyond their types.
    pub fn resolve(&self, file: &str) -> Result<PipelineConfig> {
        let err = |key: &str, what: String| Error::Config {
            file: file.into(),
            msg: format!("{key}: {what}"),
        };
        let p = &self.passthrough;
        let passthrough = match p.enabled {
            false => None,
            true => Some(PassThroughParams {
                axis: Axis::parse(&p.field).map_err(|e| err("passthrough.field", e.to_string()))?,
                min: p.limits[0],
                max: p.limits[1],
                negative: p.negative,
            }),
        };
        let c = &self.crop_box;
        let crop_box = c.enabled.then_some(CropBoxParams {
            min: c.min,
            max: c.max,
            negative: c.negative,
        });
        let neighbors = match self.neighbors.method {
            NeighborKind::Kdtree => NeighborMethod::KdTree,
            NeighborKind::Graph => {
                let v = self.neighbors.v;
                if v == 0 || v > crate::neighbors::MAX_V {
                    return Err(err(
                        "neighbors.v",
                        format!("must be in 1..={}", crate::neighbors::MAX_V),
                    ));
                }
                NeighborMethod::Graph { v }
            }
        };
        let s = &self.sor;
        let sor = s.enabled.then_some(SorParams {
            mean_k: s.mean_k,
            stddev_mul: s.stddev_mul,
            negative: s.negative,
        });
        let r = &self.radius_outlier;
        let radius_outlier = r.enabled.then_some(RadiusOutlierParams {
            radius: r.radius,
            min_neighbors: r.min_neighbors,
            negative: r.negative,
        });
        let m = &self.mls;
        let mls = m.enabled.then_some(MlsParams {
            search_radius: m.search_radius,
            polynomial_order: m.polynomial_order,
            upsampling: match m.upsampling {
                UpsamplingKind::None => Upsampling::None,
                UpsamplingKind::SampleLocalPlane => Upsampling::SampleLocalPlane {
                    radius: m.upsampling_radius,
                    step: m.upsampling_step,
                },
            },
        });
        let v = &self.voxel_grid;
        let voxel_grid = v.enabled.then_some(VoxelGridParams {
            leaf: v.leaf.xyz(),
            mode: match v.downsample {
                DownsampleKind::Centroid => VoxelMode::Centroid,
                DownsampleKind::Center => VoxelMode::Center,
            },
            min_points_per_voxel: v.min_points_per_voxel,
            filter: None,
        });
        let n = &self.normals;
        let normals = n.enabled.then_some(if n.radius_search > 0.0 {
            NormalParams::Radius(n.radius_search)
        } else {
            NormalParams::K(n.k_search)
        });
        let pl = &self.plane;
        let constrained = pl.axis.iter().any(|v| *v != 0.0);
        let plane = pl.enabled.then_some(PlaneParams {
            threshold: pl.threshold,
            iterations: pl.iterations,
            probability: pl.probability,
            optimize: pl.optimize,
            axis: constrained.then(|| (pl.axis, pl.eps_angle_deg.to_radians())),
            seed: pl.seed as u64,
        });
        let pr = &self.prism;
        let prism = pr.enabled.then_some(PrismParams {
            height_min: pr.height_min,
            height_max: pr.height_max,
        });
        let cl = &self.cluster;
        let cluster = cl.enabled.then_some(ClusterParams {
            tolerance: cl.tolerance,
            min_size: cl.min_size,
            max_size: cl.max_size,
        });
        Ok(PipelineConfig {
            passthrough,
            crop_box,
            sor,
            radius_outlier,
            mls,
            voxel_grid,
            normals,
            plane,
            plane_count: if pl.enabled { pl.count } else { 0 },
            prism,
            cluster,
            neighbors,
            file: self.clone(),
        })
    }
}
