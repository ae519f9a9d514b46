//! Bindings of `lamina::device` (the protocol codecs) and `lamina::timing` (clocks and
//! the arm track), for the rig's transport, the emulator and `lamina acquire`.

use crate::convert::{flat, flat1, rows, rows_to_py, vec_to_py};
use crate::errors::{invalid, run, to_py};
use crate::frames::PyHandEye;
use crate::scan::PyScanner;
use crate::types::PyCloud;
use lamina::device::cola::{self, Arg, Cola};
use lamina::device::{lmd, lms400, pose_line, rsi, rtde, smp, DecodeError};
use lamina::scan::Scanner;
use lamina::timing;
use numpy::{PyArray1, PyArray2, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::prelude::*;
use pyo3::types::PyBytes;

pyo3::create_exception!(
    _lamina,
    TelegramError,
    crate::errors::LaminaError,
    "A telegram or packet does not decode (the message says what and at which byte)."
);

fn terr(e: DecodeError) -> PyErr {
    TelegramError::new_err(e.to_string())
}

fn mode(m: &str) -> PyResult<Cola> {
    match m {
        "a" | "A" => Ok(Cola::A),
        "b" | "B" => Ok(Cola::B),
        _ => Err(invalid(format!("CoLa dialect must be 'a' or 'b', got '{m}'"))),
    }
}

/// Cuts a TCP byte stream into CoLa payloads (see `lamina::device::cola::Deframer`).
#[pyclass(module = "lamina._lamina", name = "ColaDeframer")]
pub struct PyDeframer {
    inner: cola::Deframer,
}

#[pymethods]
impl PyDeframer {
    #[new]
    #[pyo3(signature = (dialect="b", max_len=1 << 20))]
    fn new(dialect: &str, max_len: usize) -> PyResult<Self> {
        Ok(PyDeframer {
            inner: cola::Deframer::new(mode(dialect)?, max_len),
        })
    }
    /// Appends bytes; returns the complete payloads now buffered.
    fn push<'py>(&mut self, py: Python<'py>, data: &[u8]) -> Vec<Bound<'py, PyBytes>> {
        self.inner.push(data);
        let mut out = vec![];
        while let Some(f) = self.inner.next_frame() {
            out.push(PyBytes::new(py, &f));
        }
        out
    }
    #[getter]
    fn corrupt(&self) -> u64 {
        self.inner.corrupt
    }
    #[getter]
    fn skipped(&self) -> u64 {
        self.inner.skipped
    }
    #[getter]
    fn pending(&self) -> usize {
        self.inner.pending()
    }
}

/// Frames a payload (`dialect` 'a' or 'b').
#[pyfunction]
fn cola_frame<'py>(py: Python<'py>, dialect: &str, payload: &[u8]) -> PyResult<Bound<'py, PyBytes>> {
    Ok(PyBytes::new(py, &cola::frame(mode(dialect)?, payload)))
}

/// A SOPAS command payload; `args` are `(type, value)` with type one of u8 u16 u32 i8
/// i16 i32 f32 dec8 dec16 dec32 text.
#[pyfunction]
#[pyo3(signature = (dialect, kind, name, args=vec![]))]
fn sopas_command<'py>(
    py: Python<'py>,
    dialect: &str,
    kind: &str,
    name: &str,
    args: Vec<(String, Bound<'py, PyAny>)>,
) -> PyResult<Bound<'py, PyBytes>> {
    let mut a = Vec::with_capacity(args.len());
    for (t, v) in args {
        a.push(match t.as_str() {
            "u8" => Arg::U8(v.extract()?),
            "u16" => Arg::U16(v.extract()?),
            "u32" => Arg::U32(v.extract()?),
            "i8" => Arg::I8(v.extract()?),
            "i16" => Arg::I16(v.extract()?),
            "i32" => Arg::I32(v.extract()?),
            "f32" => Arg::F32(v.extract()?),
            "dec8" => Arg::Dec {
                value: v.extract()?,
                bytes: 1,
            },
            "dec16" => Arg::Dec {
                value: v.extract()?,
                bytes: 2,
            },
            "dec32" => Arg::Dec {
                value: v.extract()?,
                bytes: 4,
            },
            "text" => Arg::Text(v.extract()?),
            _ => return Err(invalid(format!("unknown SOPAS argument type '{t}'"))),
        });
    }
    Ok(PyBytes::new(py, &cola::command(mode(dialect)?, kind, name, &a)))
}

/// `(kind, name, args)` of a payload; `name` is '' for `sFA`.
#[pyfunction]
fn sopas_split<'py>(py: Python<'py>, payload: &[u8]) -> PyResult<(String, String, Bound<'py, PyBytes>)> {
    let t = cola::split(payload).map_err(terr)?;
    Ok((t.kind.to_string(), t.name.to_string(), PyBytes::new(py, t.args)))
}

