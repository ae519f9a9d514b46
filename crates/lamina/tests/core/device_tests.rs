//! Device codecs against the byte examples printed in the vendors' documents (SICK's
//! LMS4000 operating instructions 8023198 annex, TiM781 8024232), an LMDscandata
//! telegram assembled here field by field from the annex's table, RTDE packages as an
//! independent implementation (UR's client library) spells them, and fault handling.

use lamina::device::cola::{self, Arg, Cola, Deframer};
use lamina::device::{lmd, lms400, pose_line, rsi, rtde, smp};

fn hex(s: &str) -> Vec<u8> {
    s.split_whitespace()
        .map(|t| u8::from_str_radix(t, 16).expect("hex"))
        .collect()
}

fn both(kind: &str, name: &str, args: &[Arg]) -> (Vec<u8>, Vec<u8>) {
    (
        cola::frame(Cola::A, &cola::command(Cola::A, kind, name, args)),
        cola::frame(Cola::B, &cola::command(Cola::B, kind, name, args)),
    )
}

#[test]
fn lms4000_manual_sen_lmdscandata() {
    // Table 13: Example sEN LMDscandata
    let (a, b) = both("sEN", "LMDscandata", &[Arg::U8(1)]);
    assert_eq!(a, hex("02 73 45 4E 20 4C 4D 44 73 63 61 6E 64 61 74 61 20 31 03"));
    assert_eq!(
        b,
        hex("02 02 02 02 00 00 00 11 73 45 4E 20 4C 4D 44 73 63 61 6E 64 61 74 61 20 01 33")
    );
}

#[test]
fn lms4000_manual_sea_lmdscandata_and_its_misprinted_checksum() {
    // Table 15 prints the CoLa-A bytes of the confirmation, and for CoLa-B the sEN
    // telegram's checksum 33 again; the XOR of "sEA LMDscandata 01" is 3C.
    let (a, b) = both("sEA", "LMDscandata", &[Arg::U8(1)]);
    assert_eq!(a, hex("02 73 45 41 20 4C 4D 44 73 63 61 6E 64 61 74 61 20 31 03"));
    let printed = hex("02 02 02 02 00 00 00 11 73 45 41 20 4C 4D 44 73 63 61 6E 64 61 74 61 20 01 33");
    assert_eq!(&b[..b.len() - 1], &printed[..printed.len() - 1]);
    assert_eq!(b.last().copied(), Some(0x3C));
    // the printed frame fails its checksum: counted corrupt, not delivered
    let mut d = Deframer::new(Cola::B, 1 << 20);
    d.push(&printed);
    assert_eq!(d.next_frame(), None);
    assert_eq!(d.corrupt, 1);
}

#[test]
fn lms4000_manual_swn_lmdscandatacfg() {
    // Table 72: distance data, remission in percent, encoder, each 10th scan
    let args: Vec<Arg> = [1u8, 0, 1, 1, 1, 1, 0, 0, 0, 0, 0]
        .iter()
        .map(|&v| Arg::U8(v))
        .chain([Arg::Dec { value: 10, bytes: 2 }])
        .collect();
    let (a, b) = both("sWN", "LMDscandatacfg", &args);
    assert_eq!(
        a,
        hex(
            "02 73 57 4E 20 4C 4D 44 73 63 61 6E 64 61 74 61 63 66 67 20 31 20 30 20 31 20 31 20 31 20 31 20 \
             30 20 30 20 30 20 30 20 30 20 2B 31 30 03"
        )
    );
    assert_eq!(
        b,
        hex(
            "02 02 02 02 00 00 00 20 73 57 4E 20 4C 4D 44 73 63 61 6E 64 61 74 61 63 66 67 20 01 00 01 01 01 01 \
             00 00 00 00 00 00 0A 49"
        )
    );
}

