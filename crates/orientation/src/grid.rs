//! A non-uniform vertex-centred 1D grid across the layer.
//!
//! Nodes `y_0 = 0 (bed) < y_1 < … < y_N = h (free surface)`; faces halfway
//! between nodes; node `i` owns the control volume between its neighbouring
//! faces (half cells at the two ends). Orientation lives at nodes, velocity
//! gradients and fluxes at faces. An annular cell's grid carries its radii
//! too ([`Cylinder`]).

use crate::cylinder::Cylinder;

/// A non-uniform 1D grid on `[0, h]`.
#[derive(Clone, Debug, PartialEq)]
pub struct Grid {
    nodes: Vec<f64>,
    faces: Vec<f64>,
    widths: Vec<f64>,
    volumes: Vec<f64>,
    inverse_widths: Vec<f64>,
    inverse_volumes: Vec<f64>,
    weights: Vec<(f64, f64)>,
    cylinder: Option<Cylinder>,
}

/// Why a grid could not be built.
#[derive(Clone, Debug, PartialEq)]
pub enum GridError {
    /// Fewer than two cells.
    TooFewCells(usize),
    /// Height not finite and positive (m).
    BadHeight(f64),
    /// Clustering outside `[0, 1]`.
    BadClustering(f64),
    /// Node heights not strictly increasing from 0.
    NotIncreasing,
    /// An outer radius (m) not finite or not larger than the gap.
    BadOuterRadius(f64),
}

impl std::fmt::Display for GridError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            GridError::TooFewCells(n) => write!(f, "grid needs at least 2 cells, got {n}"),
            GridError::BadHeight(h) => write!(f, "grid height must be finite and > 0 m, got {h}"),
            GridError::BadClustering(c) => write!(f, "grid clustering must be in [0, 1], got {c}"),
            GridError::NotIncreasing => write!(f, "grid nodes must increase strictly from 0"),
            GridError::BadOuterRadius(r) => {
                write!(
                    f,
                    "the outer radius must be finite and larger than the gap, got {r} m"
                )
            }
        }
    }
}

impl std::error::Error for GridError {}

impl Grid {
    /// `cells` cells on `[0, height]`, clustered toward both ends by the smooth
    /// map `y/h = ξ − c sin(2πξ)/(2π)` of a uniform `ξ`: `c = 0` is uniform,
    /// `c → 1` makes the end cells `(1 − c)` times the uniform width (and
    /// `O(Δξ³)` at `c = 1`). A smooth map keeps the scheme second order.
    pub fn clustered(height: f64, cells: usize, clustering: f64) -> Result<Self, GridError> {
        if !(height.is_finite() && height > 0.0) {
            return Err(GridError::BadHeight(height));
        }
        if !(0.0..=1.0).contains(&clustering) {
            return Err(GridError::BadClustering(clustering));
        }
        if cells < 2 {
            return Err(GridError::TooFewCells(cells));
        }
        let tau = 2.0 * std::f64::consts::PI;
        let nodes = (0..=cells)
            .map(|i| {
                let xi = i as f64 / cells as f64;
                height * (xi - clustering * (tau * xi).sin() / tau)
            })
            .collect::<Vec<_>>();
        let mut nodes = nodes;
        nodes[cells] = height;
        Self::from_nodes(nodes)
    }

