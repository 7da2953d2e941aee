//! Reading a recording: CSV `t,<channel>...` (as `sim-publisher signal` writes), NPY or WAV,
//! into named channels and a sample interval. Every refusal is a one-line [`BadArgument`].

use std::path::Path;

use pipeline::cli::BadArgument;

/// Largest recording file, bytes.
pub const MAX_RECORDING_BYTES: u64 = 8 << 20;

/// Most values a recording may decode to, all columns together (time included), and most
/// samples a resampled channel may have: 2^21 (5.8 hours at dt = 0.01). With the file's bytes
/// this keeps a replay under the pipeline's 64 MiB whatever file is given.
pub const MAX_RECORDING_VALUES: usize = 1 << 21;

fn too_many(values: usize) -> BadArgument {
    bad(format!(
        "{values} values, more than the {MAX_RECORDING_VALUES} a recording may hold"
    ))
}

/// A decoded recording.
#[derive(Debug, Clone, PartialEq)]
pub struct Recording {
    /// Channel names (CSV header; `0`, `1`, ... for NPY and WAV).
    pub names: Vec<String>,
    /// Samples per channel, all of one length.
    pub channels: Vec<Vec<f64>>,
    /// Sample interval, convective time units (`None`: the file does not say).
    pub dt: Option<f64>,
}

fn bad(message: impl Into<String>) -> BadArgument {
    BadArgument(message.into())
}

/// Reads `path` by its extension: `.csv`, `.npy` or `.wav`.
pub fn read(path: &Path) -> Result<Recording, BadArgument> {
    let extension = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    let parse: fn(&[u8]) -> Result<Recording, BadArgument> = match extension.as_deref() {
        Some("csv") => |b| csv(std::str::from_utf8(b).map_err(|_| bad("not UTF-8 text"))?),
        Some("npy") => npy,
        Some("wav") => wav,
        _ => return Err(bad("expected a .csv, .npy or .wav file")),
    };
    let bytes =
        pipeline::input::read_bounded(path, MAX_RECORDING_BYTES, "recording").map_err(|e| {
            let cause = std::error::Error::source(&e).map_or(String::new(), |c| format!(": {c}"));
            bad(format!("{e}{cause}"))
        })?;
    let recording = parse(&bytes)?;
    if recording.channels.first().is_none_or(Vec::is_empty) {
        return Err(bad("no samples"));
    }
    Ok(recording)
}

/// `t,<channel>...` with one header line; `t` must step evenly.
pub fn csv(text: &str) -> Result<Recording, BadArgument> {
    let mut lines = text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty());
    let (_, header) = lines.next().ok_or_else(|| bad("empty CSV"))?;
    let names: Vec<String> = header.split(',').map(|s| s.trim().to_string()).collect();
    if names.len() < 2 || names[0] != "t" {
        return Err(bad(format!(
            "CSV header must be t,<channel>... (got {:?})",
            header.chars().take(60).collect::<String>()
        )));
    }
    let mut times = Vec::new();
    let mut channels = vec![Vec::new(); names.len() - 1];
    for (i, line) in lines {
        if (times.len() + 1) * names.len() > MAX_RECORDING_VALUES {
            return Err(too_many((times.len() + 1) * names.len()));
        }
        let mut fields = line.split(',');
        let row = i + 1;
        let mut value = |what: &str| -> Result<f64, BadArgument> {
            let field = fields
                .next()
                .ok_or_else(|| bad(format!("line {row}: missing {what}")))?;
            let v: f64 = field
                .trim()
                .parse()
                .map_err(|_| bad(format!("line {row}: {what} is not a number")))?;
            if v.is_finite() {
                Ok(v)
            } else {
                Err(bad(format!("line {row}: {what} is not finite")))
            }
        };
        times.push(value("t")?);
        for (c, name) in channels.iter_mut().zip(&names[1..]) {
            c.push(value(name)?);
        }
        if fields.next().is_some() {
            return Err(bad(format!("line {row}: more fields than the header")));
        }
    }
    let dt = even_step(&times)?;
    Ok(Recording {
        names: names[1..].to_vec(),
        channels,
        dt,
    })
}

/// The step of evenly spaced times (`None` for a single sample).
fn even_step(times: &[f64]) -> Result<Option<f64>, BadArgument> {
    if times.len() < 2 {
        return Ok(None);
    }
    let dt = (times[times.len() - 1] - times[0]) / (times.len() - 1) as f64;
    if dt.is_nan() || dt <= 0.0 {
        return Err(bad("t must increase"));
    }
    // `signal` prints t with two decimals: allow the rounding of the printed value.
    let tolerance = 1e-6 * dt.max(1.0) + 0.5e-2 * dt;
    for (i, pair) in times.windows(2).enumerate() {
        if ((pair[1] - pair[0]) - dt).abs() > tolerance {
            return Err(bad(format!(
                "t steps unevenly at line {} ({} then {})",
                i + 3,
                pair[0],
                pair[1]
            )));
        }
    }
    Ok(Some(dt))
}