#[test]
fn lms4000_manual_lmpoutputrange() {
    // Table 76: sWN LMPoutputRange 1 +833 +700000 +1100000 (status 1, step 1/12°,
    // 70°…110° in 1/10000°). The CoLa-B bytes as the manual prints them (we read
    // them quoted in an independent LMS4000 driver's tests; the CoLa-A line is the
    // telegram's own text).
    let args = [
        Arg::U16(1),
        Arg::Dec { value: 833, bytes: 4 },
        Arg::Dec {
            value: 700_000,
            bytes: 4,
        },
        Arg::Dec {
            value: 1_100_000,
            bytes: 4,
        },
    ];
    let (a, b) = both("sWN", "LMPoutputRange", &args);
    assert_eq!(
        a,
        [&[2u8][..], b"sWN LMPoutputRange 1 +833 +700000 +1100000", &[3]].concat()
    );
    assert_eq!(
        b,
        hex(
            "02 02 02 02 00 00 00 21 73 57 4E 20 4C 4D 50 6F 75 74 70 75 74 52 61 6E 67 65 20 00 01 00 00 03 41 \
             00 0A AE 60 00 10 C8 E0 C4"
        )
    );
    // the answer carries the same four fields; read back as the client does
    let answer = cola::command(Cola::B, "sRA", "LMPoutputRange", &args);
    let t = cola::split(&answer).expect("split");
    let mut f = cola::Fields::new(Cola::B, t.args, 0);
    assert_eq!(f.u16().expect("status"), 1);
    assert_eq!(f.u32().expect("step"), 833);
    assert_eq!(f.i32().expect("start"), 700_000);
    assert_eq!(f.i32().expect("stop"), 1_100_000);
    // Table 79: sRN LMPoutputRange
    let (_, b) = both("sRN", "LMPoutputRange", &[]);
    assert_eq!(
        b,
        hex("02 02 02 02 00 00 00 12 73 52 4E 20 4C 4D 50 6F 75 74 70 75 74 52 61 6E 67 65 5E")
    );
}

#[test]
fn lms4000_manual_check_password_and_meewriteall() {
    // Table 56: check password "testtest" (hash 1920E4C9) for the authorised client
    let (a, b) = both("sMN", "CheckPassword", &[Arg::U8(3), Arg::U32(0x1920E4C9)]);
    assert_eq!(
        a,
        hex("02 73 4D 4E 20 43 68 65 63 6B 50 61 73 73 77 6F 72 64 20 33 20 31 39 32 30 45 34 43 39 03")
    );
    assert_eq!(
        b,
        hex("02 02 02 02 00 00 00 17 73 4D 4E 20 43 68 65 63 6B 50 61 73 73 77 6F 72 64 20 03 19 20 E4 C9 1E")
    );
    // Table 60: sMN mEEwriteall
    let (a, b) = both("sMN", "mEEwriteall", &[]);
    assert_eq!(a, hex("02 73 4D 4E 20 6D 45 45 77 72 69 74 65 61 6C 6C 03"));
    assert_eq!(
        b,
        hex("02 02 02 02 00 00 00 0F 73 4D 4E 20 6D 45 45 77 72 69 74 65 61 6C 6C 21")
    );
    // Table 84/86: sWN LMCminValidMeasPointOutput 1 +20 and its answer
    let (_, b) = both(
        "sWN",
        "LMCminValidMeasPointOutput",
        &[Arg::U8(1), Arg::Dec { value: 20, bytes: 2 }],
    );
    assert_eq!(
        b,
        hex(
            "02 02 02 02 00 00 00 22 73 57 4E 20 4C 4D 43 6D 69 6E 56 61 6C 69 64 4D 65 61 73 50 6F 69 6E 74 \
             4F 75 74 70 75 74 20 01 00 14 48"
        )
    );
    let answer = hex(
        "02 02 02 02 00 00 00 1F 73 57 41 20 4C 4D 43 6D 69 6E 56 61 6C 69 64 4D 65 61 73 50 6F 69 6E \
                      74 4F 75 74 70 75 74 20 52",
    );
    let mut d = Deframer::new(Cola::B, 1 << 20);
    d.push(&answer);
    let p = d.next_frame().expect("the printed answer deframes");
    let t = cola::split(&p).expect("split");
    assert_eq!(
        (t.kind, t.name, t.args),
        ("sWA", "LMCminValidMeasPointOutput", &b""[..])
    );
}

