//! The ParaView pieces of a run on several ranks against the serial run's frame: the `.pvd`
//! lists `.pvtu` indexes, the last one names one piece per rank, and the pieces together hold
//! every particle once, at the serial frame's places with its velocities (ASCII frames).

use std::path::Path;

/// The numbers of the first `<DataArray ... Name="NAME" ...>` of an ASCII `.vtu` text.
fn array(text: &str, name: &str) -> Vec<f64> {
    let Some(at) = text.find(&format!("Name=\"{name}\"")) else {
        return Vec::new();
    };
    let body = &text[at..];
    let body = &body[body.find('>').map_or(0, |i| i + 1)..body.find("</DataArray>").unwrap_or(0)];
    body.split_whitespace()
        .filter_map(|v| v.parse().ok())
        .collect()
}

/// `(x, y, u_x, u_y)` of every point of the `.vtu` text, sorted by place ([`sort_by_place`]).
fn points(text: &str) -> Vec<[f64; 4]> {
    let (x, u) = (array(text, "position"), array(text, "velocity"));
    let mut out: Vec<[f64; 4]> = (x.chunks_exact(3).zip(u.chunks_exact(3)))
        .map(|(x, u)| [x[0], x[1], u[0], u[1]])
        .collect();
    sort_by_place(&mut out);
    out
}

/// Sorted by place rounded to 1e-8 (two runs' places agree to rounding, not bit for bit: a
/// sort on the raw values would order nearly equal abscissas differently).
fn sort_by_place(points: &mut [[f64; 4]]) {
    let key = |p: &[f64; 4]| ((p[0] * 1e8).round() as i64, (p[1] * 1e8).round() as i64);
    points.sort_by_key(key);
}

/// What is wrong with the pieces of the run in `ranks_dir` (on `ranks` ranks) against the
/// serial run's frames in `serial_dir`, if anything; `bound` on the velocity, relative to its
/// largest value; places to 1e-9.
pub fn check(
    name: &str,
    ranks_dir: &Path,
    serial_dir: &Path,
    ranks: usize,
    bound: f64,
) -> Option<String> {
    let read = |p: &Path| std::fs::read_to_string(p).unwrap_or_default();
    let pvd = read(&ranks_dir.join(format!("{name}.pvd")));
    let last = pvd
        .lines()
        .filter_map(|l| l.split("file=\"").nth(1))
        .next_back()?;
    let index = last.trim_end_matches("\"/>");
    if !index.ends_with(".pvtu") {
        return Some(format!("the .pvd lists {index}, not a .pvtu"));
    }
    let text = read(&ranks_dir.join(index));
    let pieces: Vec<&str> = text
        .split("<Piece Source=\"")
        .skip(1)
        .filter_map(|p| p.split('"').next())
        .collect();
    if pieces.len() != ranks {
        return Some(format!(
            "{index} names {} pieces for {ranks} ranks",
            pieces.len()
        ));
    }
    let mut all: Vec<[f64; 4]> = pieces
        .iter()
        .flat_map(|p| points(&read(&ranks_dir.join(p))))
        .collect();
    sort_by_place(&mut all);
    let serial = points(&read(&serial_dir.join(index.replace(".pvtu", ".vtu"))));
    if all.len() != serial.len() || serial.is_empty() {
        return Some(format!(
            "{} points in the pieces, {} in the serial frame",
            all.len(),
            serial.len()
        ));
    }
    let scale = serial.iter().map(|p| p[2].hypot(p[3])).fold(0.0, f64::max);
    let (mut place, mut speed) = (0.0f64, 0.0f64);
    for (a, b) in all.iter().zip(&serial) {
        place = place.max((a[0] - b[0]).abs().max((a[1] - b[1]).abs()));
        speed = speed.max((a[2] - b[2]).abs().max((a[3] - b[3]).abs()) / scale);
    }
    (place > 1e-9 || speed > bound).then(|| {
        format!("{index}: places differ by {place:.1e}, velocities by {speed:.1e} relative")
    })
}
