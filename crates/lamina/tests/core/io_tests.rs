use crate::common::{shared, tmpdir, Rng};
use lamina::geom::Cloud;
use lamina::io::*;
use lamina::scan::ScanLog;
use lamina::Error;

fn err_text<T: std::fmt::Debug>(r: lamina::Result<T>) -> String {
    r.expect_err("must fail").to_string()
}

fn sample_log(g: &mut Rng, scans: usize) -> ScanLog {
    let mut log = ScanLog::new(141);
    for s in 0..scans {
        let r: Vec<f64> = (0..141)
            .map(|k| if k % 17 == 0 { 0.0 } else { g.uniform(0.7, 3.0) })
            .collect();
        let pose = [
            g.uniform(-1.0, 1.0),
            g.uniform(0.0, 1.0),
            g.uniform(0.5, 1.5),
            g.uniform(-3.0, 3.0),
            g.uniform(0.0, 3.0),
            g.uniform(-3.0, 3.0),
        ];
        log.push(&r, pose, s as f64 / 190.0).expect("same N");
    }
    log
}

#[test]
fn carmen_round_trips_exactly() {
    let d = tmpdir();
    let mut g = Rng(5);
    let mut log = sample_log(&mut g, 50);
    log.ranges[3] = f64::NAN;
    log.stamps[7] = f64::NAN;
    let p = d.path().join("a.carmen");
    write_carmen(&p, &log).expect("write");
    let back = read_carmen(&p).expect("read");
    assert_eq!(back.rays, 141);
    assert_eq!(back.poses, log.poses);
    assert!(back
        .ranges
        .iter()
        .zip(&log.ranges)
        .all(|(a, b)| a == b || (a.is_nan() && b.is_nan())));
    assert!(back.stamps[7].is_nan());
    assert_eq!(back.stamps[8], log.stamps[8]);
}

#[test]
fn carmen_accepts_comments_blank_lines_and_trailing_tokens() {
    let text = "# a comment\n\nFLASER 3 1.0 0 1.5 123.25\nODOM 0.1 0.2 0.3 0 1.5 0\n\nFLASER 3 1 1 1\nODOM 0 0 0 0 0 0 9.5 extra\n";
    let log = read_carmen_str(text, "t.carmen").expect("valid");
    assert_eq!(log.len(), 2);
    assert_eq!(log.stamps[0], 123.25);
    assert_eq!(log.stamps[1], 9.5);
    assert_eq!(log.scan(0), &[1.0, 0.0, 1.5]);
}

