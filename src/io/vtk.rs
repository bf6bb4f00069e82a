//! A small ParaView writer: ASCII `.vtu` point clouds and the `.pvd` series that lists them.

use crate::error::Result;
use crate::io::output::write_atomic;
use crate::sph::particles::Particles;
use std::fmt::Write;
use std::path::{Path, PathBuf};

/// The `.vtu` text of the particles: points with velocity, pressure and phi.
pub fn vtu(particles: &Particles) -> String {
    let n = particles.len();
    let mut s = String::with_capacity(200 * n + 1000);
    s.push_str("<?xml version=\"1.0\"?>\n<VTKFile type=\"UnstructuredGrid\" version=\"0.1\" byte_order=\"LittleEndian\">\n<UnstructuredGrid>\n");
    let _ = writeln!(s, "<Piece NumberOfPoints=\"{n}\" NumberOfCells=\"{n}\">");
    s.push_str("<PointData Vectors=\"velocity\" Scalars=\"pressure\">\n");
    data_array(
        &mut s,
        "velocity",
        3,
        particles.vel.iter().flat_map(|v| [v[0], v[1], 0.0]),
    );
    data_array(&mut s, "pressure", 1, particles.pressure.iter().copied());
    data_array(&mut s, "phi", 1, particles.phi.iter().copied());
    s.push_str("</PointData>\n<Points>\n");
    data_array(
        &mut s,
        "position",
        3,
        particles.pos.iter().flat_map(|p| [p[0], p[1], 0.0]),
    );
    s.push_str(
        "</Points>\n<Cells>\n<DataArray type=\"Int64\" Name=\"connectivity\" format=\"ascii\">\n",
    );
    ints(&mut s, 0..n);
    s.push_str("</DataArray>\n<DataArray type=\"Int64\" Name=\"offsets\" format=\"ascii\">\n");
    ints(&mut s, 1..n + 1);
    s.push_str("</DataArray>\n<DataArray type=\"UInt8\" Name=\"types\" format=\"ascii\">\n");
    ints(&mut s, std::iter::repeat_n(1, n));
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

fn ints(s: &mut String, values: impl Iterator<Item = usize>) {
    for v in values {
        let _ = writeln!(s, "{v}");
    }
}

/// A ParaView time series in a folder: `NAME_XXXXXX.vtu` files listed by `NAME.pvd`.
#[derive(Debug, Clone)]
pub struct Series {
    dir: PathBuf,
    name: String,
    frames: Vec<(f64, String)>,
}

impl Series {
    /// An empty series `dir/name.pvd`.
    pub fn new(dir: &Path, name: &str) -> Self {
        Self {
            dir: dir.to_path_buf(),
            name: name.to_string(),
            frames: Vec::new(),
        }
    }

    /// Writes a frame at time `t`, then rewrites the `.pvd` so that it lists only complete frames.
    pub fn write(&mut self, step: usize, t: f64, particles: &Particles) -> Result<()> {
        let file = format!("{}_{step:06}.vtu", self.name);
        write_atomic(&self.dir.join(&file), vtu(particles).as_bytes())?;
        self.frames.push((t, file));
        write_atomic(
            &self.dir.join(format!("{}.pvd", self.name)),
            self.pvd().as_bytes(),
        )
    }

    fn pvd(&self) -> String {
        let mut s = String::from("<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\">\n<Collection>\n");
        for (t, f) in &self.frames {
            let _ = writeln!(
                s,
                "<DataSet timestep=\"{t:.10e}\" part=\"0\" file=\"{f}\"/>"
            );
        }
        s.push_str("</Collection>\n</VTKFile>\n");
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn vtu_lists_every_point_and_field() {
        let mut p = Particles::lattice(2, 1, 0.5, [0.0, 0.0]);
        p.vel[1] = [1.5, -2.0];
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

    #[test]
    fn series_lists_frames_in_order() {
        let dir = std::env::temp_dir().join(format!("isph-vtk-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let mut s = Series::new(&dir, "run");
        let p = Particles::lattice(2, 2, 0.5, [0.0, 0.0]);
        s.write(0, 0.0, &p).unwrap();
        s.write(5, 0.5, &p).unwrap();
        let pvd = std::fs::read_to_string(dir.join("run.pvd")).unwrap();
        assert!(pvd.find("run_000000.vtu").unwrap() < pvd.find("run_000005.vtu").unwrap());
        assert!(dir.join("run_000005.vtu").exists());
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
