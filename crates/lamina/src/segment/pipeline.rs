//! The point-processing chain of the thesis (Table 3.1), configured by a TOML file:
//! passthrough → crop_box → sor → radius_outlier → mls → voxel_grid → normals →
//! plane (× count) → prism → cluster. Each stage can be switched off (`STAGE.enabled`),
//! parameters carry PCL's names, and `set("voxel_grid.leaf", "0.02")` overrides one.
//!
//! The first plane found is the table; its normal is turned toward the sensor (the
//! mean viewpoint, or the origin for clouds without viewpoints). The prism keeps what
//! stands on it; clusters are cut from the points that are left.

use super::config::PipelineFile;
use super::euclidean_cluster::{euclidean_clusters, ClusterParams};
use super::hull::convex_hull_2d;
use super::prism::{plane_basis, polygonal_prism, project_on_plane, uv, PrismParams};
use super::ransac_plane::{ransac_plane, Plane, PlaneParams};
use crate::error::{Error, Result};
use crate::filter::{
    crop_box, estimate_normals, moving_least_squares, pass_through, radius_outlier, statistical_outlier, voxel_grid,
    CropBoxParams, MlsParams, NormalParams, PassThroughParams, RadiusOutlierParams, SorParams, Upsampling,
    VoxelGridParams,
};
use crate::geom::Cloud;
use crate::neighbors::{GraphParams, KdTree, NeighborSearch, ProximityGraph};
use std::time::Instant;

/// Which neighbour structure the stages use (`[neighbors] method`); both are exact, so
/// every stage gives the same result on either.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum NeighborMethod {
    KdTree,
    /// lamina's proximity graph, built scan by scan when the cloud knows its scans, with
    /// v = the stage's k (SOR, normals) or `neighbors.v`.
    Graph {
        v: usize,
    },
}

/// Every stage's switch and parameters. `Default` is the thesis's chain, tuned for LMS400
/// sweeps of table-top objects (0.5° rays, ~1 cm apart across the fan at 1.1 m): SOR only
/// removes clear outliers (k = 20, 3σ), MLS spans two rays (1.5 cm), the plane threshold
/// covers the sensor's noise and per-scan bias (12 mm), clusters bridge occlusion gaps up
/// to 3 cm (objects stand ≥ 5 cm apart). docs/pipeline.md gives the reasons.
#[derive(Debug, Clone, PartialEq)]
pub struct PipelineConfig {
    pub passthrough: Option<PassThroughParams>,
    pub crop_box: Option<CropBoxParams>,
    pub sor: Option<SorParams>,
    pub radius_outlier: Option<RadiusOutlierParams>,
    pub mls: Option<MlsParams>,
    pub voxel_grid: Option<VoxelGridParams>,
    pub normals: Option<NormalParams>,
    pub plane: Option<PlaneParams>,
    /// Planes to take out (the first is the table).
    pub plane_count: usize,
    pub prism: Option<PrismParams>,
    pub cluster: Option<ClusterParams>,
    pub neighbors: NeighborMethod,
    /// The file the configuration was read from (kept for `set` and reports).
    pub(super) file: PipelineFile,
}

impl Default for PipelineConfig {
    fn default() -> Self {
        PipelineFile::default()
            .resolve("defaults")
            .expect("the built-in defaults are valid")
    }
}

impl PipelineConfig {
    /// Parses a configuration; stages and keys not given keep their defaults, unknown
    /// ones are errors (`PipelineFile`).
    pub fn from_toml_str(text: &str, file: &str) -> Result<Self> {
        PipelineFile::from_toml_str(text, file)?.resolve(file)
    }

    /// Sets one parameter, `STAGE.PARAM=VALUE` style (`VALUE` in TOML syntax; bare words
    /// are taken as strings).
    pub fn set(&mut self, key: &str, value: &str) -> Result<()> {
        let mut f = self.file.clone();
        f.set(key, value)?;
        *self = f.resolve("--set")?;
        Ok(())
    }

    /// The effective configuration as TOML (the file it was read from, with `set`s).
    pub fn to_toml_string(&self) -> String {
        self.file.to_toml_string()
    }