#[test]
fn carmen_errors_name_file_line_and_problem() {
    let mut long = String::from("FLASER 141");
    for _ in 0..97 {
        long.push_str(" 1.0");
    }
    let cases: Vec<(String, &str)> = vec![
        (
            format!("{long}\nODOM 0 0 0 0 0 0\n"),
            "t.carmen:1: FLASER announces 141 ranges, line has 97",
        ),
        ("FLASER 2 1 1\n".into(), "t.carmen:1: truncated log"),
        (
            "FLASER 2 1 1\nODOM 0 0 0 0 0\n".into(),
            "t.carmen:2: ODOM needs 6 values",
        ),
        (
            "FLASER 2 1 1\nODOM 0 0 nan 0 0 0\n".into(),
            "t.carmen:2: z: 'nan' is not finite",
        ),
        (
            "FLASER 2 1 x\nODOM 0 0 0 0 0 0\n".into(),
            "t.carmen:1: range 1: 'x' is not a number",
        ),
        ("".into(), "t.carmen:1: no scan in the file"),
        (
            "FLASER 99999999999 1\n".into(),
            "t.carmen:1: FLASER announces 99999999999 ranges (more than 1000000)",
        ),
        ("ODOM 0 0 0 0 0 0\n".into(), "t.carmen:1: ODOM line without a FLASER"),
        (
            "FLASER 2 1 1\nFLASER 2 1 1\n".into(),
            "t.carmen:2: FLASER at line 1 has no ODOM",
        ),
        (
            "FLASER 2 1 1\nODOM 0 0 0 0 0 0\nFLASER 3 1 1 1\nODOM 0 0 0 0 0 0\n".into(),
            "t.carmen:3: FLASER announces 3 ranges, earlier scans have 2",
        ),
        ("FLASER -3 1\n".into(), "t.carmen:1: FLASER range count '-3'"),
        ("HELLO 1 2\n".into(), "t.carmen:1: unknown record 'HELLO'"),
        (
            "ODOM 1.0 2.0 0.5 0.0 0.0 0.0 1234.5 localhost 1234.6\n".into(),
            "plain 2D CARMEN log",
        ),
        ("PARAM robot_length 0.5 nohost 0\n".into(), "plain 2D CARMEN log"),
        (
            "FLASER 2 1 1 0.5 0.5 0.1 0.5 0.5 0.1 1234.5 host 1234.6\n".into(),
            "plain 2D CARMEN log",
        ),
        ("FLASER 2 1 1\nODOM 1 2 0.5\n".into(), "plain 2D CARMEN log"),
    ];
    for (text, want) in cases {
        let e = err_text(read_carmen_str(&text, "t.carmen"));
        assert!(e.contains(want), "got «{e}», want «{want}»");
    }
    let d = tmpdir();
    let p = d.path().join("bin.carmen");
    std::fs::write(&p, [0xff, 0xfe, 0x00, 0x41]).expect("write");
    assert!(err_text(read_carmen(&p)).contains("not a text file"));
    assert!(matches!(
        read_carmen(&d.path().join("missing.carmen")),
        Err(Error::NotFound(_))
    ));
}

#[test]
fn path_round_trips_and_rejects_bad_files() {
    let t = Trajectory {
        poses_mm_deg: vec![
            [100.0, 900.5, 1000.0, 90.0, 90.0, -30.25],
            [200.125, 900.5, 1000.0, 90.0, 90.0, 0.1],
            [300.0, 1.0 / 3.0, 2.0, 0.0, 0.0, 0.0],
        ],
        segments: vec![
            PathSegment {
                laser_on: true,
                steps: 25,
                speed: 10.0,
            },
            PathSegment {
                laser_on: false,
                steps: 0,
                speed: 100.0,
            },
        ],
    };
    let d = tmpdir();
    let p = d.path().join("s.path");
    write_path(&p, &t).expect("write");
    assert_eq!(read_path(&p).expect("read"), t);
    let si = t.pose_si(0);
    assert!((si[0] - 0.1).abs() < 1e-15 && (si[5] + 30.25f64.to_radians()).abs() < 1e-15);
    let cases = [
        ("", "p.path:1: no pose"),
        (
            "0 0 0 0 0 0\n1 10\n",
            "p.path:2: expected segment parameters 'e k s' (3 fields), found 2",
        ),
        ("0 0 0 0 0 0\n1 10 50\n", "p.path:2: file ends after segment parameters"),
        ("0 0 0 0 0\n", "p.path:1: expected a pose"),
        ("0 0 0 0 0 a\n", "p.path:1: gamma: 'a' is not a number"),
        ("0 0 0 0 0 0\n2 10 50\n0 0 0 0 0 0\n", "p.path:2: laser flag e: '2'"),
        ("0 0 0 0 0 0\n1 -4 50\n0 0 0 0 0 0\n", "p.path:2: acquisitions k: '-4'"),
        (
            "0 0 0 0 0 0\n1 4 150\n0 0 0 0 0 0\n",
            "p.path:2: speed s = 150 is outside [0, 100]",
        ),
        ("0 0 inf 0 0 0\n", "p.path:1: z: 'inf' is not finite"),
    ];
    for (text, want) in cases {
        let e = err_text(read_path_str(text, "p.path"));
        assert!(e.contains(want), "got «{e}», want «{want}»");
    }
}