/// `(code, text)` of an `sFA` telegram's arguments.
#[pyfunction]
fn sopas_error(dialect: &str, args: &[u8]) -> PyResult<(u16, String)> {
    let c = cola::error_code(mode(dialect)?, args).map_err(terr)?;
    Ok((c, cola::error_text(c).to_string()))
}

/// Unsigned integer arguments of a SOPAS answer (CoLa-A tokens or CoLa-B bytes of the
/// given widths), e.g. `sopas_uints('b', args, [1])` for `sAN SetAccessMode <ok>`.
#[pyfunction]
fn sopas_uints(dialect: &str, args: &[u8], widths: Vec<u8>) -> PyResult<Vec<u64>> {
    if let Some(w) = widths.iter().find(|w| ![1, 2, 4].contains(*w)) {
        return Err(terr(DecodeError::new(0, format!("width {w}"))));
    }
    // unsigned widths of at most 4 bytes: non-negative in i64
    let v = sopas_ints(dialect, args, widths.iter().map(|&w| w as i8).collect())?;
    Ok(v.into_iter().map(|x| x as u64).collect())
}

/// Integer arguments of a SOPAS answer with signedness: widths 1, 2, 4 unsigned,
/// −2, −4 signed (two's complement in CoLa-B, `+N`/`-N` or hex in CoLa-A), e.g.
/// `sopas_ints('b', args, [2, 4, -4, -4])` for `sRA LMPoutputRange`.
#[pyfunction]
fn sopas_ints(dialect: &str, args: &[u8], widths: Vec<i8>) -> PyResult<Vec<i64>> {
    let mut f = cola::Fields::new(mode(dialect)?, args, 0);
    widths
        .iter()
        .map(|w| match w {
            1 => f.u8().map(|v| v as i64),
            2 => f.u16().map(|v| v as i64),
            4 => f.u32().map(|v| v as i64),
            -2 => f.i16().map(|v| v as i64),
            -4 => f.i32().map(|v| v as i64),
            _ => Err(DecodeError::new(0, format!("width {w}"))),
        })
        .collect::<Result<_, _>>()
        .map_err(terr)
}

/// A decoded `LMDscandata` telegram.
#[pyclass(module = "lamina._lamina", name = "ScanTelegram")]
pub struct PyScanTelegram {
    inner: lmd::ScanData,
}

#[pymethods]
impl PyScanTelegram {
    #[getter]
    fn version(&self) -> u16 {
        self.inner.version
    }
    #[getter]
    fn serial(&self) -> u32 {
        self.inner.serial
    }
    #[getter]
    fn device_status(&self) -> (u8, u8) {
        (self.inner.device_status[0], self.inner.device_status[1])
    }
    #[getter]
    fn telegram_counter(&self) -> u16 {
        self.inner.telegram_counter
    }
    #[getter]
    fn scan_counter(&self) -> u16 {
        self.inner.scan_counter
    }
    #[getter]
    fn time_since_startup_us(&self) -> u32 {
        self.inner.time_since_startup_us
    }
    #[getter]
    fn time_of_transmission_us(&self) -> u32 {
        self.inner.time_of_transmission_us
    }
    #[getter]
    fn scan_hz(&self) -> f64 {
        self.inner.scan_hz()
    }
    /// Measurement (shot) frequency in Hz.
    #[getter]
    fn measurement_hz(&self) -> f64 {
        self.inner.measurement_frequency as f64 * 100.0
    }
    #[getter]
    fn encoders(&self) -> Vec<(u32, u16)> {
        self.inner.encoders.iter().map(|e| (e.position, e.speed)).collect()
    }
    /// `(start_deg, step_deg, count)` of the distance channel.
    #[getter]
    fn angles(&self) -> Option<(f64, f64, usize)> {
        self.inner
            .channel("DIST")
            .map(|c| (c.start_angle as f64 / 1e4, c.step as f64 / 1e4, c.values.len()))
    }
    #[getter]
    fn channels(&self) -> Vec<String> {
        self.inner
            .channels16
            .iter()
            .chain(&self.inner.channels8)
            .map(|c| c.name.clone())
            .collect()
    }
    #[getter]
    fn name(&self) -> Option<String> {
        self.inner.name.clone()
    }
    /// Ranges in metres (NaN where not a measurement), or None without `DIST1`.
    fn ranges<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray1<f64>>> {
        self.inner.ranges_m().map(|r| vec_to_py(py, r))
    }
    /// Remission per reading (RSSI1/REFL1 scaled), or None.
    fn remission<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray1<f64>>> {
        self.inner.remission().map(|r| vec_to_py(py, r))
    }
}

