//! The free surface as polylines (`surface.csv`): the surface particles of a frame chained from
//! one end, each to its nearest unvisited surface neighbour within reach; a gap starts a new
//! polyline (a detached drop, the other side of a splash).

use crate::geometry::vec2::Vec2;
use crate::sph::particles::Particles;

/// The CSV header of `surface.csv`.
pub const SURFACE_HEADER: &str = "step,t,polyline,order,x,y\n";

/// The surface particles of `pos` (flags `on`) as polylines of particle indices. Each starts
/// at the leftmost particle left (lowest first on ties) and follows nearest neighbours closer
/// than `reach`.
pub fn polylines(pos: &[Vec2], on: &[bool], reach: f64) -> Vec<Vec<usize>> {
    let mut left: Vec<usize> = (0..pos.len()).filter(|&i| on[i]).collect();
    left.sort_by(|&a, &b| {
        pos[a]
            .x
            .total_cmp(&pos[b].x)
            .then(pos[a].y.total_cmp(&pos[b].y))
    });
    let mut lines = Vec::new();
    while !left.is_empty() {
        let mut line = vec![left.remove(0)];
        loop {
            let here = pos[*line.last().expect("started")];
            let nearest = left
                .iter()
                .enumerate()
                .map(|(k, &j)| (k, (pos[j].x - here.x).hypot(pos[j].y - here.y)))
                .min_by(|a, b| a.1.total_cmp(&b.1));
            match nearest {
                Some((k, d)) if d < reach => line.push(left.remove(k)),
                _ => break,
            }
        }
        lines.push(line);
    }
    lines
}

/// The rows of one frame (`particles` in output units and identity order).
pub fn surface_rows(step: usize, t: f64, particles: &Particles, reach: f64) -> String {
    let mut s = String::new();
    for (l, line) in polylines(&particles.pos, &particles.surface, reach)
        .iter()
        .enumerate()
    {
        for (k, &i) in line.iter().enumerate() {
            let x = particles.pos[i];
            s.push_str(&format!("{step},{t:.9e},{l},{k},{:.9e},{:.9e}\n", x.x, x.y));
        }
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A shuffled arc and a separate drop: two polylines, the arc in order along it.
    #[test]
    fn an_arc_and_a_drop_are_two_ordered_polylines() {
        let arc: Vec<Vec2> = (0..20)
            .map(|k| {
                let a = std::f64::consts::PI * (1.0 - k as f64 / 19.0);
                Vec2::new(a.cos(), a.sin())
            })
            .collect();
        let mut pos = Vec::new();
        for k in [
            7, 3, 19, 0, 11, 5, 14, 1, 9, 16, 2, 18, 4, 13, 6, 8, 17, 10, 12, 15,
        ] {
            pos.push(arc[k]);
        }
        pos.push(Vec2::new(0.0, 3.0));
        pos.push(Vec2::new(0.0, 0.0)); // an interior particle, not on the surface
        let mut on = vec![true; pos.len()];
        on[21] = false;
        let lines = polylines(&pos, &on, 0.3);
        assert_eq!(lines.len(), 2);
        let xs: Vec<f64> = lines[0].iter().map(|&i| pos[i].x).collect();
        assert_eq!(xs.len(), 20);
        assert!(xs.windows(2).all(|w| w[1] > w[0]), "{xs:?}");
        assert_eq!(lines[1], vec![20]);
    }
}