fn sample_cloud(g: &mut Rng, n: usize) -> Cloud {
    let pts: Vec<[f64; 3]> = (0..n)
        .map(|_| [g.uniform(-1.0, 1.0), g.uniform(-1.0, 1.0), g.uniform(-1.0, 1.0)])
        .collect();
    Cloud {
        normals: Some(pts.iter().map(|p| [p[1], p[2], p[0]]).collect()),
        viewpoints: Some(pts.iter().map(|p| [p[0] + 1.0, 2.0, 3.0]).collect()),
        scan: Some((0..n as u32).map(|i| i / 7).collect()),
        ray: Some((0..n as u32).map(|i| i % 141).collect()),
        intensity: Some((0..n).map(|i| (i % 256) as f64 * 0.5).collect()),
        curvature: Some((0..n).map(|i| (i as f64 * 0.37).sin().abs() / 3.0).collect()),
        points: pts,
    }
}

/// `c` with every floating-point value rounded to float32, as a single-precision file
/// holds it.
fn rounded_to_f32(c: &Cloud) -> Cloud {
    let r = |x: f64| x as f32 as f64;
    let r3 = |v: &Vec<[f64; 3]>| v.iter().map(|p| p.map(r)).collect::<Vec<_>>();
    Cloud {
        points: r3(&c.points),
        normals: c.normals.as_ref().map(r3),
        viewpoints: c.viewpoints.as_ref().map(r3),
        intensity: c.intensity.as_ref().map(|v| v.iter().map(|&x| r(x)).collect()),
        curvature: c.curvature.as_ref().map(|v| v.iter().map(|&x| r(x)).collect()),
        ..c.clone()
    }
}

#[test]
fn ply_and_pcd_round_trip_every_encoding_and_precision_exactly() {
    let d = tmpdir();
    let mut g = Rng(9);
    let c = sample_cloud(&mut g, 1000);
    let single = rounded_to_f32(&c);
    assert_ne!(single, c, "the sample must not be float32-exact already");
    for (prec, want) in [(Precision::Double, &c), (Precision::Single, &single)] {
        for enc in [
            PlyEncoding::Ascii,
            PlyEncoding::BinaryLittleEndian,
            PlyEncoding::BinaryBigEndian,
        ] {
            let p = d.path().join(format!("{enc:?}{prec:?}.ply"));
            write_ply_cloud(&p, &c, enc, prec).expect("write");
            assert_eq!(&read_ply(&p).expect("read").cloud, want, "{enc:?} {prec:?}");
        }
        for enc in [PcdEncoding::Ascii, PcdEncoding::Binary, PcdEncoding::BinaryCompressed] {
            let p = d.path().join(format!("{enc:?}{prec:?}.pcd"));
            write_pcd(&p, &c, enc, prec).expect("write");
            let (back, h) = read_pcd(&p).expect("read");
            assert_eq!(&back, want, "{enc:?} {prec:?}");
            assert_eq!((h.width, h.height, h.encoding), (1000, 1, enc));
        }
    }
    // the names PCL and Open3D read, the widths asked for
    let p = d.path().join("names.pcd");
    write_pcd(&p, &c, PcdEncoding::Ascii, Precision::Single).expect("write");
    let text = std::fs::read_to_string(&p).expect("read");
    assert!(text.contains(
        "FIELDS x y z normal_x normal_y normal_z curvature vp_x vp_y vp_z intensity scan ray\n\
         SIZE 4 4 4 4 4 4 4 4 4 4 4 4 4\nTYPE F F F F F F F F F F F U U\n"
    ));
    let p = d.path().join("names.ply");
    write_ply_cloud(&p, &c, PlyEncoding::Ascii, Precision::Double).expect("write");
    let text = std::fs::read_to_string(&p).expect("read");
    let props: Vec<&str> = text.lines().filter(|l| l.starts_with("property")).collect();
    assert_eq!(
        props,
        [
            "double x",
            "double y",
            "double z",
            "double nx",
            "double ny",
            "double nz",
            "double curvature",
            "double vp_x",
            "double vp_y",
            "double vp_z",
            "double intensity",
            "uint scan",
            "uint ray"
        ]
        .map(|p| format!("property {p}"))
    );
    // a PLY with PCL's normal names (what pcl_pcd2ply writes) reads its normals
    let pcl_named = text.replace(
        "property double nx\nproperty double ny\nproperty double nz",
        "property double normal_x\nproperty double normal_y\nproperty double normal_z",
    );
    assert_eq!(read_ply_bytes(pcl_named.as_bytes(), "pcl.ply").expect("read").cloud, c);
    let p = d.path().join("c.obj");
    write_obj_cloud(&p, &c).expect("write");
    assert_eq!(read_obj_cloud(&p).expect("read").points, c.points);
    // a cloud without attributes
    let bare = Cloud::from_points(c.points.clone());
    let p = d.path().join("bare.ply");
    write_ply_cloud(&p, &bare, PlyEncoding::BinaryLittleEndian, Precision::Double).expect("write");
    assert_eq!(read_ply(&p).expect("read").cloud, bare);
}