/// Decodes an `sSN`/`sRA LMDscandata` payload.
#[pyfunction]
fn lmd_decode(dialect: &str, payload: &[u8]) -> PyResult<PyScanTelegram> {
    Ok(PyScanTelegram {
        inner: lmd::decode(mode(dialect)?, payload).map_err(terr)?,
    })
}

/// A framed `sSN LMDscandata` telegram (the emulator's LMS4000): DIST1 in 1/10 mm
/// (scale 0.1; a range of 0/NaN or out of u16 becomes 0 = no echo), optional RSSI1.
#[pyfunction]
#[pyo3(signature = (dialect, ranges, start_deg, step_deg, telegram_counter, scan_counter, t_start_us, t_tx_us, scan_hz, measurement_hz, remission=None, encoder=None, serial=0))]
#[allow(clippy::too_many_arguments)]
fn lmd_telegram<'py>(
    py: Python<'py>,
    dialect: &str,
    ranges: PyReadonlyArray1<'py, f64>,
    start_deg: f64,
    step_deg: f64,
    telegram_counter: u16,
    scan_counter: u16,
    t_start_us: u32,
    t_tx_us: u32,
    scan_hz: f64,
    measurement_hz: f64,
    remission: Option<PyReadonlyArray1<'py, f64>>,
    encoder: Option<u32>,
    serial: u32,
) -> PyResult<Bound<'py, PyBytes>> {
    let m = mode(dialect)?;
    let r = flat1(&ranges);
    let dist: Vec<u16> = r
        .iter()
        .map(|&v| {
            let q = (v * 1e4).round();
            if v.is_finite() && (16.0..=65535.0).contains(&q) {
                q as u16
            } else {
                0
            }
        })
        .collect();
    let start = (start_deg * 1e4).round() as i32;
    let step = (step_deg * 1e4).round() as u16;
    let mut d = lmd::ScanData {
        version: 1,
        serial,
        telegram_counter,
        scan_counter,
        time_since_startup_us: t_start_us,
        time_of_transmission_us: t_tx_us,
        scan_frequency: (scan_hz * 100.0).round() as u32,
        measurement_frequency: (measurement_hz / 100.0).round() as u32,
        encoders: encoder
            .map(|p| vec![lmd::Encoder { position: p, speed: 0 }])
            .unwrap_or_default(),
        channels16: vec![lmd::Channel {
            name: "DIST1".into(),
            scale: 0.1,
            offset: 0.0,
            start_angle: start,
            step,
            values: dist,
        }],
        ..Default::default()
    };
    if let Some(rem) = remission {
        let v: Vec<u16> = flat1(&rem)
            .iter()
            .map(|&x| x.clamp(0.0, 65535.0).round() as u16)
            .collect();
        d.channels16.push(lmd::Channel {
            name: "RSSI1".into(),
            scale: 1.0,
            offset: 0.0,
            start_angle: start,
            step,
            values: v,
        });
    }
    Ok(PyBytes::new(py, &cola::frame(m, &lmd::encode(m, "sSN", &d))))
}

/// A decoded LMS400 measurement telegram.
#[pyclass(module = "lamina._lamina", name = "Lms400Telegram")]
pub struct PyLms400 {
    inner: lms400::Measurement,
}

#[pymethods]
impl PyLms400 {
    #[getter]
    fn time_us(&self) -> u32 {
        self.inner.time_us
    }
    #[getter]
    fn telegram_counter(&self) -> u16 {
        self.inner.telegram_counter
    }
    #[getter]
    fn scan_counter(&self) -> u16 {
        self.inner.scan_counter
    }
    #[getter]
    fn scan_hz(&self) -> f64 {
        self.inner.scan_frequency_hz as f64
    }
    #[getter]
    fn encoder(&self) -> (u32, u16) {
        (self.inner.encoder_position, self.inner.encoder_speed)
    }
    #[getter]
    fn angles(&self) -> (f64, f64, usize) {
        (
            self.inner.start_angle as f64 / 1e4,
            self.inner.step as f64 / 1e4,
            self.inner.distances.len().max(self.inner.remissions.len()),
        )
    }
    fn ranges<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vec_to_py(py, self.inner.ranges_m())
    }
    fn remission<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray1<f64>>> {
        (!self.inner.remissions.is_empty()).then(|| vec_to_py(py, self.inner.remission()))
    }
}

#[pyfunction]
fn lms400_is_measurement(payload: &[u8]) -> bool {
    lms400::is_measurement(payload)
}

#[pyfunction]
fn lms400_decode(payload: &[u8]) -> PyResult<PyLms400> {
    Ok(PyLms400 {
        inner: lms400::decode(payload).map_err(terr)?,
    })
}