    /// The neighbour structure over `cloud`'s points (a stage asking for k neighbours
    /// of each point passes `k`, so that the graph keeps that many per node).
    fn search(&self, cloud: &Cloud, k: usize) -> Result<Box<dyn NeighborSearch>> {
        Ok(match self.neighbors {
            NeighborMethod::KdTree => Box::new(KdTree::build(&cloud.points)),
            NeighborMethod::Graph { v } => {
                let v = if k > 0 { k.min(crate::neighbors::MAX_V) } else { v };
                Box::new(ProximityGraph::from_cloud(
                    cloud,
                    GraphParams {
                        v,
                        ..Default::default()
                    },
                )?)
            }
        })
    }
}

/// One stage's bookkeeping.
#[derive(Debug, Clone, PartialEq)]
pub struct StageReport {
    pub name: String,
    pub points_in: usize,
    pub points_out: usize,
    pub seconds: f64,
}

/// A plane taken out of the cloud.
#[derive(Debug, Clone, PartialEq)]
pub struct PlaneReport {
    pub plane: Plane,
    pub inliers: usize,
    /// RMS of the inliers' distances to the plane (metres): the table's "thickness".
    pub rms: f64,
}

/// What the chain produced.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct PipelineResult {
    /// The cloud after the filters (before planes were taken out).
    pub filtered: Cloud,
    pub planes: Vec<PlaneReport>,
    /// Inliers of the first plane (the table), with its attributes.
    pub table: Option<Cloud>,
    /// The table's convex hull on its plane (points in order around it).
    pub table_hull: Vec<[f64; 3]>,
    /// One cloud per cluster, largest first.
    pub clusters: Vec<Cloud>,
    pub stages: Vec<StageReport>,
}

fn stage<T>(
    report: &mut Vec<StageReport>,
    name: &str,
    n_in: usize,
    f: impl FnOnce() -> Result<(T, usize)>,
) -> Result<T> {
    let t0 = Instant::now();
    let (v, n_out) = f()?;
    report.push(StageReport {
        name: name.into(),
        points_in: n_in,
        points_out: n_out,
        seconds: t0.elapsed().as_secs_f64(),
    });
    Ok(v)
}