    /// A grid from explicit node heights (m), which must start at 0 and increase.
    pub fn from_nodes(nodes: Vec<f64>) -> Result<Self, GridError> {
        if nodes.len() < 3 {
            return Err(GridError::TooFewCells(nodes.len().saturating_sub(1)));
        }
        if nodes[0] != 0.0 || nodes.windows(2).any(|w| w[1] <= w[0] || w[1].is_nan()) {
            return Err(GridError::NotIncreasing);
        }
        let n = nodes.len() - 1;
        let faces = nodes.windows(2).map(|w| 0.5 * (w[0] + w[1])).collect();
        let widths: Vec<f64> = nodes.windows(2).map(|w| w[1] - w[0]).collect();
        let halves = |i: usize| {
            let left = if i > 0 { widths[i - 1] } else { 0.0 };
            let right = if i < n { widths[i] } else { 0.0 };
            (left, right)
        };
        let volumes: Vec<f64> = (0..=n)
            .map(|i| {
                let (left, right) = halves(i);
                0.5 * (left + right)
            })
            .collect();
        // Precomputed: the grid code asks for them at every node of every evaluation.
        let weights = (0..=n)
            .map(|i| {
                let (left, right) = halves(i);
                (left / (left + right), right / (left + right))
            })
            .collect();
        // Divisions cost several multiplications; the grid code takes these
        // at every face and node of every evaluation.
        let inverse_widths = widths.iter().map(|w| 1.0 / w).collect();
        let inverse_volumes = volumes.iter().map(|v: &f64| 1.0 / v).collect();
        Ok(Self {
            nodes,
            faces,
            widths,
            volumes,
            inverse_widths,
            inverse_volumes,
            weights,
            cylinder: None,
        })
    }

    /// The same nodes read as the gap of an annular cell whose outer wall
    /// (`y = 0`) has the radius `outer_radius` (m): `r = R_o − y`
    /// (docs/model.md Sec. 13.7). The inner radius `R_o − h` must be positive.
    pub fn with_outer_radius(mut self, outer_radius: f64) -> Result<Self, GridError> {
        self.cylinder = Some(
            Cylinder::new(&self.nodes, outer_radius)
                .ok_or(GridError::BadOuterRadius(outer_radius))?,
        );
        Ok(self)
    }

    /// The annular metric, if the grid is the gap of an annular cell.
    #[inline]
    pub fn cylinder(&self) -> Option<&Cylinder> {
        self.cylinder.as_ref()
    }

    /// Number of cells (faces) `N`; there are `N + 1` nodes.
    #[inline]
    pub fn cells(&self) -> usize {
        self.widths.len()
    }

    /// Node heights `y_i` (m).
    #[inline]
    pub fn nodes(&self) -> &[f64] {
        &self.nodes
    }

    /// Face heights `y_{i+1/2}` (m), halfway between nodes.
    #[inline]
    pub fn faces(&self) -> &[f64] {
        &self.faces
    }

    /// Cell widths `Δ_{i+1/2} = y_{i+1} − y_i` (m).
    #[inline]
    pub fn widths(&self) -> &[f64] {
        &self.widths
    }

    /// Control-volume sizes of the nodes (m); half cells at the ends. These
    /// are lengths on any grid; an annular grid's `∫ r dr` volumes are
    /// [`Cylinder::volumes`].
    #[inline]
    pub fn volumes(&self) -> &[f64] {
        &self.volumes
    }

    /// `1/Δ_{i+1/2}` of every cell (1/m).
    #[inline]
    pub fn inverse_widths(&self) -> &[f64] {
        &self.inverse_widths
    }

    /// `1/vol_i` of every node (1/m).
    #[inline]
    pub fn inverse_volumes(&self) -> &[f64] {
        &self.inverse_volumes
    }

    /// Layer height `h` (m).
    #[inline]
    pub fn height(&self) -> f64 {
        self.nodes[self.cells()]
    }

    /// Weights of the faces left and right of node `i` in the node average of a
    /// face quantity: proportional to the share of the control volume each
    /// half cell covers (so the end nodes take their single face).
    #[inline]
    pub fn node_weights(&self, i: usize) -> (f64, f64) {
        self.weights[i]
    }

    /// Node averages of a face quantity, with [`Grid::node_weights`].
    pub fn face_to_nodes(&self, face_values: &[f64]) -> Vec<f64> {
        (0..=self.cells())
            .map(|i| {
                let (wl, wr) = self.node_weights(i);
                let l = if i > 0 { face_values[i - 1] } else { 0.0 };
                let r = if i < self.cells() {
                    face_values[i]
                } else {
                    0.0
                };
                wl * l + wr * r
            })
            .collect()
    }
}