/// A framed LMS400 measurement telegram (distances in mm, scaling 1).
#[pyfunction]
#[pyo3(signature = (ranges, start_deg, step_deg, scan_hz, time_us, scan_counter, telegram_counter, remission=None, encoder=0))]
#[allow(clippy::too_many_arguments)]
fn lms400_telegram<'py>(
    py: Python<'py>,
    ranges: PyReadonlyArray1<'py, f64>,
    start_deg: f64,
    step_deg: f64,
    scan_hz: f64,
    time_us: u32,
    scan_counter: u16,
    telegram_counter: u16,
    remission: Option<PyReadonlyArray1<'py, f64>>,
    encoder: u32,
) -> PyResult<Bound<'py, PyBytes>> {
    let r = flat1(&ranges);
    let distances: Vec<u16> = r
        .iter()
        .map(|&v| {
            let q = (v * 1e3).round();
            if v.is_finite() && (1.0..=65535.0).contains(&q) {
                q as u16
            } else {
                0
            }
        })
        .collect();
    let (format, remissions) = match remission {
        Some(rem) => (
            lms400::FORMAT_DIST_REMISSION,
            flat1(&rem).iter().map(|&x| x.clamp(0.0, 255.0).round() as u8).collect(),
        ),
        None => (lms400::FORMAT_DIST, vec![]),
    };
    let m = lms400::Measurement {
        format,
        distance_scaling: 1,
        start_angle: (start_deg * 1e4).round() as i32,
        step: (step_deg * 1e4).round() as u16,
        scan_frequency_hz: scan_hz.round() as u16,
        remission_scaling: 1,
        remission_start: 0,
        remission_end: 255,
        distances,
        remissions,
        time_us,
        encoder_position: encoder,
        encoder_speed: 0,
        scan_counter,
        telegram_counter,
    };
    Ok(PyBytes::new(py, &cola::frame(Cola::B, &lms400::encode(&m))))
}

/// LMS400 command payloads: `request_data`, `stop_data`, `set_access_mode`, `set_scan_config`.
#[pyfunction]
#[pyo3(signature = (what, with_remission=true, level=3, hash=0xF472_4744, freq_hz=190.0, resolution_deg=0.5, start_deg=55.0, range_deg=70.0))]
#[allow(clippy::too_many_arguments)]
fn lms400_command<'py>(
    py: Python<'py>,
    what: &str,
    with_remission: bool,
    level: u8,
    hash: u32,
    freq_hz: f64,
    resolution_deg: f64,
    start_deg: f64,
    range_deg: f64,
) -> PyResult<Bound<'py, PyBytes>> {
    let p = match what {
        "request_data" => lms400::request_data(with_remission),
        "stop_data" => lms400::stop_data(),
        "set_access_mode" => lms400::set_access_mode(level, hash),
        "set_scan_config" => lms400::set_scan_config(freq_hz, resolution_deg, start_deg, range_deg),
        _ => return Err(invalid(format!("unknown LMS400 command '{what}'"))),
    };
    Ok(PyBytes::new(py, &p))
}

// ---- RTDE ----

fn types_of(t: &[String]) -> PyResult<Vec<rtde::VarType>> {
    t.iter()
        .map(|s| rtde::VarType::parse(s).ok_or_else(|| invalid(format!("unknown RTDE type {s}"))))
        .collect()
}

#[pyfunction]
fn rtde_package<'py>(py: Python<'py>, kind: u8, payload: &[u8]) -> Bound<'py, PyBytes> {
    PyBytes::new(py, &rtde::package(kind, payload))
}

#[pyfunction]
fn rtde_request_protocol_version<'py>(py: Python<'py>, version: u16) -> Bound<'py, PyBytes> {
    PyBytes::new(py, &rtde::request_protocol_version(version))
}

#[pyfunction]
fn rtde_setup_outputs<'py>(py: Python<'py>, frequency_hz: f64, names: Vec<String>) -> Bound<'py, PyBytes> {
    let n: Vec<&str> = names.iter().map(String::as_str).collect();
    PyBytes::new(py, &rtde::setup_outputs(frequency_hz, &n))
}

/// `(recipe id, type names)` of an `O` answer; an error names missing outputs.
#[pyfunction]
fn rtde_parse_setup_outputs(payload: &[u8], names: Vec<String>) -> PyResult<(u8, Vec<String>)> {
    let n: Vec<&str> = names.iter().map(String::as_str).collect();
    let r = rtde::parse_setup_outputs(payload, &n).map_err(terr)?;
    Ok((r.id, r.types.iter().map(|t| t.name().to_string()).collect()))
}