/// Runs the configured chain on `cloud`.
///
/// # Errors
/// A stage's parameter errors; `Error::Invalid` for an empty cloud (after dropping
/// non-finite points) — a plane or a cluster that is not there is an empty result, not an
/// error.
pub fn run_pipeline(cloud: &Cloud, cfg: &PipelineConfig) -> Result<PipelineResult> {
    cloud.validate()?;
    let mut rep = vec![];
    let finite: Vec<usize> = (0..cloud.len())
        .filter(|&i| crate::filter::finite(&cloud.points[i]))
        .collect();
    if finite.is_empty() {
        return Err(Error::invalid("the cloud has no finite point"));
    }
    let mut c = if finite.len() == cloud.len() {
        cloud.clone()
    } else {
        cloud.select(&finite)
    };
    if let Some(p) = &cfg.passthrough {
        let n = c.len();
        c = stage(&mut rep, "passthrough", n, || {
            let k = pass_through(&c.points, p)?;
            Ok((c.select(&k), k.len()))
        })?;
    }
    if let Some(p) = &cfg.crop_box {
        let n = c.len();
        c = stage(&mut rep, "crop_box", n, || {
            let k = crop_box(&c.points, p)?;
            Ok((c.select(&k), k.len()))
        })?;
    }
    if let Some(p) = &cfg.sor {
        let n = c.len();
        c = stage(&mut rep, "sor", n, || {
            let s = cfg.search(&c, p.mean_k + 1)?;
            let k = statistical_outlier(&c.points, s.as_ref(), p)?.kept;
            Ok((c.select(&k), k.len()))
        })?;
    }
    if let Some(p) = &cfg.radius_outlier {
        let n = c.len();
        c = stage(&mut rep, "radius_outlier", n, || {
            let s = cfg.search(&c, 0)?;
            let k = radius_outlier(&c.points, s.as_ref(), p)?;
            Ok((c.select(&k), k.len()))
        })?;
    }
    if let Some(p) = &cfg.mls {
        let n = c.len();
        c = stage(&mut rep, "mls", n, || {
            let s = cfg.search(&c, 0)?;
            let m = moving_least_squares(&c.points, s.as_ref(), p)?;
            let src: Vec<usize> = m.source.iter().map(|&i| i as usize).collect();
            let mut out = c.select(&src);
            out.points = m.points;
            out.normals = Some(m.normals);
            out.curvature = Some(m.curvature);
            if !matches!(p.upsampling, Upsampling::None) {
                out.scan = None;
                out.ray = None;
            }
            let k = out.len();
            Ok((out, k))
        })?;
    }
    if let Some(p) = &cfg.voxel_grid {
        let n = c.len();
        c = stage(&mut rep, "voxel_grid", n, || {
            let v = voxel_grid(&c, p)?;
            let k = v.len();
            Ok((v, k))
        })?;
    }
    if let Some(p) = &cfg.normals {
        let n = c.len();
        stage(&mut rep, "normals", n, || {
            let kn = match p {
                NormalParams::K(k) => *k,
                NormalParams::Radius(_) => 0,
            };
            let s = cfg.search(&c, kn)?;
            let nm = estimate_normals(&c.points, s.as_ref(), p, c.viewpoints.as_deref(), [0.0; 3])?;
            c.normals = Some(nm.normals);
            c.curvature = Some(nm.curvature);
            Ok(((), n))
        })?;
    }
    let mut res = PipelineResult {
        filtered: c.clone(),
        ..Default::default()
    };
    // planes
    let mut rest: Vec<usize> = (0..c.len()).collect();
    if let Some(p) = &cfg.plane {
        for k in 0..cfg.plane_count {
            let n = rest.len();
            let found = stage(&mut rep, &format!("plane_{k}"), n, || {
                let pp = PlaneParams {
                    seed: p.seed.wrapping_add(k as u64),
                    ..*p
                };
                let r = ransac_plane(&c.points, &rest, &pp)?;
                let left = n - r.as_ref().map_or(0, |(_, i)| i.len());
                Ok((r, left))
            })?;
            let Some((mut plane, inl)) = found else { break };
            // turn the normal toward the sensor
            let vp = c.viewpoints.as_ref().map_or([0.0; 3], |v| {
                let mut m = [0.0; 3];
                for i in &inl {
                    for a in 0..3 {
                        m[a] += v[*i][a] / inl.len() as f64;
                    }
                }
                m
            });
            if plane.distance(&vp) < 0.0 {
                plane = plane.flipped();
            }
            let rms =
                (inl.iter().map(|&i| plane.distance(&c.points[i]).powi(2)).sum::<f64>() / inl.len() as f64).sqrt();
            if k == 0 {
                res.table = Some(c.select(&inl));
                let proj = project_on_plane(&inl.iter().map(|&i| c.points[i]).collect::<Vec<_>>(), &plane);
                let (u, v) = plane_basis(&plane);
                let uv: Vec<[f64; 2]> = proj.iter().map(|q| uv(q, &u, &v)).collect();
                res.table_hull = convex_hull_2d(&uv).into_iter().map(|i| proj[i]).collect();
            }
            let mut is_in = vec![false; c.len()];
            for &i in &inl {
                is_in[i] = true;
            }
            rest.retain(|&i| !is_in[i]);
            res.planes.push(PlaneReport {
                plane,
                inliers: inl.len(),
                rms,
            });
        }
    }
    if let (Some(p), Some(first)) = (&cfg.prism, res.planes.first()) {
        if res.table_hull.len() >= 3 {
            let n = rest.len();
            let pl = first.plane;
            rest = stage(&mut rep, "prism", n, || {
                let k = polygonal_prism(&c.points, &rest, &pl, &res.table_hull, p)?;
                let m = k.len();
                Ok((k, m))
            })?;
        }
    }
    if let Some(p) = &cfg.cluster {
        let n = rest.len();
        let clusters = stage(&mut rep, "cluster", n, || {
            // the search needs the candidates' points (and scan order for the graph) only
            let sub = Cloud {
                points: rest.iter().map(|&i| c.points[i]).collect(),
                scan: c.scan.as_ref().map(|s| rest.iter().map(|&i| s[i]).collect()),
                ..Default::default()
            };
            let s = cfg.search(&sub, 0)?;
            let cl = euclidean_clusters(&c.points, &rest, s.as_ref(), p)?;
            let m = cl.iter().map(Vec::len).sum();
            Ok((cl, m))
        })?;
        res.clusters = clusters.iter().map(|ix| c.select(ix)).collect();
    }
    res.stages = rep;
    Ok(res)
}
