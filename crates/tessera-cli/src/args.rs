//! Value parsers for options whose values have a range or a grammar: a value outside it is a
//! usage error (exit status 2, with clap's message and the option's name), found before any
//! file is read.

use std::path::PathBuf;
use tessera::render::shadow::Pcf;

/// A float in [lo, hi] (finite), with the option's unit in the message.
fn float_in(s: &str, lo: f32, hi: f32, unit: &str) -> Result<f32, String> {
    let x: f32 = s
        .trim()
        .parse()
        .map_err(|_| format!("'{s}' is not a number"))?;
    if x.is_finite() && (lo..=hi).contains(&x) {
        Ok(x)
    } else if hi == f32::MAX {
        Err(format!("must be at least {lo}{unit}, got {s}"))
    } else {
        Err(format!("must be between {lo} and {hi}{unit}, got {s}"))
    }
}

/// `--line-width`: more than 0, at most 64 pixels.
pub(crate) fn line_width(s: &str) -> Result<f32, String> {
    let w = float_in(s, 0.0, 64.0, " pixels")?;
    if w > 0.0 {
        Ok(w)
    } else {
        Err(format!(
            "must be more than 0 pixels (use --lines none for no lines), got {s}"
        ))
    }
}

/// `--crease-angle`: degrees in [0, 180].
pub(crate) fn crease_angle(s: &str) -> Result<f32, String> {
    float_in(s, 0.0, 180.0, " degrees")
}

/// `--max-aniso`: at least 1.
pub(crate) fn max_aniso(s: &str) -> Result<f32, String> {
    float_in(s, 1.0, f32::MAX, "")
}

/// A non-negative finite number (`--shadow-bias`, `--env-intensity`).
pub(crate) fn non_negative(s: &str) -> Result<f32, String> {
    float_in(s, 0.0, f32::MAX, "")
}

/// `--exposure`: stops in [−64, 64].
pub(crate) fn exposure(s: &str) -> Result<f32, String> {
    float_in(s, -64.0, 64.0, " stops")
}

/// `--eye`, `--target`, `--up`: three finite numbers separated by commas.
pub(crate) fn vec3(s: &str) -> Result<tessera::math::Vec3, String> {
    let parts: Vec<&str> = s.split(',').collect();
    let [x, y, z] = parts.as_slice() else {
        return Err(format!(
            "expected X,Y,Z (three numbers separated by commas), got '{s}'"
        ));
    };
    let num = |t: &str| -> Result<f32, String> {
        match t.trim().parse::<f32>() {
            Ok(v) if v.is_finite() => Ok(v),
            _ => Err(format!("'{}' in '{s}' is not a finite number", t.trim())),
        }
    };
    Ok(tessera::math::Vec3::new(num(x)?, num(y)?, num(z)?))
}

/// `--background`: three numbers in [0, 1], R,G,B.
pub(crate) fn color(s: &str) -> Result<tessera::math::Vec3, String> {
    let c = vec3(s)?;
    if c.min_element() >= 0.0 && c.max_element() <= 1.0 {
        Ok(c)
    } else {
        Err(format!("each of R,G,B must lie in [0, 1], got '{s}'"))
    }
}

/// `--aov`'s list, one value of the option.
#[derive(Clone, Debug)]
pub(crate) struct AovList(pub(crate) Vec<tessera::raytrace::aov::Aov>);

/// `--aov`: a comma-separated list of output variables, each named once.
pub(crate) fn aovs(s: &str) -> Result<AovList, String> {
    let mut out = Vec::new();
    for word in s.split(',') {
        let a: tessera::raytrace::aov::Aov = word.parse().map_err(|e| format!("{e}"))?;
        if out.contains(&a) {
            return Err(format!("'{}' is named twice", word.trim()));
        }
        out.push(a);
    }
    Ok(AovList(out))
}

/// `--yfov`: degrees strictly between 0 and 180.
pub(crate) fn yfov(s: &str) -> Result<f32, String> {
    let x = float_in(s, 0.0, 180.0, " degrees")?;
    if x > 0.0 && x < 180.0 {
        Ok(x)
    } else {
        Err(format!(
            "must be more than 0 and less than 180 degrees, got {s}"
        ))
    }
}