/// An `O` answer (emulator): types by name, None for a name the controller lacks.
#[pyfunction]
fn rtde_setup_outputs_answer<'py>(
    py: Python<'py>,
    id: u8,
    types: Vec<Option<String>>,
) -> PyResult<Bound<'py, PyBytes>> {
    let t: Vec<Option<rtde::VarType>> = types
        .iter()
        .map(|t| {
            t.as_deref()
                .map(|s| rtde::VarType::parse(s).ok_or_else(|| invalid(format!("unknown RTDE type {s}"))))
                .transpose()
        })
        .collect::<PyResult<_>>()?;
    Ok(PyBytes::new(py, &rtde::setup_outputs_answer(id, &t)))
}

#[pyfunction]
fn rtde_parse_data(payload: &[u8], recipe_id: u8, types: Vec<String>) -> PyResult<Vec<f64>> {
    let r = rtde::Recipe {
        id: recipe_id,
        types: types_of(&types)?,
    };
    rtde::parse_data(payload, &r).map_err(terr)
}

#[pyfunction]
fn rtde_data_package<'py>(
    py: Python<'py>,
    recipe_id: u8,
    types: Vec<String>,
    values: Vec<f64>,
) -> PyResult<Bound<'py, PyBytes>> {
    let r = rtde::Recipe {
        id: recipe_id,
        types: types_of(&types)?,
    };
    Ok(PyBytes::new(py, &rtde::data_package(&r, &values)))
}

#[pyfunction]
fn rtde_parse_version(payload: &[u8]) -> PyResult<[u32; 4]> {
    rtde::parse_version(payload).map_err(terr)
}

#[pyfunction]
fn rtde_parse_text(payload: &[u8]) -> PyResult<(u8, String, String)> {
    rtde::parse_text(payload).map_err(terr)
}

/// Splits an RTDE byte stream into `(type, payload)` packages.
#[pyclass(module = "lamina._lamina", name = "RtdeSplitter")]
#[derive(Default)]
pub struct PyRtdeSplitter {
    inner: rtde::Splitter,
}

#[pymethods]
impl PyRtdeSplitter {
    #[new]
    fn new() -> Self {
        Self::default()
    }
    fn push<'py>(&mut self, py: Python<'py>, data: &[u8]) -> PyResult<Vec<(u8, Bound<'py, PyBytes>)>> {
        self.inner.push(data);
        let mut out = vec![];
        while let Some((k, p)) = self.inner.next_package().map_err(terr)? {
            out.push((k, PyBytes::new(py, &p)));
        }
        Ok(out)
    }
}

/// UR poses (n × 6: x y z m, rotation vector rad) → ZYZ poses, or back.
#[pyfunction]
#[pyo3(signature = (poses, inverse=false))]
fn ur_pose_zyz<'py>(
    py: Python<'py>,
    poses: PyReadonlyArray2<'py, f64>,
    inverse: bool,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let p = rows::<6>(&poses, "poses")?;
    rows_to_py(
        py,
        p.iter()
            .map(|q| {
                if inverse {
                    rtde::zyz_to_pose(q)
                } else {
                    rtde::pose_to_zyz(q)
                }
            })
            .collect(),
    )
}

// ---- RSI, SMP, pose lines ----

/// `(X Y Z A B C, IPOC)` of a `<Rob>` packet.
#[pyfunction]
fn rsi_parse_rob(packet: &[u8]) -> PyResult<([f64; 6], u64)> {
    let r = rsi::parse_rob(packet).map_err(terr)?;
    Ok((r.rist, r.ipoc))
}
#[pyfunction]
fn rsi_sen_answer<'py>(py: Python<'py>, ipoc: u64) -> Bound<'py, PyBytes> {
    PyBytes::new(py, &rsi::sen_answer(ipoc))
}
#[pyfunction]
fn rsi_parse_sen_ipoc(packet: &[u8]) -> PyResult<u64> {
    rsi::parse_sen_ipoc(packet).map_err(terr)
}
#[pyfunction]
fn rsi_rob_packet<'py>(py: Python<'py>, rist: [f64; 6], ipoc: u64) -> Bound<'py, PyBytes> {
    PyBytes::new(py, &rsi::rob_packet(&rist, ipoc))
}
/// KUKA X Y Z A B C (mm, deg) → ZYZ (m, rad), or back.
#[pyfunction]
#[pyo3(signature = (pose, inverse=false))]
fn kuka_pose_zyz(pose: [f64; 6], inverse: bool) -> [f64; 6] {
    if inverse {
        rsi::zyz_to_kuka(&pose)
    } else {
        rsi::kuka_to_zyz(&pose)
    }
}

/// SMP frames to the PG 70: `move_pos` (mm), `reference`, `stop`, `acknowledge`, `get_state`.
#[pyfunction]
#[pyo3(signature = (what, module_id, position_mm=0.0))]
fn smp_command<'py>(py: Python<'py>, what: &str, module_id: u8, position_mm: f32) -> PyResult<Bound<'py, PyBytes>> {
    let f = match what {
        "move_pos" => smp::move_pos(module_id, position_mm),
        "reference" => smp::reference(module_id),
        "stop" => smp::stop(module_id),
        "acknowledge" => smp::acknowledge(module_id),
        "get_state" => smp::get_state(module_id),
        _ => return Err(invalid(format!("unknown SMP command '{what}'"))),
    };
    Ok(PyBytes::new(py, &f))
}