#[test]
fn tim781_manual_srn_lmdscandata_and_sfa() {
    let (a, b) = both("sRN", "LMDscandata", &[]);
    assert_eq!(a, hex("02 73 52 4E 20 4C 4D 44 73 63 61 6E 64 61 74 61 03"));
    assert_eq!(
        b,
        hex("02 02 02 02 00 00 00 0F 73 52 4E 20 4C 4D 44 73 63 61 6E 64 61 74 61 05")
    );
    // Table 203: sFA 1 = wrong user level
    let mut d = Deframer::new(Cola::A, 1 << 20);
    d.push(&hex("02 73 46 41 20 31 03"));
    let p = d.next_frame().expect("frame");
    let t = cola::split(&p).expect("split");
    assert_eq!(t.kind, "sFA");
    let code = cola::error_code(Cola::A, t.args).expect("code");
    assert_eq!(code, 1);
    assert!(cola::error_text(code).contains("user level"));
    assert_eq!(cola::error_code(Cola::B, &[0x00, 0x0C]).expect("b"), 12);
}

#[test]
fn lms5xx_manual_set_access_mode_with_leading_zero_decodes() {
    // LMS500 operating instructions, 10.2.7: "sMN SetAccessMode 03 F4724744"
    let a = hex("02 73 4D 4E 20 53 65 74 41 63 63 65 73 73 4D 6F 64 65 20 30 33 20 46 34 37 32 34 37 34 34 03");
    let mut d = Deframer::new(Cola::A, 1 << 20);
    d.push(&a);
    let p = d.next_frame().expect("frame");
    let t = cola::split(&p).expect("split");
    assert_eq!((t.kind, t.name), ("sMN", "SetAccessMode"));
    let mut f = cola::Fields::new(Cola::A, t.args, 0);
    assert_eq!(f.u8().expect("level"), 3);
    assert_eq!(f.u32().expect("hash"), 0xF4724744);
    assert!(f.is_done());
}

/// An LMDscandata payload written here byte by byte from the annex's table (CoLa-B):
/// 5 DIST1 values (scale 0.1, 55°, 0.0833°), 5 RSSI1 values, one encoder, a name and
/// a time block.
fn annex_telegram_b() -> Vec<u8> {
    let mut p = b"sSN LMDscandata ".to_vec();
    let be16 = |p: &mut Vec<u8>, v: u16| p.extend_from_slice(&v.to_be_bytes());
    let be32 = |p: &mut Vec<u8>, v: u32| p.extend_from_slice(&v.to_be_bytes());
    be16(&mut p, 1); // version
    be16(&mut p, 7); // device number
    be32(&mut p, 0x0123_4567); // serial
    p.extend_from_slice(&[0, 0]); // status ok
    be16(&mut p, 0xFFFE); // telegram counter
    be16(&mut p, 0x0010); // scan counter
    be32(&mut p, 4_000_000_123); // time since start-up, µs
    be32(&mut p, 4_000_001_000); // time of transmission
    p.extend_from_slice(&[0, 0, 0, 0]); // inputs, outputs
    be16(&mut p, 0); // layer angle
    be32(&mut p, 0xEA60); // 600 Hz
    be32(&mut p, 0x21C0); // 864000 Hz
    be16(&mut p, 1); // one encoder
    be32(&mut p, 123_456);
    be16(&mut p, 0);
    be16(&mut p, 2); // two 16-bit channels
    for (name, scale, vals) in [
        ("DIST1", 0x3DCC_CCCDu32, [0u16, 1, 12_000, 15, 31_500]),
        ("RSSI1", 0x3F80_0000, [0, 65_535, 400, 0, 900]),
    ] {
        p.extend_from_slice(name.as_bytes());
        be32(&mut p, scale);
        be32(&mut p, 0);
        be32(&mut p, 0x0008_6470); // 55°
        be16(&mut p, 0x0341); // 0.0833°
        be16(&mut p, 5);
        for v in vals {
            be16(&mut p, v);
        }
    }
    be16(&mut p, 0); // 8-bit channels
    be16(&mut p, 0); // position
    be16(&mut p, 1); // name
    p.push(4);
    p.extend_from_slice(b"RIG1");
    be16(&mut p, 0); // comment
    be16(&mut p, 1); // time
    be16(&mut p, 2026);
    p.extend_from_slice(&[12, 16, 15, 30, 59]);
    be32(&mut p, 999_999);
    be16(&mut p, 0); // event
    p
}