/// NPY (version 1-3), little-endian `<f4` or `<f8`, C order: shape `(n,)` (one channel, no time)
/// or `(n, 1 + channels)` whose column 0 is t.
pub fn npy(bytes: &[u8]) -> Result<Recording, BadArgument> {
    let magic = b"\x93NUMPY";
    if bytes.len() < 10 || &bytes[..6] != magic {
        return Err(bad("not an NPY file (bad magic)"));
    }
    let (header_len, start) = match bytes[6] {
        1 => (
            usize::from(u16::from_le_bytes([bytes[8], bytes[9]])),
            10usize,
        ),
        2 | 3 if bytes.len() >= 12 => (
            u32::from_le_bytes([bytes[8], bytes[9], bytes[10], bytes[11]]) as usize,
            12,
        ),
        v => return Err(bad(format!("NPY version {v} is not supported"))),
    };
    let header = bytes
        .get(start..start.saturating_add(header_len))
        .and_then(|h| std::str::from_utf8(h).ok())
        .ok_or_else(|| bad("truncated NPY header"))?;
    let size = if header.contains("'<f8'") {
        8
    } else if header.contains("'<f4'") {
        4
    } else {
        return Err(bad("NPY dtype must be little-endian <f4 or <f8"));
    };
    if header.contains("'fortran_order': True") {
        return Err(bad("NPY must be in C order"));
    }
    let shape = npy_shape(header)?;
    let data = &bytes[start + header_len..];
    let (rows, cols) = match shape.as_slice() {
        [n] => (*n, 1),
        [n, c] if *c >= 2 => (*n, *c),
        _ => return Err(bad("NPY shape must be (n,) or (n, 1 + channels)")),
    };
    if rows.saturating_mul(cols) > MAX_RECORDING_VALUES {
        return Err(too_many(rows.saturating_mul(cols)));
    }
    let count = rows
        .checked_mul(cols)
        .filter(|c| c.checked_mul(size) == Some(data.len()))
        .ok_or_else(|| bad("NPY data length does not match its shape"))?;
    let values: Vec<f64> = data
        .chunks_exact(size)
        .take(count)
        .map(|b| match size {
            8 => f64::from_le_bytes(b.try_into().unwrap_or([0; 8])),
            _ => f64::from(f32::from_le_bytes(b.try_into().unwrap_or([0; 4]))),
        })
        .collect();
    if let Some(i) = values.iter().position(|v| !v.is_finite()) {
        return Err(bad(format!("NPY value {i} is not finite")));
    }
    if cols == 1 {
        return Ok(Recording {
            names: vec!["0".into()],
            channels: vec![values],
            dt: None,
        });
    }
    let times: Vec<f64> = values.iter().step_by(cols).copied().collect();
    let channels = (1..cols)
        .map(|c| values.iter().skip(c).step_by(cols).copied().collect())
        .collect();
    Ok(Recording {
        names: (0..cols - 1).map(|c| c.to_string()).collect(),
        channels,
        dt: even_step(&times)?,
    })
}

fn npy_shape(header: &str) -> Result<Vec<usize>, BadArgument> {
    let after = header
        .split("'shape':")
        .nth(1)
        .ok_or_else(|| bad("NPY header has no shape"))?;
    let open = after.find('(').ok_or_else(|| bad("bad NPY shape"))?;
    let close = after.find(')').ok_or_else(|| bad("bad NPY shape"))?;
    after
        .get(open + 1..close)
        .ok_or_else(|| bad("bad NPY shape"))?
        .split(',')
        .map(str::trim)
        .filter(|s| !s.is_empty())
        .map(|s| s.parse().map_err(|_| bad("bad NPY shape")))
        .collect()
}