#[test]
fn lzf_round_trips_and_refuses_corrupt_streams() {
    let mut g = Rng(1);
    let mut inputs: Vec<Vec<u8>> = vec![
        vec![],
        vec![7],
        b"aaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaa".to_vec(),
    ];
    inputs.push((0..100_000).map(|_| (g.next_u64() % 256) as u8).collect());
    inputs.push((0..100_000).map(|i| ((i / 13) % 7) as u8).collect());
    for src in &inputs {
        let c = lzf_compress(src);
        assert_eq!(&lzf_decompress(&c, src.len()).expect("decompress"), src);
    }
    let c = lzf_compress(&inputs[4]);
    assert!(c.len() < inputs[4].len() / 10, "repetitive data compresses");
    // hand-made stream: literal "ab", then back-reference len 3 offset 2 → "ababa"
    assert_eq!(
        lzf_decompress(&[1, b'a', b'b', 0b001_00000, 1], 5).expect("valid"),
        b"ababa"
    );
    assert!(
        lzf_decompress(&[0b001_00000, 5], 5).is_err(),
        "reference before the start"
    );
    assert!(lzf_decompress(&[5, b'a'], 6).is_err(), "literal past the end");
    assert!(lzf_decompress(&[0, b'a'], 2).is_err(), "too short");
}

#[test]
fn ply_bad_inputs_are_clear_errors() {
    let ok_head =
        "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\nproperty float z\nend_header\n";
    let cases: Vec<(Vec<u8>, &str)> = vec![
        (b"".to_vec(), "no 'end_header'"),
        (b"hello\nend_header\n".to_vec(), "first line is not 'ply'"),
        (format!("{ok_head}1 2 3\n").into_bytes(), "truncated"),
        (format!("{ok_head}1 2 3\n4 five 6\n").into_bytes(), "'five' is not a number"),
        (format!("{ok_head}1 2 3\n4 nan 6\n").into_bytes(), "vertex 1 has a non-finite coordinate"),
        (b"ply\nformat binary_little_endian 1.0\nelement vertex 4000000000\nproperty float x\nproperty float y\nproperty float z\nend_header\n".to_vec(), "declared element counts need at least"),
        (b"ply\nformat binary_little_endian 1.0\nelement vertex 1\nproperty float x\nproperty float y\nend_header\n\0\0\0\0\0\0\0\0".to_vec(), "lacks x, y and z"),
        (b"ply\nformat ascii 1.0\nelement vertex 1\nproperty float128 x\nend_header\n".to_vec(), "unknown property type"),
        (b"ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n3 0 1 2\n".to_vec(), "beyond the 1 vertices"),
        (b"ply\nformat binary_little_endian 1.0\nelement vertex 1\nproperty double x\nproperty double y\nproperty double z\nend_header\n\0\0\0\0".to_vec(), "declared element counts"),
    ];
    for (bytes, want) in cases {
        let e = err_text(read_ply_bytes(&bytes, "t.ply"));
        assert!(e.starts_with("t.ply:") && e.contains(want), "got «{e}», want «{want}»");
    }
}