/// Decodes one SMP frame at the front of `buf`: `None` if more bytes are needed, else
/// `(group, id, cmd, data, used)`.
#[pyfunction]
fn smp_decode<'py>(py: Python<'py>, buf: &[u8]) -> PyResult<Option<(u8, u8, u8, Bound<'py, PyBytes>, usize)>> {
    Ok(smp::decode(buf)
        .map_err(terr)?
        .map(|(f, n)| (f.group, f.id, f.cmd, PyBytes::new(py, &f.data), n)))
}

/// A framed SMP answer (emulator): `cmd` with `data`.
#[pyfunction]
fn smp_answer<'py>(py: Python<'py>, module_id: u8, cmd: u8, data: &[u8]) -> Bound<'py, PyBytes> {
    PyBytes::new(py, &smp::frame(smp::FROM_MODULE, module_id, cmd, data))
}

/// `(stamp, pose)` of a pose line, or None for a comment or blank line.
#[pyfunction]
fn pose_line_parse(line: &str) -> PyResult<Option<(f64, [f64; 6])>> {
    Ok(pose_line::parse(line).map_err(terr)?.map(|s| (s.stamp, s.pose)))
}
#[pyfunction]
fn pose_line_format(stamp: f64, pose: [f64; 6]) -> String {
    pose_line::format(&pose_line::PoseSample { stamp, pose })
}

// ---- timing ----

/// Host time as an affine function of a device clock, fitted on the lower envelope.
#[pyclass(module = "lamina._lamina", name = "ClockFit")]
#[derive(Clone)]
pub struct PyClockFit {
    inner: timing::ClockFit,
}

#[pymethods]
impl PyClockFit {
    #[getter]
    fn offset(&self) -> f64 {
        self.inner.offset
    }
    #[getter]
    fn device_ref(&self) -> f64 {
        self.inner.device_ref
    }
    #[getter]
    fn drift(&self) -> f64 {
        self.inner.drift
    }
    #[getter]
    fn samples(&self) -> usize {
        self.inner.samples
    }
    #[getter]
    fn residual_median(&self) -> f64 {
        self.inner.residual_median
    }
    #[getter]
    fn residual_p99(&self) -> f64 {
        self.inner.residual_p99
    }
    #[getter]
    fn uncertainty(&self) -> f64 {
        self.inner.uncertainty
    }
    /// Host times of device times.
    fn host<'py>(&self, py: Python<'py>, device: PyReadonlyArray1<'py, f64>) -> Bound<'py, PyArray1<f64>> {
        vec_to_py(py, flat1(&device).iter().map(|&d| self.inner.host(d)).collect())
    }
}

#[pyfunction]
fn fit_clock(
    py: Python<'_>,
    device: PyReadonlyArray1<'_, f64>,
    host: PyReadonlyArray1<'_, f64>,
) -> PyResult<PyClockFit> {
    let (d, h) = (flat1(&device), flat1(&host));
    Ok(PyClockFit {
        inner: run(py, || timing::fit_clock(&d, &h))?,
    })
}

/// Arm samples on the host clock (see `lamina::timing::PoseTrack`).
#[pyclass(module = "lamina._lamina", name = "PoseTrack")]
pub struct PyPoseTrack {
    inner: timing::PoseTrack,
}

#[pymethods]
impl PyPoseTrack {
    #[new]
    fn new(py: Python<'_>, stamps: PyReadonlyArray1<'_, f64>, poses: PyReadonlyArray2<'_, f64>) -> PyResult<Self> {
        let (t, p) = (flat1(&stamps), rows::<6>(&poses, "poses")?);
        Ok(PyPoseTrack {
            inner: run(py, || timing::PoseTrack::new(&t, &p))?,
        })
    }
    #[getter]
    fn period(&self) -> f64 {
        self.inner.period()
    }
    #[getter]
    fn span(&self) -> (f64, f64) {
        self.inner.span()
    }
    fn __len__(&self) -> usize {
        self.inner.len()
    }
    /// Poses at host times → (n × 6 ZYZ poses, n valid flags); invalid rows are NaN.
    fn at<'py>(
        &self,
        py: Python<'py>,
        times: PyReadonlyArray1<'py, f64>,
    ) -> PyResult<(Bound<'py, PyArray2<f64>>, Bound<'py, PyArray1<bool>>)> {
        let t = flat1(&times);
        let mut ok = Vec::with_capacity(t.len());
        let p: Vec<[f64; 6]> = t
            .iter()
            .map(|&s| match self.inner.at(s) {
                Some(p) => {
                    ok.push(true);
                    p
                }
                None => {
                    ok.push(false);
                    [f64::NAN; 6]
                }
            })
            .collect();
        Ok((rows_to_py(py, p)?, vec_to_py(py, ok)))
    }
}

