//! The point-processing chain of the thesis (Table 3.1), configured by a TOML file:
//! passthrough → crop_box → sor → radius_outlier → mls → voxel_grid → normals →
//! plane (× count) → prism → cluster. Each stage can be switched off (`STAGE.enabled`),
//! parameters carry PCL's names, and `set("voxel_grid.leaf", "0.02")` overrides one.
//!
//! The first plane found is the table; its normal is turned toward the sensor (the
//! mean viewpoint, or the origin for clouds without viewpoints). The prism keeps what
//! stands on it; clusters are cut from the points that are left.

use super::euclidean_cluster::{euclidean_clusters, ClusterParams};
use super::hull::convex_hull_2d;
use super::prism::{plane_basis, polygonal_prism, project_on_plane, uv, PrismParams};
use super::ransac_plane::{ransac_plane, Plane, PlaneParams};
use crate::error::{Error, Result};
use crate::filter::{
    crop_box, estimate_normals, moving_least_squares, pass_through, radius_outlier, statistical_outlier, voxel_grid,
    Axis, CropBoxParams, MlsParams, NormalParams, PassThroughParams, RadiusOutlierParams, SorParams, Upsampling,
    VoxelGridParams, VoxelMode,
};
use crate::geom::Cloud;
use crate::neighbors::{GraphParams, KdTree, NeighborSearch, ProximityGraph};
use crate::toml_value::num;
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
    /// The TOML table the configuration was read from (kept for `set` and reports).
    raw: toml::Table,
}

const STAGES: [&str; 10] = [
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

const DEFAULT_TOML: &str = r#"
[neighbors]
method = "kdtree"
v = 10

[passthrough]
enabled = false
field = "z"
limits = [-1e9, 1e9]
negative = false

[crop_box]
enabled = false
min = [-1.0, -1.0, -1.0]
max = [1.0, 1.0, 1.0]
negative = false

[sor]
enabled = true
mean_k = 20
stddev_mul = 3.0
negative = false

[radius_outlier]
enabled = false
radius = 0.01
min_neighbors = 5
negative = false

[mls]
enabled = true
search_radius = 0.015
polynomial_order = 2
upsampling = "none"
upsampling_radius = 0.005
upsampling_step = 0.003

[voxel_grid]
enabled = true
leaf = 0.003
downsample = "centroid"
min_points_per_voxel = 0

[normals]
enabled = false
k_search = 20
radius_search = 0.0

[plane]
enabled = true
threshold = 0.012
iterations = 1000
probability = 0.99
count = 1
optimize = true
axis = [0.0, 0.0, 0.0]
eps_angle_deg = 10.0
seed = 0

[prism]
enabled = true
height_min = 0.01
height_max = 0.5

[cluster]
enabled = true
tolerance = 0.03
min_size = 100
max_size = 10000000
"#;

impl Default for PipelineConfig {
    fn default() -> Self {
        let raw: toml::Table = DEFAULT_TOML.parse().expect("the built-in defaults parse");
        PipelineConfig::from_table(raw, "defaults").expect("the built-in defaults are valid")
    }
}

struct Reader<'a> {
    t: &'a toml::Table,
    stage: &'a str,
    file: &'a str,
}

impl Reader<'_> {
    fn err(&self, key: &str, what: &str) -> Error {
        Error::Config {
            file: self.file.into(),
            msg: format!("{}.{key}: {what}", self.stage),
        }
    }
    fn get(&self, key: &str) -> Result<&toml::Value> {
        self.t.get(key).ok_or_else(|| self.err(key, "missing"))
    }
    fn f(&self, key: &str) -> Result<f64> {
        num(self.get(key)?)
            .filter(|x| !x.is_nan())
            .ok_or_else(|| self.err(key, "must be a number"))
    }
    fn u(&self, key: &str) -> Result<usize> {
        match self.get(key)? {
            toml::Value::Integer(i) if *i >= 0 => Ok(*i as usize),
            _ => Err(self.err(key, "must be a whole number ≥ 0")),
        }
    }
    fn b(&self, key: &str) -> Result<bool> {
        self.get(key)?
            .as_bool()
            .ok_or_else(|| self.err(key, "must be true or false"))
    }
    fn s(&self, key: &str) -> Result<&str> {
        self.get(key)?.as_str().ok_or_else(|| self.err(key, "must be a string"))
    }
    fn v<const N: usize>(&self, key: &str) -> Result<[f64; N]> {
        match self.get(key)? {
            toml::Value::Array(a) if a.len() == N => {
                let mut o = [0.0; N];
                for (x, v) in o.iter_mut().zip(a) {
                    *x = num(v).ok_or_else(|| self.err(key, &format!("must be {N} numbers")))?;
                }
                Ok(o)
            }
            _ => Err(self.err(key, &format!("must be {N} numbers"))),
        }
    }
    /// A scalar or a 3-vector.
    fn v3_or_f(&self, key: &str) -> Result<[f64; 3]> {
        match self.get(key)? {
            toml::Value::Array(_) => self.v::<3>(key),
            v => num(v)
                .map(|x| [x; 3])
                .ok_or_else(|| self.err(key, "must be a number or 3 numbers")),
        }
    }
}

