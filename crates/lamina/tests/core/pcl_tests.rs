//! lamina against the numbers PCL's own unit tests and tutorials assert on PCL's data
//! (../shared/data/pcl). See docs/pipeline.md for where each number comes from.

use crate::common::shared;
use lamina::filter::*;
use lamina::geom::Cloud;
use lamina::io::read_pcd;
use lamina::neighbors::KdTree;
use lamina::segment::*;

fn load(name: &str) -> Option<Cloud> {
    Some(read_pcd(&shared(&format!("pcl/{name}"))?).expect(name).0)
}

#[test]
fn passthrough_on_bun0() {
    let Some(c) = load("bun0.pcd") else { return };
    let p = PassThroughParams {
        axis: Axis::Z,
        min: 0.05,
        max: 0.1,
        negative: false,
    };
    assert_eq!(pass_through(&c.points, &p).expect("ok").len(), 42);
    assert_eq!(
        pass_through(&c.points, &PassThroughParams { negative: true, ..p })
            .expect("ok")
            .len(),
        355
    );
}

#[test]
fn voxel_grid_on_bun0() {
    let Some(c) = load("bun0.pcd") else { return };
    let p = VoxelGridParams {
        leaf: [0.02; 3],
        ..Default::default()
    };
    assert_eq!(voxel_grid(&c, &p).expect("ok").len(), 103);
    let f = VoxelGridParams {
        filter: Some((Axis::Z, 0.05, 0.1, false)),
        ..p
    };
    assert_eq!(voxel_grid(&c, &f).expect("ok").len(), 14);
    let g = VoxelGridParams {
        filter: Some((Axis::Z, 0.05, 0.1, true)),
        ..p
    };
    assert_eq!(voxel_grid(&c, &g).expect("ok").len(), 100);
}

#[test]
fn statistical_outlier_removal_on_bun0() {
    let Some(c) = load("bun0.pcd") else { return };
    let kd = KdTree::build(&c.points);
    let p = SorParams {
        mean_k: 50,
        stddev_mul: 1.0,
        negative: false,
    };
    assert_eq!(statistical_outlier(&c.points, &kd, &p).expect("ok").kept.len(), 352);
    assert_eq!(
        statistical_outlier(&c.points, &kd, &SorParams { negative: true, ..p })
            .expect("ok")
            .kept
            .len(),
        45
    );
}

#[test]
fn mls_normal_and_curvature_of_bun0_point_0() {
    let Some(c) = load("bun0.pcd") else { return };
    let kd = KdTree::build(&c.points);
    let m = moving_least_squares(
        &c.points,
        &kd,
        &MlsParams {
            search_radius: 0.03,
            polynomial_order: 2,
            upsampling: Upsampling::None,
        },
    )
    .expect("ok");
    assert_eq!(m.source[0], 0);
    let n = m.normals[0];
    for (got, want) in n.iter().zip([0.111894, 0.594906, 0.795969]) {
        assert!((got.abs() - want).abs() < 1e-3, "normal {n:?}");
    }
    assert!((m.curvature[0] - 0.012019).abs() < 1e-3, "curvature {}", m.curvature[0]);
    // PCL's test also checks the projected point: (0.005417, 0.113463, 0.040715)
    for (got, want) in m.points[0].iter().zip([0.005417, 0.113463, 0.040715]) {
        assert!((got - want).abs() < 1e-3, "point {:?}", m.points[0]);
    }
}

#[test]
fn convex_hull_of_bun0_has_206_facets() {
    let Some(c) = load("bun0.pcd") else { return };
    let (_, f) = convex_hull_3d(&c.points).expect("hull");
    assert_eq!(f.len(), 206);
}

#[test]
fn ransac_plane_on_sac_plane_test() {
    let Some(c) = load("sac_plane_test.pcd") else { return };
    let all: Vec<usize> = (0..c.len()).collect();
    let p = PlaneParams {
        threshold: 0.03,
        ..Default::default()
    };
    let (pl, inl) = ransac_plane(&c.points, &all, &p).expect("ok").expect("a plane");
    assert!(inl.len() > 2000, "{} inliers", inl.len());
    let k = pl.coefficients();
    for (got, want) in [k[0] / k[3], k[1] / k[3], k[2] / k[3]]
        .iter()
        .zip([-0.8964, -0.5868, -1.208])
    {
        assert!((got - want).abs() < 0.1, "{k:?}");
    }
}

#[test]
fn passthrough_on_the_mug_stereo_frame() {
    let Some(c) = load("table_scene_mug_stereo_textured.pcd") else {
        return;
    };
    let p = PassThroughParams {
        axis: Axis::Z,
        min: 0.0,
        max: 1.1,
        negative: false,
    };
    assert_eq!(pass_through(&c.points, &p).expect("ok").len(), 139656);
    assert_eq!(
        pass_through(&c.points, &PassThroughParams { max: 1.5, ..p })
            .expect("ok")
            .len(),
        139897
    );
}