/// Log → cloud with per-ray poses: ranges S × N, `first` and `last` S × 6 (tool poses
/// at the first and the last ray of each scan). Returns the Cloud of `transform`.
#[pyfunction]
#[pyo3(signature = (ranges, first, last, scanner=None, hand_eye=None))]
fn transform_rays<'py>(
    py: Python<'py>,
    ranges: PyReadonlyArray2<'py, f64>,
    first: PyReadonlyArray2<'py, f64>,
    last: PyReadonlyArray2<'py, f64>,
    scanner: Option<PyScanner>,
    hand_eye: Option<PyHandEye>,
) -> PyResult<Py<PyCloud>> {
    let n = ranges.as_array().shape()[1];
    let r = flat(&ranges);
    let (a, b) = (rows::<6>(&first, "first")?, rows::<6>(&last, "last")?);
    let sc = scanner.map_or_else(Scanner::default, |s| s.inner);
    let he = hand_eye.map(|h| h.inner).unwrap_or_default();
    let c = run(py, || lamina::scan::transform_rays(&r, n, &a, &b, &sc, &he))?;
    PyCloud::from_core(py, c)
}

/// Both clock fits on a sliding window, scans released with their first- and last-ray
/// poses as the arm's samples cover them (see `lamina::timing::OnlineSync`); `drain`
/// can project the released scans too.
#[pyclass(module = "lamina._lamina", name = "OnlineSync")]
pub struct PyOnlineSync {
    inner: timing::OnlineSync,
    /// With a scanner given: the projection of released scans (its per-ray table made once).
    projector: Option<lamina::scan::RayProjector>,
}

