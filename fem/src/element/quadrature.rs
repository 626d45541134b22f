//! Quadrature rules (Gauss–Legendre on [−1, 1]; symmetric rules on the triangle).

/// 2-point Gauss–Legendre: exact for degree 3.
pub(crate) const GAUSS2: [(f64, f64); 2] = [
    (-0.577_350_269_189_625_8, 1.0),
    (0.577_350_269_189_625_8, 1.0),
];

/// 4-point Gauss–Legendre: exact for degree 7.
pub(crate) const GAUSS4: [(f64, f64); 4] = [
    (-0.861_136_311_594_052_6, 0.347_854_845_137_453_9),
    (-0.339_981_043_584_856_3, 0.652_145_154_862_546_1),
    (0.339_981_043_584_856_3, 0.652_145_154_862_546_1),
    (0.861_136_311_594_052_6, 0.347_854_845_137_453_9),
];

/// 3-point interior rule on the triangle (Strang & Fix), area coordinates and weights
/// that sum to 1: exact for degree 2.
pub(crate) const TRI3: [([f64; 3], f64); 3] = [
    ([2.0 / 3.0, 1.0 / 6.0, 1.0 / 6.0], 1.0 / 3.0),
    ([1.0 / 6.0, 2.0 / 3.0, 1.0 / 6.0], 1.0 / 3.0),
    ([1.0 / 6.0, 1.0 / 6.0, 2.0 / 3.0], 1.0 / 3.0),
];

const A1: f64 = 0.445_948_490_915_965;
const B1: f64 = 0.108_103_018_168_070;
const W1: f64 = 0.223_381_589_678_011;
const A2: f64 = 0.091_576_213_509_771;
const B2: f64 = 0.816_847_572_980_459;
const W2: f64 = 0.109_951_743_655_322;

/// 6-point rule on the triangle (Dunavant 1985, degree 4), weights sum to 1.
pub(crate) const TRI6: [([f64; 3], f64); 6] = [
    ([A1, A1, B1], W1),
    ([A1, B1, A1], W1),
    ([B1, A1, A1], W1),
    ([A2, A2, B2], W2),
    ([A2, B2, A2], W2),
    ([B2, A2, A2], W2),
];

/// Bilinear shape functions of the 4-node quadrilateral and their (ξ, η) derivatives.
/// Node order (−1,−1), (1,−1), (1,1), (−1,1).
pub(crate) const QUAD_NODES: [[f64; 2]; 4] = [[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]];

/// `(N, dN/dξ, dN/dη)` of the bilinear quadrilateral at (ξ, η).
pub(crate) fn bilinear(xi: f64, eta: f64) -> ([f64; 4], [f64; 4], [f64; 4]) {
    let mut n = [0.0; 4];
    let mut dx = [0.0; 4];
    let mut de = [0.0; 4];
    for i in 0..4 {
        let [xi_i, eta_i] = QUAD_NODES[i];
        n[i] = 0.25 * (1.0 + xi * xi_i) * (1.0 + eta * eta_i);
        dx[i] = 0.25 * xi_i * (1.0 + eta * eta_i);
        de[i] = 0.25 * eta_i * (1.0 + xi * xi_i);
    }
    (n, dx, de)
}

/// Jacobian `J = [[x_ξ, y_ξ], [x_η, y_η]]` of the bilinear map of the projected nodes,
/// its determinant and inverse.
pub(crate) struct Jacobian {
    pub det: f64,
    /// `J⁻¹`, so `[∂/∂x, ∂/∂y]ᵀ = J⁻¹ [∂/∂ξ, ∂/∂η]ᵀ`.
    pub inv: [[f64; 2]; 2],
    pub j: [[f64; 2]; 2],
}

pub(crate) fn quad_jacobian(xy: &[[f64; 2]; 4], dxi: &[f64; 4], deta: &[f64; 4]) -> Jacobian {
    let mut j = [[0.0; 2]; 2];
    for i in 0..4 {
        j[0][0] += dxi[i] * xy[i][0];
        j[0][1] += dxi[i] * xy[i][1];
        j[1][0] += deta[i] * xy[i][0];
        j[1][1] += deta[i] * xy[i][1];
    }
    let det = j[0][0] * j[1][1] - j[0][1] * j[1][0];
    let inv = [
        [j[1][1] / det, -j[0][1] / det],
        [-j[1][0] / det, j[0][0] / det],
    ];
    Jacobian { det, inv, j }
}

impl Jacobian {
    /// Physical derivatives `(∂f/∂x, ∂f/∂y)` from `(∂f/∂ξ, ∂f/∂η)`.
    pub fn physical(&self, d_xi: f64, d_eta: f64) -> (f64, f64) {
        (
            self.inv[0][0] * d_xi + self.inv[0][1] * d_eta,
            self.inv[1][0] * d_xi + self.inv[1][1] * d_eta,
        )
    }
}

/// Gradients `(∂L_i/∂x, ∂L_i/∂y)` of the area coordinates of a triangle, and its area.
pub(crate) fn tri_gradients(xy: &[[f64; 2]; 3]) -> ([[f64; 2]; 3], f64) {
    let two_a = (xy[1][0] - xy[0][0]) * (xy[2][1] - xy[0][1])
        - (xy[2][0] - xy[0][0]) * (xy[1][1] - xy[0][1]);
    let mut g = [[0.0; 2]; 3];
    for i in 0..3 {
        let j = (i + 1) % 3;
        let k = (i + 2) % 3;
        g[i] = [(xy[j][1] - xy[k][1]) / two_a, (xy[k][0] - xy[j][0]) / two_a];
    }
    (g, 0.5 * two_a)
}
