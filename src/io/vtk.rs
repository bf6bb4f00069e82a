//! A small ParaView writer: `.vtu` point clouds (inline base64 binary by default, ASCII as an
//! option) and the `.pvd` series that lists them.

pub use crate::case::settings::VtkFormat;
use crate::error::Result;
use crate::io::output::write_atomic;
use crate::sph::particles::Particles;
use std::fmt::Write;
use std::path::{Path, PathBuf};

/// The `.vtu` text of the particles: points with velocity, pressure and phi (and the free
/// surface's flags, ALE's transported volumes when there are).
pub fn vtu(particles: &Particles) -> String {
    vtu_as(particles, VtkFormat::Ascii)
}

/// The `.vtu` text of the particles in `format`.
pub fn vtu_as(particles: &Particles, format: VtkFormat) -> String {
    let n = particles.len();
    let mut s = String::with_capacity(200 * n + 1000);
    s.push_str("<?xml version=\"1.0\"?>\n<VTKFile type=\"UnstructuredGrid\" version=\"0.1\" byte_order=\"LittleEndian\">\n<UnstructuredGrid>\n");
    let _ = writeln!(s, "<Piece NumberOfPoints=\"{n}\" NumberOfCells=\"{n}\">");
    s.push_str("<PointData Vectors=\"velocity\" Scalars=\"pressure\">\n");
    let arr = |s: &mut String, name: &str, comps, values: Vec<f64>| match format {
        VtkFormat::Ascii => data_array(s, name, comps, values.into_iter()),
        VtkFormat::Binary => binary_array(s, name, comps, &values),
    };
    let vel = particles.vel.iter().flat_map(|v| [v.x, v.y, 0.0]).collect();
    arr(&mut s, "velocity", 3, vel);
    arr(&mut s, "pressure", 1, particles.pressure.clone());
    arr(&mut s, "phi", 1, particles.phi.clone());
    if !particles.surface.is_empty() {
        let flags = particles.surface.iter().map(|&f| f64::from(u8::from(f)));
        arr(&mut s, "free_surface", 1, flags.collect());
    }
    if !particles.volumes.is_empty() {
        arr(&mut s, "volume", 1, particles.volumes.clone());
    }
    s.push_str("</PointData>\n<Points>\n");
    let pos = particles.pos.iter().flat_map(|p| [p.x, p.y, 0.0]).collect();
    arr(&mut s, "position", 3, pos);
    s.push_str("</Points>\n<Cells>\n");
    match format {
        VtkFormat::Ascii => {
            s.push_str("<DataArray type=\"Int64\" Name=\"connectivity\" format=\"ascii\">\n");
            ints(&mut s, 0..n);
            s.push_str(
                "</DataArray>\n<DataArray type=\"Int64\" Name=\"offsets\" format=\"ascii\">\n",
            );
            ints(&mut s, 1..n + 1);
            s.push_str(
                "</DataArray>\n<DataArray type=\"UInt8\" Name=\"types\" format=\"ascii\">\n",
            );
            ints(&mut s, std::iter::repeat_n(1, n));
        }
        VtkFormat::Binary => {
            let int64 = |r: std::ops::Range<usize>| -> Vec<u8> {
                r.flat_map(|v| (v as i64).to_le_bytes()).collect()
            };
            binary_bytes(&mut s, "Int64", "connectivity", &int64(0..n));
            binary_bytes(&mut s, "Int64", "offsets", &int64(1..n + 1));
            s.push_str("<DataArray type=\"UInt8\" Name=\"types\" format=\"binary\">\n");
            base64_block(&vec![1u8; n], &mut s);
            s.push('\n');
        }
    }
    s.push_str("</DataArray>\n</Cells>\n</Piece>\n</UnstructuredGrid>\n</VTKFile>\n");
    s
}

fn data_array(s: &mut String, name: &str, comps: usize, values: impl Iterator<Item = f64>) {
    let _ = writeln!(s, "<DataArray type=\"Float64\" Name=\"{name}\" NumberOfComponents=\"{comps}\" format=\"ascii\">");
    for (k, v) in values.enumerate() {
        let sep = if (k + 1) % comps == 0 { '\n' } else { ' ' };
        let _ = write!(s, "{v:.10e}{sep}");
    }
    s.push_str("</DataArray>\n");
}

fn binary_array(s: &mut String, name: &str, comps: usize, values: &[f64]) {
    let _ = writeln!(s, "<DataArray type=\"Float64\" Name=\"{name}\" NumberOfComponents=\"{comps}\" format=\"binary\">");
    let bytes: Vec<u8> = values.iter().flat_map(|v| v.to_le_bytes()).collect();
    base64_block(&bytes, s);
    s.push_str("\n</DataArray>\n");
}