#[pymethods]
impl PyOnlineSync {
    #[new]
    #[pyo3(signature = (first_ray_s, last_ray_s, window_s=20.0, refit_s=0.5, max_pending=4096, scanner=None, hand_eye=None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        first_ray_s: f64,
        last_ray_s: f64,
        window_s: f64,
        refit_s: f64,
        max_pending: usize,
        scanner: Option<PyScanner>,
        hand_eye: Option<PyHandEye>,
    ) -> PyResult<Self> {
        let cfg = timing::OnlineConfig {
            window_s,
            refit_s,
            first_ray_s,
            last_ray_s,
            max_pending,
        };
        Ok(PyOnlineSync {
            inner: timing::OnlineSync::new(cfg).map_err(to_py)?,
            projector: scanner
                .map(|sc| {
                    let he = hand_eye.map(|h| h.inner).unwrap_or_default();
                    lamina::scan::RayProjector::new(&sc.inner, &he, sc.inner.rays())
                })
                .transpose()
                .map_err(to_py)?,
        })
    }
    /// An arm sample: controller stamp, host receive time (s), ZYZ pose (m, rad).
    fn add_sample(&mut self, stamp: f64, host: f64, pose: [f64; 6]) -> PyResult<()> {
        self.inner.add_sample(stamp, host, pose).map_err(to_py)
    }
    /// A scan: its id, device time of the zero index and of transmission, host receive
    /// time (s), ranges (m).
    fn add_scan(
        &mut self,
        id: u64,
        t_zero_dev: f64,
        t_tx_dev: f64,
        host: f64,
        ranges: PyReadonlyArray1<'_, f64>,
    ) -> PyResult<()> {
        self.inner
            .add_scan(id, t_zero_dev, t_tx_dev, host, flat1(&ranges).into_owned())
            .map_err(to_py)
    }
    /// The scans now covered → None, or (ids, host time of the first ray, first-ray
    /// poses n × 6, last-ray poses n × 6, the Cloud of `transform_rays` or None);
    /// with `project` and a scanner given at construction, the scans are projected
    /// (cloud `scan` = row in ids).
    #[pyo3(signature = (now, project=true))]
    #[allow(clippy::type_complexity)]
    fn drain<'py>(
        &mut self,
        py: Python<'py>,
        now: f64,
        project: bool,
    ) -> PyResult<
        Option<(
            Bound<'py, PyArray1<u64>>,
            Bound<'py, PyArray1<f64>>,
            Bound<'py, PyArray2<f64>>,
            Bound<'py, PyArray2<f64>>,
            Option<Py<PyCloud>>,
        )>,
    > {
        let (inner, projector) = (&mut self.inner, self.projector.as_ref().filter(|_| project));
        let (ready, cloud) = run(py, || {
            let ready = inner.drain(now);
            let Some(proj) = projector.filter(|_| !ready.is_empty()) else {
                return Ok((ready, None));
            };
            let n = proj.rays();
            let mut r = Vec::with_capacity(n * ready.len());
            let (mut a, mut b) = (Vec::with_capacity(ready.len()), Vec::with_capacity(ready.len()));
            for s in &ready {
                if s.ranges.len() != n {
                    return Err(lamina::Error::invalid(format!(
                        "scan {} has {} ranges, the scanner {n} rays",
                        s.id,
                        s.ranges.len()
                    )));
                }
                r.extend_from_slice(&s.ranges);
                a.push(s.first);
                b.push(s.last);
            }
            let cloud = proj.project(&r, &a, &b)?;
            Ok((ready, Some(cloud)))
        })?;
        if ready.is_empty() {
            return Ok(None);
        }
        let ids = vec_to_py(py, ready.iter().map(|s| s.id).collect());
        let t = vec_to_py(py, ready.iter().map(|s| s.t_first).collect());
        let first = rows_to_py(py, ready.iter().map(|s| s.first).collect())?;
        let last = rows_to_py(py, ready.iter().map(|s| s.last).collect())?;
        let cloud = cloud.map(|c| PyCloud::from_core(py, c)).transpose()?;
        Ok(Some((ids, t, first, last, cloud)))
    }
    #[getter]
    fn pending(&self) -> usize {
        self.inner.pending()
    }
    #[getter]
    fn dropped_no_pose(&self) -> u64 {
        self.inner.dropped_no_pose
    }
    #[getter]
    fn dropped_backlog(&self) -> u64 {
        self.inner.dropped_backlog
    }
    #[getter]
    fn refits(&self) -> u64 {
        self.inner.refits
    }
    /// The current scanner and arm clock fits (None until both streams have 8 samples).
    #[getter]
    fn fits(&self) -> (Option<PyClockFit>, Option<PyClockFit>) {
        let (a, b) = self.inner.fits();
        (a.map(|inner| PyClockFit { inner }), b.map(|inner| PyClockFit { inner }))
    }
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("TelegramError", py.get_type::<TelegramError>())?;
    m.add_class::<PyDeframer>()?;
    m.add_class::<PyScanTelegram>()?;
    m.add_class::<PyLms400>()?;
    m.add_class::<PyRtdeSplitter>()?;
    m.add_class::<PyClockFit>()?;
    m.add_class::<PyPoseTrack>()?;
    m.add_class::<PyOnlineSync>()?;
    for f in [
        wrap_pyfunction!(cola_frame, m)?,
        wrap_pyfunction!(sopas_command, m)?,
        wrap_pyfunction!(sopas_split, m)?,
        wrap_pyfunction!(sopas_error, m)?,
        wrap_pyfunction!(sopas_uints, m)?,
        wrap_pyfunction!(sopas_ints, m)?,
        wrap_pyfunction!(lmd_decode, m)?,
        wrap_pyfunction!(lmd_telegram, m)?,
        wrap_pyfunction!(lms400_is_measurement, m)?,
        wrap_pyfunction!(lms400_decode, m)?,
        wrap_pyfunction!(lms400_telegram, m)?,
        wrap_pyfunction!(lms400_command, m)?,
        wrap_pyfunction!(rtde_package, m)?,
        wrap_pyfunction!(rtde_request_protocol_version, m)?,
        wrap_pyfunction!(rtde_setup_outputs, m)?,
        wrap_pyfunction!(rtde_parse_setup_outputs, m)?,
        wrap_pyfunction!(rtde_setup_outputs_answer, m)?,
        wrap_pyfunction!(rtde_parse_data, m)?,
        wrap_pyfunction!(rtde_data_package, m)?,
        wrap_pyfunction!(rtde_parse_version, m)?,
        wrap_pyfunction!(rtde_parse_text, m)?,
        wrap_pyfunction!(ur_pose_zyz, m)?,
        wrap_pyfunction!(rsi_parse_rob, m)?,
        wrap_pyfunction!(rsi_sen_answer, m)?,
        wrap_pyfunction!(rsi_parse_sen_ipoc, m)?,
        wrap_pyfunction!(rsi_rob_packet, m)?,
        wrap_pyfunction!(kuka_pose_zyz, m)?,
        wrap_pyfunction!(smp_command, m)?,
        wrap_pyfunction!(smp_decode, m)?,
        wrap_pyfunction!(smp_answer, m)?,
        wrap_pyfunction!(pose_line_parse, m)?,
        wrap_pyfunction!(pose_line_format, m)?,
        wrap_pyfunction!(fit_clock, m)?,
        wrap_pyfunction!(transform_rays, m)?,
    ] {
        m.add_function(f)?;
    }
    Ok(())
}
