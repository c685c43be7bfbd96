//! Static zones (docs/model.md Sec. 12.4): where the stress ratio a geometry
//! imposes falls to or below the static friction `μ_s`, no steady flow
//! exists and the grains are at rest relative to each other (the plug of a
//! chute, the outer zone of an annular cell beyond its yield radius).
//!
//! There the shear rate vanishes, and with it the production and the
//! diffusion `α D'`: the equations leave the steady orientation
//! undetermined. A static zone is found face by face from the friction each
//! face demands; its edges, the yield positions, are interpolated linearly
//! in the demanded friction between the last flowing and the first static
//! face, so they are exact where the demanded friction is linear in
//! position (the isotropic chute) and second-order accurate otherwise.

use orientation::Grid;

/// The faces where a steady state has no flow, and where the static
/// intervals begin and end.
#[derive(Clone, Debug, PartialEq)]
pub struct StaticZone {
    /// Per face: whether it is static.
    static_faces: Vec<bool>,
    /// The static intervals `[start, end]` (m), in increasing position.
    intervals: Vec<(f64, f64)>,
}

impl StaticZone {
    /// No static face among `faces` faces.
    pub fn none(faces: usize) -> Self {
        Self {
            static_faces: vec![false; faces],
            intervals: Vec::new(),
        }
    }

    /// The static zone of `grid` from the excess friction of every face,
    /// `μ − μ_s` (the friction the loads demand minus the static friction):
    /// a face is static where it is `≤ 0`. An interval that reaches the end
    /// of the grid ends at its end node.
    pub fn from_excess_friction(grid: &Grid, excess: &[f64]) -> Self {
        let y = grid.faces();
        let n = excess.len();
        debug_assert_eq!(n, y.len());
        let static_faces: Vec<bool> = excess.iter().map(|&e| e <= 0.0).collect();
        // Where the excess friction vanishes between flowing face f and static face g.
        let crossing = |f: usize, g: usize| {
            let (ef, eg) = (excess[f], excess[g]);
            y[f] + (y[g] - y[f]) * ef / (ef - eg)
        };
        let mut intervals = Vec::new();
        let mut f = 0;
        while f < n {
            if !static_faces[f] {
                f += 1;
                continue;
            }
            let first = f;
            while f < n && static_faces[f] {
                f += 1;
            }
            let last = f - 1;
            let start = if first == 0 {
                0.0
            } else {
                crossing(first - 1, first)
            };
            let end = if last + 1 == n {
                grid.height()
            } else {
                crossing(last + 1, last)
            };
            intervals.push((start, end));
        }
        Self {
            static_faces,
            intervals,
        }
    }

    /// Whether no face is static.
    pub fn is_empty(&self) -> bool {
        self.intervals.is_empty()
    }

    /// Whether every face is static: nothing flows.
    pub fn is_everywhere(&self) -> bool {
        self.static_faces.iter().all(|&s| s)
    }

    /// Per face, whether it is static.
    pub fn static_faces(&self) -> &[bool] {
        &self.static_faces
    }

    /// Whether node `i` is inside the static zone: every face next to it is
    /// static (a node with one flowing face is an edge of the flowing zone).
    pub fn is_static_node(&self, i: usize) -> bool {
        let n = self.static_faces.len();
        let left = i == 0 || self.static_faces[i - 1];
        let right = i == n || self.static_faces[i];
        left && right && n > 0
    }

    /// The nodes inside the static zone ([`StaticZone::is_static_node`]).
    pub fn static_nodes(&self) -> Vec<usize> {
        (0..=self.static_faces.len())
            .filter(|&i| self.is_static_node(i))
            .collect()
    }

    /// The static intervals `[start, end]` (m), their ends the yield
    /// positions (or the end of the grid).
    pub fn intervals(&self) -> &[(f64, f64)] {
        &self.intervals
    }

    /// The yield positions (m): the ends of the static intervals inside the
    /// grid, in increasing position.
    pub fn yield_positions(&self, height: f64) -> Vec<f64> {
        self.intervals
            .iter()
            .flat_map(|&(a, b)| [a, b])
            .filter(|&y| y > 0.0 && y < height)
            .collect()
    }

    /// The total width of the static intervals (m).
    pub fn width(&self) -> f64 {
        self.intervals.iter().map(|(a, b)| b - a).sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_linear_excess_gives_its_exact_roots() {
        // Excess friction 0.2 − |y − 0.5| on a uniform grid of height 1: the
        // static interval is |y − 0.5| ≤ 0.2 exactly (linear on each side).
        let grid = Grid::clustered(1.0, 10, 0.0).unwrap();
        let excess: Vec<f64> = grid.faces().iter().map(|y| (y - 0.5).abs() - 0.2).collect();
        let zone = StaticZone::from_excess_friction(&grid, &excess);
        assert_eq!(zone.intervals().len(), 1);
        let (a, b) = zone.intervals()[0];
        assert!(
            (a - 0.3).abs() < 1e-15 && (b - 0.7).abs() < 1e-15,
            "{a} {b}"
        );
        assert!((zone.width() - 0.4).abs() < 1e-15);
        // Faces at 0.35..0.65 are static; nodes 4, 5, 6 have only static faces.
        assert_eq!(zone.static_nodes(), vec![4, 5, 6]);
        assert!(!zone.is_everywhere());
    }

    #[test]
    fn no_static_face_no_interval() {
        let grid = Grid::clustered(1.0, 4, 0.0).unwrap();
        let zone = StaticZone::from_excess_friction(&grid, &[0.1; 4]);
        assert!(zone.is_empty());
        assert!(zone.static_nodes().is_empty());
        assert_eq!(zone, StaticZone::none(4));
    }
}