/// WAV (RIFF): PCM 16-bit integer (scaled to [-1, 1)) or 32-bit IEEE float; the sample rate in
/// Hz is samples per convective time unit (1 time unit = 1 s of real time, the stream's rate 1).
pub fn wav(bytes: &[u8]) -> Result<Recording, BadArgument> {
    if bytes.len() < 12 || &bytes[..4] != b"RIFF" || &bytes[8..12] != b"WAVE" {
        return Err(bad("not a WAV file (no RIFF/WAVE header)"));
    }
    let mut format = None;
    let mut data = None;
    let mut at = 12;
    while at + 8 <= bytes.len() {
        let id = &bytes[at..at + 4];
        let len = u32::from_le_bytes([bytes[at + 4], bytes[at + 5], bytes[at + 6], bytes[at + 7]])
            as usize;
        let body = bytes
            .get(at + 8..(at + 8).saturating_add(len))
            .ok_or_else(|| bad("truncated WAV chunk"))?;
        match id {
            b"fmt " if body.len() >= 16 => format = Some(body),
            b"data" => data = Some(body),
            _ => {}
        }
        at = at + 8 + len + (len & 1);
    }
    let format = format.ok_or_else(|| bad("WAV has no fmt chunk"))?;
    let data = data.ok_or_else(|| bad("WAV has no data chunk"))?;
    let tag = u16::from_le_bytes([format[0], format[1]]);
    let channel_count = usize::from(u16::from_le_bytes([format[2], format[3]]));
    let rate = u32::from_le_bytes([format[4], format[5], format[6], format[7]]);
    let bits = u16::from_le_bytes([format[14], format[15]]);
    let size = match (tag, bits) {
        (1, 16) => 2,
        (3, 32) => 4,
        _ => {
            return Err(bad(format!(
                "WAV must be 16-bit PCM or 32-bit float (format {tag}, {bits} bits)"
            )));
        }
    };
    if channel_count == 0 || rate == 0 {
        return Err(bad("WAV has no channels or no sample rate"));
    }
    let frame = size * channel_count;
    if data.len() % frame != 0 {
        return Err(bad("WAV data is not a whole number of frames"));
    }
    if data.len() / size > MAX_RECORDING_VALUES {
        return Err(too_many(data.len() / size));
    }
    let mut channels = vec![Vec::with_capacity(data.len() / frame); channel_count];
    for f in data.chunks_exact(frame) {
        for (c, s) in channels.iter_mut().zip(f.chunks_exact(size)) {
            let v = match size {
                2 => f64::from(i16::from_le_bytes([s[0], s[1]])) / 32768.0,
                _ => f64::from(f32::from_le_bytes([s[0], s[1], s[2], s[3]])),
            };
            if !v.is_finite() {
                return Err(bad("WAV holds a non-finite sample"));
            }
            c.push(v);
        }
    }
    Ok(Recording {
        names: (0..channel_count).map(|c| c.to_string()).collect(),
        channels,
        dt: Some(1.0 / f64::from(rate)),
    })
}