#[test]
fn lmdscandata_decodes_every_annex_field_and_encodes_back() {
    let p = annex_telegram_b();
    let d = lmd::decode(Cola::B, &p).expect("decode");
    assert_eq!((d.version, d.device_number, d.serial), (1, 7, 0x0123_4567));
    assert_eq!((d.telegram_counter, d.scan_counter), (0xFFFE, 0x10));
    assert_eq!(
        (d.time_since_startup_us, d.time_of_transmission_us),
        (4_000_000_123, 4_000_001_000)
    );
    assert_eq!(d.scan_hz(), 600.0);
    assert_eq!(d.measurement_frequency * 100, 864_000);
    assert_eq!(
        d.encoders,
        vec![lmd::Encoder {
            position: 123_456,
            speed: 0
        }]
    );
    assert_eq!(d.channels16.len(), 2);
    let c = &d.channels16[0];
    assert_eq!((c.name.as_str(), c.start_angle, c.step), ("DIST1", 550_000, 833));
    assert_eq!(c.scale, 0.1f32);
    assert_eq!(d.name.as_deref(), Some("RIG1"));
    let t = d.time.expect("time block");
    assert_eq!(
        (t.year, t.month, t.day, t.hour, t.minute, t.second, t.microsecond),
        (2026, 12, 16, 15, 30, 59, 999_999)
    );
    // 0 = no echo, 1 = dazzled, 15 = reserved: not measurements
    let r = d.ranges_m().expect("ranges");
    assert!(r[0].is_nan() && r[1].is_nan() && r[3].is_nan());
    assert!((r[2] - 1.2).abs() < 1e-6 && (r[4] - 3.15).abs() < 1e-6);
    assert_eq!(d.remission().expect("rssi"), vec![0.0, 65535.0, 400.0, 0.0, 900.0]);
    assert_eq!(lmd::encode(Cola::B, "sSN", &d), p);
}

#[test]
fn lmdscandata_cola_a_is_the_same_telegram() {
    let d = lmd::decode(Cola::B, &annex_telegram_b()).expect("b");
    // the same telegram written in CoLa-A by hand: hex without leading zeros
    let a = "sSN LMDscandata 1 7 1234567 0 0 FFFE 10 EE6B287B EE6B2BE8 0 0 0 0 0 EA60 21C0 1 1E240 0 2 \
             DIST1 3DCCCCCD 00000000 86470 341 5 0 1 2EE0 F 7B0C \
             RSSI1 3F800000 00000000 86470 341 5 0 FFFF 190 0 384 0 0 1 4 RIG1 0 1 7EA C 10 F 1E 3B F423F 0";
    let da = lmd::decode(Cola::A, a.as_bytes()).expect("a");
    assert_eq!(da, d);
    assert_eq!(String::from_utf8(lmd::encode(Cola::A, "sSN", &d)).expect("ascii"), a);
}

#[test]
fn lmdscandata_refuses_lies_about_its_length() {
    let mut p = annex_telegram_b();
    // declare 40 000 values in the first channel: more than the telegram holds
    let at = p.windows(5).position(|w| w == b"DIST1").expect("channel") + 5 + 4 + 4 + 4 + 2;
    p[at..at + 2].copy_from_slice(&40_000u16.to_be_bytes());
    let e = lmd::decode(Cola::B, &p).expect_err("must refuse");
    assert!(e.what.contains("values"), "{e}");
    // truncated anywhere: an error, never a panic
    let p = annex_telegram_b();
    for n in 0..p.len() {
        assert!(lmd::decode(Cola::B, &p[..n]).is_err());
    }
}

#[test]
fn deframer_resynchronises_after_garbage_and_corruption() {
    let good = cola::frame(Cola::B, &annex_telegram_b());
    let mut bad = good.clone();
    let k = bad.len() / 2;
    bad[k] ^= 0x40; // one flipped bit: checksum fails
    let mut stream = b"\x00\x13garbage".to_vec();
    stream.extend_from_slice(&good);
    stream.extend_from_slice(&bad);
    stream.extend_from_slice(&good[..10]); // cut
    stream.extend_from_slice(&good);
    let mut d = Deframer::new(Cola::B, 1 << 20);
    let mut got = vec![];
    for chunk in stream.chunks(7) {
        d.push(chunk);
        while let Some(f) = d.next_frame() {
            got.push(f);
        }
    }
    assert_eq!(got.len(), 2, "the two whole telegrams come through");
    assert!(got.iter().all(|f| *f == annex_telegram_b()));
    assert!(d.corrupt >= 1);
}