#[test]
fn pcd_bad_inputs_are_clear_errors() {
    let head = |data: &str, points: usize| {
        format!("VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH {points}\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS {points}\nDATA {data}\n")
    };
    let mut compressed = head("binary_compressed", 2).into_bytes();
    compressed.extend_from_slice(&100u32.to_le_bytes());
    compressed.extend_from_slice(&24u32.to_le_bytes());
    compressed.extend_from_slice(&[0u8; 10]);
    let cases: Vec<(Vec<u8>, &str)> = vec![
        (b"".to_vec(), "header ends without a DATA line"),
        (
            format!("{}1 2 3\n", head("ascii", 2)).into_bytes(),
            "file ends after 1 of 2 points",
        ),
        (
            format!("{}1 2 3\n1 2\n", head("ascii", 2)).into_bytes(),
            "point has 2 values, the header declares 3",
        ),
        (
            format!("{}1 2 3\n1 2 q\n", head("ascii", 2)).into_bytes(),
            "'q' is not a number",
        ),
        (format!("{}\0\0\0\0", head("binary", 2)).into_bytes(), "truncated"),
        (head("binary", 1 << 40).into_bytes(), "truncated"),
        (head("ascii", 1 << 40).into_bytes(), "too short"),
        (compressed, "runs past the end"),
        (
            b"VERSION 0.7\nFIELDS x y z\nSIZE 4 4\nTYPE F F F\nWIDTH 1\nDATA ascii\n".to_vec(),
            "FIELDS has 3 entries but SIZE 2",
        ),
        (
            b"VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 2\nHEIGHT 2\nPOINTS 3\nDATA ascii\n".to_vec(),
            "differs from WIDTH",
        ),
        (
            b"VERSION 0.7\nFIELDS a b c\nSIZE 4 4 4\nTYPE F F F\nWIDTH 1\nDATA ascii\n1 2 3\n".to_vec(),
            "lacks x, y and z",
        ),
        (
            b"VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 1\nDATA zip\n".to_vec(),
            "unknown DATA encoding",
        ),
    ];
    for (bytes, want) in cases {
        let e = err_text(read_pcd_bytes(&bytes, "t.pcd"));
        assert!(e.starts_with("t.pcd:") && e.contains(want), "got «{e}», want «{want}»");
    }
}

#[test]
fn meshes_read_from_obj_ply_and_stl_agree() {
    let d = tmpdir();
    let cube = lamina::sim::shapes::cuboid([0.0; 3], [1.0, 2.0, 3.0]);
    let ply = d.path().join("c.ply");
    let obj = d.path().join("c.obj");
    write_mesh(&ply, &cube).expect("ply");
    write_mesh(&obj, &cube).expect("obj");
    assert_eq!(read_mesh(&ply).expect("ply"), cube);
    assert_eq!(read_mesh(&obj).expect("obj"), cube);
    // binary STL with unshared corners → 8 welded vertices
    let mut stl = vec![0u8; 80];
    stl.extend_from_slice(&(cube.triangles.len() as u32).to_le_bytes());
    for t in &cube.triangles {
        stl.extend_from_slice(&[0u8; 12]);
        for &i in t {
            for c in cube.vertices[i as usize] {
                stl.extend_from_slice(&(c as f32).to_le_bytes());
            }
        }
        stl.extend_from_slice(&[0, 0]);
    }
    let m = read_stl_bytes(&stl, "c.stl").expect("stl");
    assert_eq!((m.vertices.len(), m.triangles.len()), (8, 12));
    assert!((m.signed_volume() - 6.0).abs() < 1e-12 && (cube.signed_volume() - 6.0).abs() < 1e-12);
    let ascii = "solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\nendloop\nendfacet\nendsolid t\n";
    let m = read_stl_bytes(ascii.as_bytes(), "a.stl").expect("ascii stl");
    assert_eq!(m.triangles, vec![[0, 1, 2]]);
    assert!(err_text(read_stl_bytes(&stl[..200], "c.stl")).contains("truncated"));
    assert!(err_text(read_obj_mesh_str("v 0 0 0\nf 1 2 3\n", "m.obj"))
        .contains("m.obj:2: face vertex index 2 out of range"));
    let m = read_obj_mesh_str("v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1/1/1 2/2/2 -2 -1\n", "q.obj").expect("quad");
    assert_eq!(m.triangles, vec![[0, 1, 2], [0, 2, 3]]);
}