/// A whole binary `DataArray` of raw little-endian `bytes` of VTK type `ty`.
fn binary_bytes(s: &mut String, ty: &str, name: &str, bytes: &[u8]) {
    let _ = writeln!(
        s,
        "<DataArray type=\"{ty}\" Name=\"{name}\" format=\"binary\">"
    );
    base64_block(bytes, s);
    s.push_str("\n</DataArray>\n");
}

/// The UInt32 byte count of `bytes` followed by `bytes`, base64-encoded together.
fn base64_block(bytes: &[u8], s: &mut String) {
    let mut all = Vec::with_capacity(4 + bytes.len());
    all.extend_from_slice(&(bytes.len() as u32).to_le_bytes());
    all.extend_from_slice(bytes);
    base64(&all, s);
}

/// Standard base64 (RFC 4648, with padding) of `bytes`, appended to `out`.
fn base64(bytes: &[u8], out: &mut String) {
    const TABLE: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    for chunk in bytes.chunks(3) {
        let b = [
            chunk[0],
            *chunk.get(1).unwrap_or(&0),
            *chunk.get(2).unwrap_or(&0),
        ];
        let n = (b[0] as u32) << 16 | (b[1] as u32) << 8 | b[2] as u32;
        for k in 0..4 {
            if k <= chunk.len() {
                out.push(TABLE[(n >> (18 - 6 * k) & 63) as usize] as char);
            } else {
                out.push('=');
            }
        }
    }
}

fn ints(s: &mut String, values: impl Iterator<Item = usize>) {
    for v in values {
        let _ = writeln!(s, "{v}");
    }
}

/// A ParaView time series in a folder: `NAME_XXXXXX.vtu` files listed by `NAME.pvd`, or on
/// several ranks `NAME_XXXXXX.pvtu` indexes of one piece per rank (`io::pieces`).
#[derive(Debug, Clone)]
pub struct Series {
    dir: PathBuf,
    name: String,
    format: VtkFormat,
    /// The `<DataSet .../>` line of each frame.
    frames: Vec<String>,
    /// Pieces per frame (1: one `.vtu`).
    pieces: usize,
    /// A frame's step and `.pvd` line, held back until its pieces are written
    /// ([`Series::commit`]).
    pending: Option<(usize, String)>,
}

impl Series {
    /// An empty series `dir/name.pvd` of frames in `format`.
    pub fn new(dir: &Path, name: &str, format: VtkFormat) -> Self {
        Self {
            dir: dir.to_path_buf(),
            name: name.to_string(),
            format,
            frames: Vec::new(),
            pieces: 1,
            pending: None,
        }
    }

    /// This series with frames of `pieces` pieces (a run on that many ranks): a frame writes
    /// its `.pvtu` index, and the `.pvd` lists it once [`Series::commit`] says its pieces are
    /// written, so that the `.pvd` lists only complete frames.
    pub fn with_pieces(mut self, pieces: usize) -> Self {
        self.pieces = pieces.max(1);
        self
    }

    /// The step of the frame whose pieces are due, if any.
    pub fn pending(&self) -> Option<usize> {
        self.pending.as_ref().map(|p| p.0)
    }

    /// The pending frame's pieces are written: the `.pvd` lists it.
    pub fn commit(&mut self) -> Result<()> {
        let Some((_, line)) = self.pending.take() else {
            return Ok(());
        };
        self.frames.push(line);
        self.write_pvd()
    }

    /// The series `dir/name.pvd` of an earlier run with its frames up to and including `step`,
    /// so a run restarted in its own folder from the checkpoint of `step` lists every frame.
    pub fn resume(dir: &Path, name: &str, format: VtkFormat, step: usize) -> Self {
        let mut series = Self::new(dir, name, format);
        let text = std::fs::read_to_string(dir.join(format!("{name}.pvd"))).unwrap_or_default();
        let prefix = format!("file=\"{name}_");
        series.frames = text
            .lines()
            .filter(|l| l.starts_with("<DataSet "))
            .filter(|l| {
                let at = l.find(&prefix).map(|i| i + prefix.len());
                let frame = at.and_then(|i| l.get(i..i + 6)?.parse::<usize>().ok());
                frame.is_some_and(|f| f <= step)
            })
            .map(str::to_string)
            .collect();
        series
    }