#[test]
fn lms400_measurement_round_trip_and_checks() {
    let m = lms400::Measurement {
        format: lms400::FORMAT_DIST_REMISSION,
        distance_scaling: 1,
        start_angle: 550_000,
        step: 5_000,
        scan_frequency_hz: 190,
        remission_scaling: 1,
        remission_start: 0,
        remission_end: 255,
        distances: vec![0, 700, 1234, 3000],
        remissions: vec![0, 10, 200, 255],
        time_us: 0xFFFF_FF00,
        encoder_position: 42,
        encoder_speed: 3,
        scan_counter: 9,
        telegram_counter: 65_535,
    };
    let p = lms400::encode(&m);
    assert_eq!(p.len(), 20 + 4 * 3 + 16);
    // header little-endian as the open driver reads it
    assert_eq!(&p[..4], &[0x20, 0x00, 0x01, 0x00]);
    assert_eq!(u16::from_le_bytes([p[10], p[11]]), 4);
    assert_eq!(u16::from_le_bytes([p[20 + 12 + 14], p[20 + 12 + 15]]), 65_535);
    assert!(lms400::is_measurement(&p));
    let d = lms400::decode(&p).expect("decode");
    assert_eq!(d, m);
    let r = d.ranges_m();
    assert!(r[0].is_nan() && (r[2] - 1.234).abs() < 1e-12);
    for n in 0..p.len() {
        assert!(lms400::decode(&p[..n]).is_err());
    }
    assert_eq!(
        String::from_utf8(lms400::request_data(true)).expect("a"),
        "sMN mLRreqdata 20"
    );
    assert_eq!(
        String::from_utf8(lms400::set_access_mode(3, 0xF4724744)).expect("a"),
        "sMN SetAccessMode 03 F4724744"
    );
}

#[test]
fn rtde_packages_as_urs_client_library_spells_them() {
    assert_eq!(rtde::request_protocol_version(2), vec![0x00, 0x05, 0x56, 0x00, 0x02]);
    let o = rtde::setup_outputs(500.0, &["actual_q", "actual_qd"]);
    assert_eq!(
        o,
        vec![
            0x00, 0x1d, 0x4f, 0x40, 0x7f, 0x40, 0x00, 0x00, 0x00, 0x00, 0x00, 0x61, 0x63, 0x74, 0x75, 0x61, 0x6c, 0x5f,
            0x71, 0x2c, 0x61, 0x63, 0x74, 0x75, 0x61, 0x6c, 0x5f, 0x71, 0x64
        ]
    );
    let ans = [
        0x01, 0x44, 0x4f, 0x55, 0x42, 0x4c, 0x45, 0x2c, 0x56, 0x45, 0x43, 0x54, 0x4f, 0x52, 0x36, 0x44,
    ];
    let r = rtde::parse_setup_outputs(&ans, &["timestamp", "actual_TCP_pose"]).expect("recipe");
    assert_eq!(
        r,
        rtde::Recipe {
            id: 1,
            types: vec![rtde::VarType::Double, rtde::VarType::Vector6d]
        }
    );
    let nf = [
        0x00, 0x4e, 0x4f, 0x54, 0x5f, 0x46, 0x4f, 0x55, 0x4e, 0x44, 0x2c, 0x56, 0x45, 0x43, 0x54, 0x4f, 0x52, 0x36,
        0x44,
    ];
    let e = rtde::parse_setup_outputs(&nf, &["timestap", "actual_TCP_pose"]).expect_err("not found");
    assert!(e.what.contains("timestap"), "{e}");
    // a data package round trip, and a stream cut anywhere
    let vals = [12.5, 0.1, -0.2, 0.3, 0.01, -0.02, 3.0];
    let pkg = rtde::data_package(&r, &vals);
    let mut s = rtde::Splitter::default();
    s.push(&pkg[..5]);
    assert_eq!(s.next_package().expect("ok"), None);
    s.push(&pkg[5..]);
    let (k, payload) = s.next_package().expect("ok").expect("one");
    assert_eq!(k, rtde::DATA);
    assert_eq!(rtde::parse_data(&payload, &r).expect("data"), vals.to_vec());
    assert!(rtde::parse_data(&payload[..payload.len() - 1], &r).is_err());
    // rotation vector ↔ ZYZ
    let p = [0.4, -0.1, 0.5, 0.3, -1.2, 2.0];
    let back = rtde::zyz_to_pose(&rtde::pose_to_zyz(&p));
    for i in 0..6 {
        assert!((back[i] - p[i]).abs() < 1e-12);
    }
}