#[test]
fn pcl_sample_clouds_read_with_the_documented_counts() {
    // counts from ../shared/data/pcl/SOURCE.md
    for (name, n, finite) in [
        ("bun0.pcd", 397, 397),
        ("sac_plane_test.pcd", 3283, 3283),
        ("table_scene_lms400_downsampled.pcd", 41049, 41049),
        ("table_scene_lms400_sor_outliers_3881.pcd", 3881, 3881),
        ("milk_cartoon_all_small_clorox.pcd", 307200, 241407),
        ("table_scene_mug_stereo_textured.pcd", 307200, 209280),
    ] {
        let Some(p) = shared(&format!("pcl/{name}")) else {
            return;
        };
        let (c, h) = read_pcd(&p).expect(name);
        assert_eq!(c.len(), n, "{name}");
        let fin = c.points.iter().filter(|p| p.iter().all(|v| v.is_finite())).count();
        assert_eq!(fin, finite, "{name}");
        if name == "bun0.pcd" {
            assert!(c.normals.is_some());
            // first line of the file: 0.0054215998 0.11349 0.040748999
            assert_eq!(
                c.points[0],
                [0.0054215998f32 as f64, 0.11349f32 as f64, 0.040748999f32 as f64]
            );
        }
        if n == 307200 {
            assert_eq!(
                (h.width, h.height, h.encoding),
                (640, 480, PcdEncoding::BinaryCompressed)
            );
        }
    }
}

#[test]
fn shared_meshes_read_with_their_documented_sizes() {
    // (file, faces) from ../shared/data/meshes/SOURCE.md
    for (name, faces) in [
        ("bunny.obj", 6598),
        ("teapot.obj", 6320),
        ("spot.obj", 5856),
        ("bob_tri.obj", 10688),
        ("fandisk.obj", 12946),
        ("ycb_mustard_bottle.obj", 15728),
    ] {
        let Some(p) = shared(&format!("meshes/{name}")) else {
            return;
        };
        let m = read_mesh(&p).expect(name);
        assert_eq!(m.triangles.len(), faces, "{name}");
    }
}

#[test]
fn failed_writes_leave_no_file() {
    let d = tmpdir();
    let target = d.path().join("no_such_dir").join("x.ply");
    assert!(write_ply_cloud(
        &target,
        &Cloud::from_points(vec![[0.0; 3]]),
        PlyEncoding::Ascii,
        Precision::Single
    )
    .is_err());
    // an inconsistent cloud is refused before anything is written
    let bad = Cloud {
        points: vec![[0.0; 3]; 2],
        scan: Some(vec![0]),
        ..Default::default()
    };
    let p = d.path().join("bad.ply");
    assert!(write_ply_cloud(&p, &bad, PlyEncoding::Ascii, Precision::Single).is_err());
    assert!(!p.exists());
    assert_eq!(
        std::fs::read_dir(d.path()).expect("dir").count(),
        0,
        "no temporary file left"
    );
}