impl PipelineConfig {
    /// Parses a configuration; stages and keys not given keep their defaults, unknown
    /// ones are errors.
    pub fn from_toml_str(text: &str, file: &str) -> Result<Self> {
        let user: toml::Table = text.parse().map_err(|e: toml::de::Error| Error::Config {
            file: file.into(),
            msg: e.to_string(),
        })?;
        let mut raw: toml::Table = DEFAULT_TOML.parse().expect("defaults parse");
        for (stage, v) in user {
            let Some(toml::Value::Table(dst)) = raw.get_mut(&stage) else {
                return Err(Error::Config {
                    file: file.into(),
                    msg: format!("unknown stage [{stage}] (stages: {})", STAGES.join(", ")),
                });
            };
            let toml::Value::Table(src) = v else {
                return Err(Error::Config {
                    file: file.into(),
                    msg: format!("[{stage}] must be a table"),
                });
            };
            for (k, x) in src {
                if !dst.contains_key(&k) {
                    let known: Vec<&String> = dst.keys().collect();
                    return Err(Error::Config {
                        file: file.into(),
                        msg: format!("{stage}.{k}: unknown parameter (known: {known:?})"),
                    });
                }
                dst.insert(k, x);
            }
        }
        Self::from_table(raw, file)
    }

    /// Sets one parameter, `STAGE.PARAM=VALUE` style (`VALUE` in TOML syntax; bare words
    /// are taken as strings).
    pub fn set(&mut self, key: &str, value: &str) -> Result<()> {
        let bad = |m: String| Error::Config {
            file: "--set".into(),
            msg: m,
        };
        let (stage, param) = key
            .split_once('.')
            .ok_or_else(|| bad(format!("'{key}' is not STAGE.PARAM")))?;
        let parsed: toml::Value = match format!("x = {value}").parse::<toml::Table>() {
            Ok(mut t) => t.remove("x").expect("just parsed"),
            Err(_) => toml::Value::String(value.to_string()),
        };
        let mut raw = self.raw.clone();
        let Some(toml::Value::Table(dst)) = raw.get_mut(stage) else {
            return Err(bad(format!("unknown stage '{stage}' (stages: {})", STAGES.join(", "))));
        };
        if !dst.contains_key(param) {
            return Err(bad(format!("{stage}.{param}: unknown parameter")));
        }
        dst.insert(param.to_string(), parsed);
        *self = Self::from_table(raw, "--set")?;
        Ok(())
    }

    /// The effective configuration as TOML.
    pub fn to_toml_string(&self) -> String {
        toml::to_string(&self.raw).unwrap_or_default()
    }