#[test]
fn cluster_extraction_tutorial_on_real_lms400_data() {
    let Some(c) = load("table_scene_lms400_downsampled.pcd") else {
        return;
    };
    assert_eq!(c.len(), 41049);
    let mut cfg = PipelineConfig::default();
    for (k, v) in [
        ("sor.enabled", "false"),
        ("mls.enabled", "false"),
        ("voxel_grid.enabled", "false"),
        ("prism.enabled", "false"),
        ("plane.threshold", "0.02"),
        ("plane.iterations", "100"),
        ("plane.count", "2"),
        ("cluster.tolerance", "0.02"),
        ("cluster.min_size", "100"),
        ("cluster.max_size", "25000"),
    ] {
        cfg.set(k, v).expect(k);
    }
    let r = run_pipeline(&c, &cfg).expect("pipeline");
    let sizes: Vec<usize> = r.clusters.iter().map(Cloud::len).collect();
    let want = [4883, 1386, 320, 290, 120];
    eprintln!(
        "clusters {sizes:?}, planes {:?}",
        r.planes.iter().map(|p| p.inliers).collect::<Vec<_>>()
    );
    assert_eq!(sizes.len(), 5, "{sizes:?}");
    for (g, w) in sizes.iter().zip(want) {
        assert!((*g as f64 - w as f64).abs() <= 0.03 * w as f64, "{sizes:?} vs {want:?}");
    }
}

#[test]
fn pipeline_file_defaults_print_and_read_back() {
    use lamina::segment::{NeighborKind, OneOrThree, PipelineFile};
    let d = PipelineFile::default();
    let text = d.to_toml_string();
    assert_eq!(PipelineFile::from_toml_str(&text, "d.toml").expect("reads"), d);
    assert_eq!(
        PipelineConfig::from_toml_str(&text, "d.toml").expect("resolves"),
        PipelineConfig::default()
    );
    // the printed defaults are the thesis's chain (docs/pipeline.md)
    for line in [
        "[sor]\nenabled = true\nmean_k = 20\nstddev_mul = 3.0",
        "leaf = 0.003",
        "threshold = 0.012",
    ] {
        assert!(text.contains(line), "{line} not in\n{text}");
    }
    // a partial file keeps the other defaults; integers are numbers; one leaf or three
    let f = PipelineFile::from_toml_str(
        "[voxel_grid]\nleaf = [1, 2, 3]\n[neighbors]\nmethod = \"graph\"\n",
        "p.toml",
    )
    .expect("partial");
    assert_eq!(f.voxel_grid.leaf, OneOrThree::Three([1.0, 2.0, 3.0]));
    assert_eq!((f.neighbors.method, &f.sor), (NeighborKind::Graph, &d.sor));
    let c = f.resolve("p.toml").expect("valid");
    assert_eq!(c.voxel_grid.expect("on").leaf, [1.0, 2.0, 3.0]);
}

#[test]
fn pipeline_file_errors_name_file_line_and_key() {
    let err = |t: &str| PipelineConfig::from_toml_str(t, "p.toml").expect_err(t).to_string();
    let cases = [
        (
            "[sor]\nmean_k = 20\nk = 3\n",
            "p.toml: line 3: unknown key 'k' (expected one of `enabled`, `mean_k`",
        ),
        ("[nostage]\n", "p.toml: line 1: unknown key 'nostage'"),
        (
            "[plane]\nthreshold = \"a\"\n",
            "p.toml: line 2: `threshold` must be a number",
        ),
        (
            "[sor]\n\nmean_k = -1\n",
            "p.toml: line 3: `mean_k` must be a whole number ≥ 0",
        ),
        ("[crop_box]\nmin = [1, 2]\n", "p.toml: line 2: `min` must be 3 numbers"),
        (
            "[voxel_grid]\nleaf = [1, 2]\n",
            "p.toml: line 2: `leaf` must be a number or 3 numbers",
        ),
        (
            "[mls]\nupsampling = \"lots\"\n",
            "p.toml: line 2, key `upsampling`: unknown variant `lots`",
        ),
        (
            "[neighbors]\nmethod = \"graph\"\nv = 0\n",
            "p.toml: neighbors.v: must be in 1..=",
        ),
        (
            "[passthrough]\nenabled = true\nfield = \"w\"\n",
            "p.toml: passthrough.field:",
        ),
    ];
    for (text, want) in cases {
        let m = err(text);
        assert!(
            m.starts_with(want) && !m.contains('\n'),
            "«{m}» for {text:?}, want «{want}»"
        );
    }
    // --set: the same checks, named by STAGE.PARAM
    let mut c = PipelineConfig::default();
    for (k, v, want) in [
        ("plane.threshold", "abc", "--set: plane.threshold: must be a number"),
        (
            "voxel_grid.lief",
            "0.01",
            "--set: voxel_grid.lief: unknown parameter (known: downsample, enabled, leaf",
        ),
        ("nostage.x", "1", "--set: unknown stage 'nostage'"),
        ("sor", "1", "--set: 'sor' is not STAGE.PARAM"),
    ] {
        let m = c.set(k, v).expect_err(k).to_string();
        assert!(m.starts_with(want), "«{m}», want «{want}»");
    }
    assert_eq!(c, PipelineConfig::default(), "a refused --set changes nothing");
    c.set("sor.enabled", "false").expect("set");
    c.set("mls.upsampling", "sample_local_plane").expect("bare word");
    assert!(c.sor.is_none() && c.to_toml_string().contains("upsampling = \"sample_local_plane\""));
}