/// Linear interpolation of `samples` at interval `from` onto interval `to`, over the same span;
/// refused when that would be more than [`MAX_RECORDING_VALUES`] samples.
pub fn resample(samples: &[f64], from: f64, to: f64) -> Result<Vec<f64>, BadArgument> {
    let span = (samples.len().saturating_sub(1)) as f64 * from;
    let n = (span / to + 1e-9).floor() + 1.0;
    if !(n.is_finite() && n <= MAX_RECORDING_VALUES as f64) || samples.is_empty() {
        return Err(bad(format!(
            "resampled to {to} the recording would have {n:.0} samples, more than {MAX_RECORDING_VALUES}"
        )));
    }
    Ok((0..n as usize)
        .map(|i| {
            let x = i as f64 * to / from;
            let j = (x.floor() as usize).min(samples.len() - 1);
            let frac = x - j as f64;
            match samples.get(j + 1) {
                Some(next) => samples[j] + frac * (next - samples[j]),
                None => samples[j],
            }
        })
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn csv_reads_channels_and_its_step() {
        let r = csv("t,u\n0.00,1.5\n0.01,-2\n0.02,0.25\n").unwrap();
        assert_eq!(r.names, ["u"]);
        assert_eq!(r.channels, [vec![1.5, -2.0, 0.25]]);
        assert!((r.dt.unwrap() - 0.01).abs() < 1e-15);
        let two = csv("t,a,b\n0,1,2\n0.5,3,4\n").unwrap();
        assert_eq!(two.channels, [vec![1.0, 3.0], vec![2.0, 4.0]]);
    }

    #[test]
    fn bad_csv_is_refused_on_one_line() {
        for (text, wanted) in [
            ("", "empty"),
            ("x,u\n0,1\n", "header"),
            ("t,u\n0,1\n0.01,oops\n", "line 3: u is not a number"),
            ("t,u\n0,1\n0.01\n", "missing u"),
            ("t,u\n0,1\n0.01,NaN\n", "not finite"),
            ("t,u\n0,1\n0.01,2\n0.05,3\n", "unevenly"),
            ("t,u\n0,1\n0.01,2,3\n", "more fields"),
        ] {
            let err = csv(text).expect_err(text).0;
            assert!(
                err.contains(wanted) && !err.contains('\n'),
                "{text:?}: {err}"
            );
        }
    }

    fn npy_bytes(descr: &str, shape: &str, data: &[u8]) -> Vec<u8> {
        let mut header =
            format!("{{'descr': '{descr}', 'fortran_order': False, 'shape': {shape}, }}");
        while (10 + header.len() + 1) % 64 != 0 {
            header.push(' ');
        }
        header.push('\n');
        let mut out = b"\x93NUMPY\x01\x00".to_vec();
        out.extend((header.len() as u16).to_le_bytes());
        out.extend(header.as_bytes());
        out.extend(data);
        out
    }

    #[test]
    fn npy_reads_f4_vectors_and_f8_tables_with_time() {
        let data: Vec<u8> = [1.0f32, -0.5]
            .iter()
            .flat_map(|v| v.to_le_bytes())
            .collect();
        let r = npy(&npy_bytes("<f4", "(2,)", &data)).unwrap();
        assert_eq!(r.channels, [vec![1.0, -0.5]]);
        assert_eq!(r.dt, None);
        let table: Vec<u8> = [0.0f64, 7.0, 0.01, 8.0, 0.02, 9.0]
            .iter()
            .flat_map(|v| v.to_le_bytes())
            .collect();
        let r = npy(&npy_bytes("<f8", "(3, 2)", &table)).unwrap();
        assert_eq!(r.channels, [vec![7.0, 8.0, 9.0]]);
        assert!((r.dt.unwrap() - 0.01).abs() < 1e-12);
        for bytes in [
            npy_bytes("<i4", "(2,)", &data),
            npy_bytes("<f4", "(3,)", &data),
            b"NUMPY".to_vec(),
        ] {
            assert!(npy(&bytes).is_err());
        }
    }

    fn wav_bytes(tag: u16, bits: u16, rate: u32, channels: u16, data: &[u8]) -> Vec<u8> {
        let mut out = b"RIFF".to_vec();
        out.extend((36 + data.len() as u32).to_le_bytes());
        out.extend(b"WAVEfmt ");
        out.extend(16u32.to_le_bytes());
        out.extend(tag.to_le_bytes());
        out.extend(channels.to_le_bytes());
        out.extend(rate.to_le_bytes());
        out.extend((rate * u32::from(channels * bits / 8)).to_le_bytes());
        out.extend((channels * bits / 8).to_le_bytes());
        out.extend(bits.to_le_bytes());
        out.extend(b"data");
        out.extend((data.len() as u32).to_le_bytes());
        out.extend(data);
        out
    }

    #[test]
    fn wav_reads_pcm16_and_float_with_the_rate_as_interval() {
        let pcm: Vec<u8> = [16384i16, -32768, 0, 8192]
            .iter()
            .flat_map(|v| v.to_le_bytes())
            .collect();
        let r = wav(&wav_bytes(1, 16, 100, 2, &pcm)).unwrap();
        assert_eq!(r.channels, [vec![0.5, 0.0], vec![-1.0, 0.25]]);
        assert_eq!(r.dt, Some(0.01));
        let float: Vec<u8> = [0.125f32].iter().flat_map(|v| v.to_le_bytes()).collect();
        assert_eq!(
            wav(&wav_bytes(3, 32, 50, 1, &float)).unwrap().dt,
            Some(0.02)
        );
        assert!(wav(&wav_bytes(1, 8, 100, 1, &[1, 2])).is_err());
        assert!(wav(b"RIFF\0\0\0\0WAVE").is_err());
    }

    #[test]
    fn resampling_a_line_stays_on_the_line() {
        let line: Vec<f64> = (0..11).map(|i| 2.0 * i as f64 * 0.02).collect();
        let r = resample(&line, 0.02, 0.01).unwrap();
        assert_eq!(r.len(), 21);
        for (i, v) in r.iter().enumerate() {
            assert!((v - 2.0 * i as f64 * 0.01).abs() < 1e-12, "{i}: {v}");
        }
        // 2^21 samples at dt 1 would be 2^21 * 100 at dt 0.01: refused, not allocated.
        assert!(resample(&vec![0.0; 1 << 21], 1.0, 0.01).is_err());
    }

    #[test]
    fn recordings_past_the_value_bound_are_refused_before_decoding() {
        // A WAV whose data chunk claims 2^22 16-bit samples (the bytes are there, all zero).
        let data = vec![0u8; 2 << 22];
        let err = wav(&wav_bytes(1, 16, 100, 1, &data)).unwrap_err().0;
        assert!(err.contains("more than the 2097152"), "{err}");
        let header = npy_bytes("<f4", "(4194304,)", &[]);
        assert!(npy(&header).unwrap_err().0.contains("more than"));
    }
}