#[test]
fn rsi_packets() {
    let x = br#"<Rob Type="KUKA"><RIst X="445.5" Y="-0.1" Z='890.0' A="180.0" B="0.0" C="-90.0"/><RSol X="1"/><IPOC>4208163</IPOC></Rob>"#;
    let r = rsi::parse_rob(x).expect("rob");
    assert_eq!(r.ipoc, 4_208_163);
    assert_eq!(r.rist, [445.5, -0.1, 890.0, 180.0, 0.0, -90.0]);
    assert_eq!(rsi::parse_sen_ipoc(&rsi::sen_answer(r.ipoc)).expect("sen"), 4_208_163);
    assert!(rsi::parse_rob(b"<Rob><RIst X=\"1\" Y=\"2\" Z=\"3\" A=\"4\" B=\"5\"/><IPOC>1</IPOC></Rob>").is_err());
    let z = rsi::kuka_to_zyz(&[100.0, 200.0, 300.0, 30.0, -20.0, 10.0]);
    let k = rsi::zyz_to_kuka(&z);
    for (a, b) in k.iter().zip([100.0, 200.0, 300.0, 30.0, -20.0, 10.0]) {
        assert!((a - b).abs() < 1e-9);
    }
}

#[test]
fn smp_frames_and_crc() {
    // CRC-16/ARC check value ("123456789" → 0xBB3D)
    assert_eq!(smp::crc16(b"123456789"), 0xBB3D);
    let f = smp::move_pos(12, 35.0);
    assert_eq!(&f[..4], &[0x05, 12, 5, 0xB0]);
    let (fr, used) = smp::decode(&f).expect("ok").expect("frame");
    assert_eq!(
        (used, fr.cmd, fr.data.clone()),
        (f.len(), 0xB0, 35.0f32.to_le_bytes().to_vec())
    );
    let mut bad = f.clone();
    bad[5] ^= 1;
    assert!(smp::decode(&bad).is_err());
    assert_eq!(smp::decode(&f[..f.len() - 1]).expect("needs more"), None);
}

#[test]
fn pose_lines() {
    let s = pose_line::PoseSample {
        stamp: 12.25,
        pose: [0.1, -0.2, 0.3, 0.4, 1.5, -3.0],
    };
    assert_eq!(pose_line::parse(&pose_line::format(&s)).expect("ok"), Some(s));
    let mm = pose_line::parse("POSEMM 1 100 200 300 90 0 0")
        .expect("ok")
        .expect("some");
    assert!((mm.pose[1] - 0.2).abs() < 1e-15 && (mm.pose[3] - std::f64::consts::FRAC_PI_2).abs() < 1e-15);
    assert_eq!(pose_line::parse("# comment").expect("ok"), None);
    // as URScript's to_str prints a pose: p[x, y, z, rx, ry, rz]
    let u = pose_line::parse("POSEUR 2.5 p[0.1, -0.2, 0.3, 0.0, 3.14159, 0.0]")
        .expect("ok")
        .expect("some");
    let want = rtde::pose_to_zyz(&[0.1, -0.2, 0.3, 0.0, 3.14159, 0.0]);
    assert_eq!(u.stamp, 2.5);
    assert_eq!(u.pose, want);
    assert!(pose_line::parse("POSE 1 2 3").is_err());
    assert!(pose_line::parse("POSE 1 2 3 4 5 6 nan").is_err());
}