/// The voxel grid against a brute-force one: voxels keyed in a BTreeMap (so in key
/// order), each one's points summed in cloud order — the same sums bit for bit. Leaves
/// of 2 and 5 cm, and 2 µm over the same box (~10¹⁷ cells, keys past 2³²); normals and
/// intensity averaged, centroids and centres.
#[test]
fn voxel_grid_equals_a_brute_force_grid() {
    use crate::common::Rng;
    use std::collections::BTreeMap;
    let mut rng = Rng(0x5eed_0f70);
    let n = 20_000;
    let mut c = Cloud {
        points: (0..n)
            .map(|_| [rng.uniform(-1.0, 2.0), rng.uniform(-0.5, 0.5), rng.uniform(0.0, 0.7)])
            .collect(),
        ..Default::default()
    };
    c.normals = Some(
        (0..n)
            .map(|_| [rng.uniform(-1.0, 1.0), rng.uniform(-1.0, 1.0), 1.0])
            .collect(),
    );
    c.intensity = Some((0..n).map(|_| rng.uniform(0.0, 100.0)).collect());
    c.points[7] = [f64::NAN, 0.0, 0.0];
    for leaf in [0.02, 0.05, 2e-6] {
        for mode in [VoxelMode::Centroid, VoxelMode::Center] {
            let p = VoxelGridParams {
                leaf: [leaf, leaf * 1.5, leaf],
                mode,
                min_points_per_voxel: if leaf == 0.05 { 3 } else { 0 },
                ..Default::default()
            };
            let got = voxel_grid(&c, &p).expect("ok");
            let inv = p.leaf.map(|l| 1.0f32 / l as f32);
            let cell = |q: &[f64; 3]| [0, 1, 2].map(|k| ((q[k] as f32) * inv[k]).floor() as i64);
            let good: Vec<usize> = (0..n).filter(|&i| c.points[i].iter().all(|v| v.is_finite())).collect();
            let lo = [0, 1, 2].map(|k| good.iter().map(|&i| cell(&c.points[i])[k]).min().expect("some"));
            let hi = [0, 1, 2].map(|k| good.iter().map(|&i| cell(&c.points[i])[k]).max().expect("some"));
            let (m1, m2) = (
                (hi[0] - lo[0] + 1) as u128,
                ((hi[0] - lo[0] + 1) * (hi[1] - lo[1] + 1)) as u128,
            );
            let mut vox: BTreeMap<u128, Vec<usize>> = BTreeMap::new();
            for &i in &good {
                let q = cell(&c.points[i]);
                let key = (q[0] - lo[0]) as u128 + (q[1] - lo[1]) as u128 * m1 + (q[2] - lo[2]) as u128 * m2;
                vox.entry(key).or_default().push(i);
            }
            let want: Vec<&Vec<usize>> = vox.values().filter(|v| v.len() >= p.min_points_per_voxel).collect();
            assert_eq!(got.len(), want.len(), "leaf {leaf}");
            let normals = c.normals.as_ref().expect("normals");
            let inten = c.intensity.as_ref().expect("intensity");
            for (j, ids) in want.iter().enumerate() {
                let m = ids.len() as f64;
                let mut s = [0.0f64; 3];
                let mut ns = [0.0f64; 3];
                let mut is = 0.0;
                for &i in ids.iter() {
                    for k in 0..3 {
                        s[k] += c.points[i][k];
                        ns[k] += normals[i][k];
                    }
                    is += inten[i];
                }
                let point = match mode {
                    VoxelMode::Centroid => s.map(|x| x / m),
                    VoxelMode::Center => {
                        let q = cell(&c.points[ids[0]]);
                        [0, 1, 2].map(|k| (q[k] as f64 + 0.5) * p.leaf[k])
                    }
                };
                assert_eq!(got.points[j], point, "leaf {leaf} voxel {j}");
                let l = (ns[0] * ns[0] + ns[1] * ns[1] + ns[2] * ns[2]).sqrt();
                assert_eq!(got.normals.as_ref().expect("n")[j], ns.map(|x| x / l));
                assert_eq!(got.intensity.as_ref().expect("i")[j], is / m);
            }
        }
    }
}
