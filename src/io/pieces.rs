//! ParaView's parallel format for a run on several ranks: each rank writes its own particles
//! of a frame as a piece `NAME_XXXXXX_R.vtu`, and rank 0 an index `NAME_XXXXXX.pvtu` naming
//! the pieces and declaring their arrays, which the `.pvd` series lists in place of a `.vtu`
//! ([`crate::io::vtk::Series::with_pieces`]).

use crate::error::Result;
use crate::io::output::write_atomic;
use crate::io::vtk::{vtu_as, VtkFormat};
use crate::sph::particles::Particles;
use std::fmt::Write;
use std::path::Path;

/// The file of rank `rank`'s piece of frame `step` of the series `name`.
pub fn piece_file(name: &str, step: usize, rank: usize) -> String {
    format!("{name}_{step:06}_{rank}.vtu")
}

/// Writes rank `rank`'s piece of frame `step`: its own particles, in output units.
pub fn write_piece(
    dir: &Path,
    (name, format): (&str, VtkFormat),
    (step, rank): (usize, usize),
    particles: &Particles,
) -> Result<()> {
    let text = vtu_as(particles, format);
    write_atomic(&dir.join(piece_file(name, step, rank)), text.as_bytes())
}

/// The `.pvtu` index of frame `step` over `pieces` pieces whose arrays are those
/// [`vtu_as`] writes for particles like `like` (the free surface's flags and transported
/// volumes when it has them).
pub fn pvtu(name: &str, step: usize, pieces: usize, like: &Particles) -> String {
    let mut s = String::from(
        "<?xml version=\"1.0\"?>\n<VTKFile type=\"PUnstructuredGrid\" version=\"0.1\" \
         byte_order=\"LittleEndian\">\n<PUnstructuredGrid GhostLevel=\"0\">\n\
         <PPointData Vectors=\"velocity\" Scalars=\"pressure\">\n",
    );
    let array = |s: &mut String, ty: &str, name: &str, comps: usize| {
        let _ = writeln!(
            s,
            "<PDataArray type=\"{ty}\" Name=\"{name}\" NumberOfComponents=\"{comps}\"/>"
        );
    };
    array(&mut s, "Float64", "velocity", 3);
    array(&mut s, "Float64", "pressure", 1);
    array(&mut s, "Float64", "phi", 1);
    if !like.surface.is_empty() {
        array(&mut s, "Float64", "free_surface", 1);
    }
    if !like.volumes.is_empty() {
        array(&mut s, "Float64", "volume", 1);
    }
    s.push_str("</PPointData>\n<PPoints>\n");
    array(&mut s, "Float64", "position", 3);
    s.push_str("</PPoints>\n<PCells>\n");
    array(&mut s, "Int64", "connectivity", 1);
    array(&mut s, "Int64", "offsets", 1);
    array(&mut s, "UInt8", "types", 1);
    s.push_str("</PCells>\n");
    for rank in 0..pieces {
        let _ = writeln!(s, "<Piece Source=\"{}\"/>", piece_file(name, step, rank));
    }
    s.push_str("</PUnstructuredGrid>\n</VTKFile>\n");
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::vec2::Vec2;

    /// The index names every piece and declares the arrays each piece holds, in its order.
    #[test]
    fn the_index_names_the_pieces_and_their_arrays() {
        let p = Particles::lattice(2, 1, 0.5, Vec2::new(0.0, 0.0));
        let index = pvtu("run", 40, 3, &p);
        for rank in 0..3 {
            assert!(index.contains(&format!("<Piece Source=\"run_000040_{rank}.vtu\"/>")));
        }
        let piece = vtu_as(&p, VtkFormat::Ascii);
        let names = |text: &str, tag: &str| -> Vec<String> {
            text.match_indices(tag)
                .map(|(at, _)| {
                    let rest = &text[at..];
                    let name = &rest[rest.find("Name=\"").unwrap() + 6..];
                    name[..name.find('"').unwrap()].to_string()
                })
                .collect()
        };
        assert_eq!(names(&index, "<PDataArray"), names(&piece, "<DataArray"));
        assert!(!index.contains("free_surface"));
    }
}