/// `--azimuth`, `--elevation`: finite degrees (`--elevation` within [−90, 90]).
pub(crate) fn degrees(s: &str) -> Result<f32, String> {
    float_in(s, f32::MIN, f32::MAX, " degrees")
}

pub(crate) fn elevation(s: &str) -> Result<f32, String> {
    float_in(s, -90.0, 90.0, " degrees")
}

/// `--distance`: a positive finite number.
pub(crate) fn positive(s: &str) -> Result<f32, String> {
    let x = float_in(s, 0.0, f32::MAX, "")?;
    if x > 0.0 {
        Ok(x)
    } else {
        Err(format!("must be more than 0, got {s}"))
    }
}

/// `--threads`: at least 1.
pub(crate) fn threads(s: &str) -> Result<usize, String> {
    match s.trim().parse::<usize>() {
        Ok(n) if n >= 1 => Ok(n),
        _ => Err(format!("must be a whole number of at least 1, got {s}")),
    }
}

/// `--pcf`: an odd kernel size K ≤ 33 (K×K taps), `poisson` (16 taps of a Poisson disk) or
/// `none` (one tap).
pub(crate) fn pcf(s: &str) -> Result<Pcf, String> {
    match s.trim().to_ascii_lowercase().as_str() {
        "poisson" => Ok(Pcf::Poisson {
            taps: 16,
            radius: 1.5,
        }),
        "none" => Ok(Pcf::Box(1)),
        k => match k.parse::<u32>() {
            Ok(k) if k % 2 == 1 && k <= 33 => Ok(Pcf::Box(k)),
            _ => Err(format!(
                "must be an odd kernel size from 1 to 33, 'poisson' or 'none', got '{s}'"
            )),
        },
    }
}

/// The feature lines `--lines` asks for (§10.3.1).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub(crate) struct LineSet {
    pub(crate) silhouettes: bool,
    pub(crate) creases: bool,
    pub(crate) boundaries: bool,
    pub(crate) wireframe: bool,
}

/// `--lines`: a comma-separated list of silhouettes, creases, boundaries, wireframe;
/// `drawing` for the first three, `none` for no lines.
pub(crate) fn lines(s: &str) -> Result<LineSet, String> {
    let mut l = LineSet::default();
    for item in s.split(',').map(str::trim).filter(|x| !x.is_empty()) {
        match item.to_ascii_lowercase().as_str() {
            "silhouettes" => l.silhouettes = true,
            "creases" => l.creases = true,
            "boundaries" => l.boundaries = true,
            "wireframe" => l.wireframe = true,
            "drawing" => (l.silhouettes, l.creases, l.boundaries) = (true, true, true),
            "none" => {}
            other => {
                return Err(format!(
                    "unknown entry '{other}' (expected silhouettes, creases, boundaries, wireframe, drawing or none)"
                ))
            }
        }
    }
    Ok(l)
}

/// `--max-memory`: bytes, or a number with a K, M or G suffix (powers of 1024), at least 1M.
pub(crate) fn memory(s: &str) -> Result<u64, String> {
    let t = s.trim();
    let (num, unit) = match t.char_indices().last() {
        Some((i, c)) if c.is_ascii_alphabetic() => (&t[..i], c.to_ascii_uppercase()),
        _ => (t, 'B'),
    };
    let scale: u64 = match unit {
        'B' => 1,
        'K' => 1 << 10,
        'M' => 1 << 20,
        'G' => 1 << 30,
        _ => return Err(format!("'{s}' has an unknown unit (expected K, M or G)")),
    };
    let x: f64 = num
        .trim()
        .parse()
        .map_err(|_| format!("'{s}' is not a size (bytes, or a number with K, M or G)"))?;
    let b = x * scale as f64;
    if b.is_finite() && b >= (1 << 20) as f64 && b < u64::MAX as f64 {
        Ok(b as u64)
    } else {
        Err(format!("must be at least 1M, got {s}"))
    }
}

/// An output image path: `.png`, `.jpg` (or `.jpeg`) or `.exr`.
pub(crate) fn image_output(s: &str) -> Result<PathBuf, String> {
    let p = PathBuf::from(s);
    tessera::output::Format::from_path(&p)
        .map(|_| p)
        .map_err(|_| format!("'{s}' must end in .png, .jpg or .exr"))
}