    /// Writes a frame at time `t`, then rewrites the `.pvd` so that it lists only complete
    /// frames. With pieces, the frame's `.pvtu` index (`particles` give its arrays), held back
    /// from the `.pvd` until [`Series::commit`].
    pub fn write(&mut self, step: usize, t: f64, particles: &Particles) -> Result<()> {
        if self.pieces > 1 {
            let file = format!("{}_{step:06}.pvtu", self.name);
            let text = crate::io::pieces::pvtu(&self.name, step, self.pieces, particles);
            write_atomic(&self.dir.join(&file), text.as_bytes())?;
            self.pending = Some((step, dataset(t, &file)));
            return Ok(());
        }
        let file = format!("{}_{step:06}.vtu", self.name);
        let text = vtu_as(particles, self.format);
        write_atomic(&self.dir.join(&file), text.as_bytes())?;
        self.frames.push(dataset(t, &file));
        self.write_pvd()
    }

    fn write_pvd(&self) -> Result<()> {
        write_atomic(
            &self.dir.join(format!("{}.pvd", self.name)),
            self.pvd().as_bytes(),
        )
    }

    fn pvd(&self) -> String {
        let mut s = String::from("<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\">\n<Collection>\n");
        for line in &self.frames {
            s.push_str(line);
            s.push('\n');
        }
        s.push_str("</Collection>\n</VTKFile>\n");
        s
    }
}

/// The `.pvd` line of the frame `file` at time `t`.
fn dataset(t: f64, file: &str) -> String {
    format!("<DataSet timestep=\"{t:.10e}\" part=\"0\" file=\"{file}\"/>")
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::vec2::Vec2;

    #[test]
    fn vtu_lists_every_point_and_field() {
        let mut p = Particles::lattice(2, 1, 0.5, Vec2::new(0.0, 0.0));
        p.vel[1] = Vec2::new(1.5, -2.0);
        let s = vtu(&p);
        assert!(s.contains("NumberOfPoints=\"2\""));
        assert!(s.contains("1.5000000000e0 -2.0000000000e0 0.0000000000e0"));
        assert!(s.contains("Name=\"phi\""));
        // opening and closing tags balance
        assert_eq!(
            s.matches("<DataArray").count(),
            s.matches("</DataArray>").count()
        );
        assert_eq!(s.matches("<DataArray").count(), 7);
    }

    /// RFC 4648 test vectors, and a binary array that decodes to its byte count and values.
    #[test]
    fn base64_and_binary_arrays() {
        for (raw, enc) in [
            ("", ""),
            ("f", "Zg=="),
            ("fo", "Zm8="),
            ("foo", "Zm9v"),
            ("foobar", "Zm9vYmFy"),
        ] {
            let mut s = String::new();
            base64(raw.as_bytes(), &mut s);
            assert_eq!(s, enc);
        }
        let mut s = String::new();
        binary_array(&mut s, "x", 1, &[1.0]);
        // UInt32 8 then the bytes of 1.0: 08 00 00 00 00 00 00 00 00 00 f0 3f
        assert!(s.contains("CAAAAAAAAAAAAPA/"), "{s}");
    }

    #[test]
    fn series_lists_frames_in_order() {
        let dir = std::env::temp_dir().join(format!("isph-vtk-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let mut s = Series::new(&dir, "run", VtkFormat::Binary);
        let p = Particles::lattice(2, 2, 0.5, Vec2::new(0.0, 0.0));
        s.write(0, 0.0, &p).unwrap();
        s.write(5, 0.5, &p).unwrap();
        s.write(10, 1.0, &p).unwrap();
        let pvd = std::fs::read_to_string(dir.join("run.pvd")).unwrap();
        assert!(pvd.find("run_000000.vtu").unwrap() < pvd.find("run_000005.vtu").unwrap());
        assert!(dir.join("run_000005.vtu").exists());
        // a restart from step 5 lists the frames up to it, then its own
        let mut r = Series::resume(&dir, "run", VtkFormat::Binary, 5);
        r.write(10, 1.0, &p).unwrap();
        assert_eq!(std::fs::read_to_string(dir.join("run.pvd")).unwrap(), pvd);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    /// With pieces a frame writes its index and waits: the `.pvd` lists it only once its
    /// pieces are committed.
    #[test]
    fn a_frame_of_pieces_is_listed_once_committed() {
        let dir = std::env::temp_dir().join(format!("isph-pvtu-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let mut s = Series::new(&dir, "run", VtkFormat::Ascii).with_pieces(2);
        let p = Particles::lattice(2, 2, 0.5, Vec2::new(0.0, 0.0));
        s.write(7, 0.5, &p).unwrap();
        assert!(dir.join("run_000007.pvtu").exists());
        assert!(!dir.join("run.pvd").exists());
        assert_eq!(s.pending(), Some(7));
        s.commit().unwrap();
        assert_eq!(s.pending(), None);
        let pvd = std::fs::read_to_string(dir.join("run.pvd")).unwrap();
        assert!(pvd.contains("file=\"run_000007.pvtu\""), "{pvd}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