    fn from_table(raw: toml::Table, file: &str) -> Result<Self> {
        let stage = |name: &'static str| -> Result<Option<Reader>> {
            let t = raw
                .get(name)
                .and_then(|v| v.as_table())
                .expect("every stage has defaults");
            let r = Reader { t, stage: name, file };
            Ok(if r.b("enabled")? { Some(r) } else { None })
        };
        let passthrough = match stage("passthrough")? {
            None => None,
            Some(r) => {
                let l = r.v::<2>("limits")?;
                Some(PassThroughParams {
                    axis: Axis::parse(r.s("field")?).map_err(|e| r.err("field", &e.to_string()))?,
                    min: l[0],
                    max: l[1],
                    negative: r.b("negative")?,
                })
            }
        };
        let crop_box = match stage("crop_box")? {
            None => None,
            Some(r) => Some(CropBoxParams {
                min: r.v::<3>("min")?,
                max: r.v::<3>("max")?,
                negative: r.b("negative")?,
            }),
        };
        let nb = Reader {
            t: raw.get("neighbors").and_then(|v| v.as_table()).expect("defaults"),
            stage: "neighbors",
            file,
        };
        let neighbors = match nb.s("method")? {
            "kdtree" => NeighborMethod::KdTree,
            "graph" => {
                let v = nb.u("v")?;
                if v == 0 || v > crate::neighbors::MAX_V {
                    return Err(nb.err("v", &format!("must be in 1..={}", crate::neighbors::MAX_V)));
                }
                NeighborMethod::Graph { v }
            }
            other => return Err(nb.err("method", &format!("'{other}' is not kdtree or graph"))),
        };
        let sor = match stage("sor")? {
            None => None,
            Some(r) => Some(SorParams {
                mean_k: r.u("mean_k")?,
                stddev_mul: r.f("stddev_mul")?,
                negative: r.b("negative")?,
            }),
        };
        let radius_outlier = match stage("radius_outlier")? {
            None => None,
            Some(r) => Some(RadiusOutlierParams {
                radius: r.f("radius")?,
                min_neighbors: r.u("min_neighbors")?,
                negative: r.b("negative")?,
            }),
        };
        let mls = match stage("mls")? {
            None => None,
            Some(r) => Some(MlsParams {
                search_radius: r.f("search_radius")?,
                polynomial_order: r.u("polynomial_order")?,
                upsampling: match r.s("upsampling")? {
                    "none" => Upsampling::None,
                    "sample_local_plane" => Upsampling::SampleLocalPlane {
                        radius: r.f("upsampling_radius")?,
                        step: r.f("upsampling_step")?,
                    },
                    o => return Err(r.err("upsampling", &format!("'{o}' is not none or sample_local_plane"))),
                },
            }),
        };
        let voxel_grid = match stage("voxel_grid")? {
            None => None,
            Some(r) => Some(VoxelGridParams {
                leaf: r.v3_or_f("leaf")?,
                mode: match r.s("downsample")? {
                    "centroid" => VoxelMode::Centroid,
                    "center" => VoxelMode::Center,
                    o => return Err(r.err("downsample", &format!("'{o}' is not centroid or center"))),
                },
                min_points_per_voxel: r.u("min_points_per_voxel")?,
                filter: None,
            }),
        };
        let normals = match stage("normals")? {
            None => None,
            Some(r) => {
                let rad = r.f("radius_search")?;
                Some(if rad > 0.0 {
                    NormalParams::Radius(rad)
                } else {
                    NormalParams::K(r.u("k_search")?)
                })
            }
        };
        let (plane, plane_count) = match stage("plane")? {
            None => (None, 0),
            Some(r) => {
                let axis = r.v::<3>("axis")?;
                let constrained = axis.iter().any(|v| *v != 0.0);
                (
                    Some(PlaneParams {
                        threshold: r.f("threshold")?,
                        iterations: r.u("iterations")?,
                        probability: r.f("probability")?,
                        optimize: r.b("optimize")?,
                        axis: constrained.then(|| (axis, r.f("eps_angle_deg").unwrap_or(10.0).to_radians())),
                        seed: r.u("seed")? as u64,
                    }),
                    r.u("count")?,
                )
            }
        };
        let prism = match stage("prism")? {
            None => None,
            Some(r) => Some(PrismParams {
                height_min: r.f("height_min")?,
                height_max: r.f("height_max")?,
            }),
        };
        let cluster = match stage("cluster")? {
            None => None,
            Some(r) => Some(ClusterParams {
                tolerance: r.f("tolerance")?,
                min_size: r.u("min_size")?,
                max_size: r.u("max_size")?,
            }),
        };
        Ok(PipelineConfig {
            passthrough,
            crop_box,
            sor,
            radius_outlier,
            mls,
            voxel_grid,
            normals,
            plane,
            plane_count,
            prism,
            cluster,
            neighbors,
            raw,
        })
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
