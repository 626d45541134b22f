//! Interface points and rigid spiders (RBE2-like), eliminated exactly by transformation.
//!
//! A spider joins an interface point `m` at `x_m` to the slave shell nodes `s` within a
//! radius by rigid links. Rigid-link kinematics (small rotations; MSC Nastran RBE2 with all
//! six DOFs dependent, Cook et al., *Concepts and Applications of FEA*, §9.6):
//!
//! ```text
//! u_s = u_m + θ_m × (x_s − x_m),    θ_s = θ_m        i.e.   [u_s; θ_s] = T_s [u_m; θ_m]
//! T_s = [ I  −[d]× ; 0  I ],  d = x_s − x_m
//! ```
//!
//! With the old free DOFs `u = T v` (identity on every DOF that is not a slave, `T_s` on the
//! slave DOFs, whose columns are the master's six new DOFs appended after the retained ones),
//! the transformed system is `K' = Tᵀ K T`, `M' = Tᵀ M T` (plus the Mass21 point mass of each
//! interface point on its six DOFs). This is exact (no penalty stiffness), and the master
//! DOFs are ordinary DOFs of the new system.

use faer::sparse::{SparseColMat, SymbolicSparseColMat, SymbolicSparseColMatRef, Triplet};
use nalgebra::Point3;

use super::{InterfaceLocation, InterfacePoint, ReduceError};
use crate::assembly::Assembler;
use crate::constraint::{Fix, fixed_dofs};
use crate::element::MassKind;
use crate::model::ShellModel;

/// Marks an old free DOF that is a slave of a spider.
const SLAVE: u32 = u32::MAX;

/// An interface point after resolution against the mesh.
#[derive(Debug, Clone)]
pub struct ResolvedPoint {
    /// The point's name.
    pub name: String,
    /// Position (m).
    pub position: Point3<f64>,
    /// The mesh node (index) for a node point.
    pub node: Option<u32>,
    /// Slave node indices of a spider (empty for a node point).
    pub slaves: Vec<u32>,
    /// The spider radius (m), for a spider.
    pub radius: Option<f64>,
}

/// The model's system after supports and the elimination of the spiders: `K'`, `M'` on the
/// new DOFs (retained free DOFs in order, then 6 per spider point).
#[derive(Debug, Clone)]
pub struct InterfaceSystem {
    /// The pattern and numbering of the original free DOFs (ground supports removed).
    pub assembler: Assembler,
    /// `Tᵀ K T`, lower triangle.
    pub k: SparseColMat<usize, f64>,
    /// `Tᵀ M T` plus interface point masses, lower triangle.
    pub m: SparseColMat<usize, f64>,
    /// For each old free DOF: its new index, or `u32::MAX` for a slave.
    new_of_free: Vec<u32>,
    /// For each old free DOF that is a slave: (interface point, component 0..6, offset d).
    slave_of_free: Vec<Option<(u32, u8, [f64; 3])>>,
    /// New index of the first DOF of each interface point (6 consecutive DOFs).
    pub boundary_start: Vec<usize>,
    /// Resolved interface points.
    pub points: Vec<ResolvedPoint>,
    /// Number of new DOFs.
    pub n: usize,
    /// The point masses' 6 × 6 blocks at their points' first new DOF (added to `M'`).
    point_masses: Vec<(usize, nalgebra::SMatrix<f64, 6, 6>)>,
}

/// The positions in `p`'s entries of the lower triangle of the 6 × 6 block at `b`
/// (`pos[c][r]` for `r ≥ c`), or `None` if one of its entries is not in the pattern.
fn block_positions(p: SymbolicSparseColMatRef<'_, usize>, b: usize) -> Option<[[usize; 6]; 6]> {
    let mut pos = [[0usize; 6]; 6];
    for (c, pc) in pos.iter_mut().enumerate() {
        let range = p.col_range(b + c);
        let rows = &p.row_idx()[range.clone()];
        for (r, q) in pc.iter_mut().enumerate().skip(c) {
            *q = range.start + rows.binary_search(&(b + r)).ok()?;
        }
    }
    Some(pos)
}

/// The entries `(new column, coefficient)` of row `c` (0..6) of `T_s` for offset `d`.
fn link_row(c: u8, d: [f64; 3], base: usize, out: &mut Vec<(usize, f64)>) {
    let c = c as usize;
    out.push((base + c, 1.0));
    // u_s = u_m + θ × d:  x: θy dz − θz dy;  y: θz dx − θx dz;  z: θx dy − θy dx
    match c {
        0 => {
            out.push((base + 4, d[2]));
            out.push((base + 5, -d[1]));
        }
        1 => {
            out.push((base + 5, d[0]));
            out.push((base + 3, -d[2]));
        }
        2 => {
            out.push((base + 3, d[1]));
            out.push((base + 4, -d[0]));
        }
        _ => {}
    }
}

impl InterfaceSystem {
    /// Resolve the interface points, number the DOFs, assemble `K`, `M` with the `ground`
    /// supports and eliminate the spiders.
    ///
    /// # Errors
    /// [`ReduceError::NoNodeInRadius`] for a spider with no shell node within its radius,
    /// [`ReduceError::Interface`] for a point group without exactly one node, a node point
    /// whose DOFs are held by the ground, a slave node held by the ground or shared by two
    /// spiders or being another interface node; [`ReduceError::Fem`] for a missing group.
    pub fn new(
        model: &ShellModel,
        points: &[InterfacePoint],
        ground: &[Fix],
        mass: MassKind,
    ) -> Result<Self, ReduceError> {
        let mut sys = Self::resolve(model, points, ground)?;
        let (k, m) = sys.assemble(model, mass);
        sys.set_matrices(k, m);
        Ok(sys)
    }

    /// The first half of [`Self::new`]: the interface points resolved and the DOFs numbered,
    /// nothing assembled (`k` and `m` empty, which [`craig_bampton`](fn@super::craig_bampton)
    /// refuses). [`Self::assemble`] and [`Self::patterns`] (for
    /// [`interior_analysis`](super::craig_bampton::interior_analysis)) may then run
    /// concurrently; [`Self::set_matrices`] ends it.
    ///
    /// # Errors
    /// As [`Self::new`].
    pub fn resolve(
        model: &ShellModel,
        points: &[InterfacePoint],
        ground: &[Fix],
    ) -> Result<Self, ReduceError> {
        let mesh = &model.mesh;
        let fixed = fixed_dofs(mesh, ground)?;
        let assembler = Assembler::new(model, &fixed)?;
        let dofs = &assembler.dofs;
        if points.is_empty() {
            return Err(ReduceError::Interface(
                "no interface point given: a Craig–Bampton body needs at least one".into(),
            ));
        }
        // Resolve the points.
        let mut resolved = Vec::with_capacity(points.len());
        let mut owner = vec![u32::MAX; mesh.nodes.len()];
        for (ip, p) in points.iter().enumerate() {
            let mut names = resolved.iter().map(|r: &ResolvedPoint| r.name.as_str());
            if names.any(|n| n == p.name) {
                return Err(ReduceError::Interface(format!(
                    "interface point name '{}' is used twice",
                    p.name
                )));
            }
            match &p.location {
                InterfaceLocation::Node { group } => {
                    let g = mesh.group(group).map_err(crate::FemError::from)?;
                    if g.nodes.len() != 1 {
                        return Err(ReduceError::Interface(format!(
                            "interface group '{group}' has {} nodes; a node interface point needs a \
                             point group of exactly one node (use a spider for an area)",
                            g.nodes.len()
                        )));
                    }
                    let n = g.nodes[0];
                    if !dofs.active[n as usize] {
                        return Err(ReduceError::Interface(format!(
                            "node {} of interface group '{group}' belongs to no shell element",
                            mesh.node_tags[n as usize]
                        )));
                    }
                    if (0..6).any(|k| fixed[6 * n as usize + k]) {
                        return Err(ReduceError::Interface(format!(
                            "node {} of interface '{}' is held by a ground support",
                            mesh.node_tags[n as usize], p.name
                        )));
                    }
                    if owner[n as usize] != u32::MAX {
                        return Err(ReduceError::Interface(format!(
                            "node {} is used by two interface points",
                            mesh.node_tags[n as usize]
                        )));
                    }
                    owner[n as usize] = ip as u32;
                    resolved.push(ResolvedPoint {
                        name: p.name.clone(),
                        position: mesh.nodes[n as usize],
                        node: Some(n),
                        slaves: Vec::new(),
                        radius: None,
                    });
                }
                InterfaceLocation::Spider { position, radius } => {
                    let x = Point3::from(*position);
                    let slaves: Vec<u32> = (0..mesh.nodes.len() as u32)
                        .filter(|&n| {
                            dofs.active[n as usize]
                                && (mesh.nodes[n as usize] - x).norm() <= *radius
                        })
                        .collect();
                    if slaves.is_empty() {
                        return Err(ReduceError::NoNodeInRadius {
                            name: p.name.clone(),
                            position: *position,
                            radius: *radius,
                        });
                    }
                    for &s in &slaves {
                        let tag = mesh.node_tags[s as usize];
                        if (0..6).any(|k| fixed[6 * s as usize + k]) {
                            return Err(ReduceError::Interface(format!(
                                "node {tag} of the spider of '{}' is held by a ground support; \
                                 make the radius smaller",
                                p.name
                            )));
                        }
                        if owner[s as usize] != u32::MAX {
                            return Err(ReduceError::Interface(format!(
                                "node {tag} would belong to the spider of '{}' and to interface \
                                 point '{}'; make the radii smaller or move the points apart",
                                p.name, points[owner[s as usize] as usize].name
                            )));
                        }
                        owner[s as usize] = ip as u32;
                    }
                    resolved.push(ResolvedPoint {
                        name: p.name.clone(),
                        position: x,
                        node: None,
                        slaves,
                        radius: Some(*radius),
                    });
                }
            }
        }
        // New numbering.
        let nf = dofs.n_free();
        let mut new_of_free = vec![0u32; nf];
        let mut slave_of_free = vec![None; nf];
        let mut next = 0usize;
        for (i, &full) in dofs.full.iter().enumerate() {
            let node = (full / 6) as usize;
            let o = owner[node];
            if o != u32::MAX && resolved[o as usize].node.is_none() {
                new_of_free[i] = SLAVE;
                let x = resolved[o as usize].position;
                let d = mesh.nodes[node] - x;
                slave_of_free[i] = Some((o, (full % 6) as u8, [d.x, d.y, d.z]));
            } else {
                new_of_free[i] = next as u32;
                next += 1;
            }
        }
        let mut boundary_start = Vec::with_capacity(resolved.len());
        for r in &resolved {
            match r.node {
                Some(n) => {
                    let f = dofs.free[6 * n as usize];
                    boundary_start.push(new_of_free[f as usize] as usize);
                }
                None => {
                    boundary_start.push(next);
                    next += 6;
                }
            }
        }
        let n = next;
        let point_masses = points
            .iter()
            .zip(&boundary_start)
            .filter_map(|(p, &b)| p.mass.as_ref().map(|pm| (b, pm.mass_matrix())))
            .collect();
        Ok(InterfaceSystem {
            k: SparseColMat::try_new_from_triplets(0, 0, &[]).expect("empty matrix"),
            m: SparseColMat::try_new_from_triplets(0, 0, &[]).expect("empty matrix"),
            assembler,
            new_of_free,
            slave_of_free,
            boundary_start,
            points: resolved,
            n,
            point_masses,
        })
    }

    /// `Tᵀ K T` and `Tᵀ M T` (with the interface points' point masses), in one pass over the
    /// elements.
    pub fn assemble(
        &self,
        model: &ShellModel,
        mass: MassKind,
    ) -> (SparseColMat<usize, f64>, SparseColMat<usize, f64>) {
        let (k, m) = self.assembler.assemble_pair(model, mass);
        rayon::join(
            || self.transform_owned(k, &[]),
            || self.transform_owned(m, &self.point_masses),
        )
    }

    /// Stores the assembled `K`, `M` and frees the assembler's pattern and scatter maps:
    /// nothing more is assembled (93 MB on the 37k cabinet).
    pub fn set_matrices(&mut self, k: SparseColMat<usize, f64>, m: SparseColMat<usize, f64>) {
        self.k = k;
        self.m = m;
        self.assembler.release_maps();
    }

    /// The patterns of `Tᵀ K T` and `Tᵀ M T` (as [`Self::assemble`] makes them), from the
    /// assembler's pattern alone: the transformation of a matrix of ones, whose sums cannot
    /// cancel. Call before [`Self::set_matrices`] frees that pattern.
    ///
    /// `None` when both are the assembler's pattern itself (no spider, and the point masses'
    /// blocks inside it: the transformation is then the identity on the pattern), which is
    /// not copied.
    pub fn patterns(&self) -> Option<(SymbolicSparseColMat<usize>, SymbolicSparseColMat<usize>)> {
        let p = self.assembler.pattern();
        let extra: Vec<_> = (self.point_masses.iter())
            .map(|&(b, _)| (b, nalgebra::SMatrix::repeat(1.0)))
            .collect();
        if self.is_identity(p.ncols())
            && extra.iter().all(|&(b, _)| block_positions(p, b).is_some())
        {
            return None;
        }
        let ones = SparseColMat::new(p.to_owned().expect("the pattern fits in memory"), {
            vec![1.0; p.compute_nnz()]
        });
        let (k, m) = rayon::join(
            || self.transform(&ones, &[]),
            || self.transform(&ones, &extra),
        );
        Some((k.into_parts().0, m.into_parts().0))
    }

    /// The row of `T` for old free DOF `i`.
    fn row(&self, i: usize, out: &mut Vec<(usize, f64)>) {
        out.clear();
        match self.slave_of_free[i] {
            None => out.push((self.new_of_free[i] as usize, 1.0)),
            Some((p, c, d)) => link_row(c, d, self.boundary_start[p as usize], out),
        }
    }

    /// `Tᵀ A T` (lower triangle) for a symmetric `A` stored as its lower triangle, plus 6×6
    /// blocks added at the given new DOF offsets.
    fn transform(
        &self,
        a: &SparseColMat<usize, f64>,
        extra: &[(usize, nalgebra::SMatrix<f64, 6, 6>)],
    ) -> SparseColMat<usize, f64> {
        if self.is_identity(a.ncols()) {
            self.transform_owned(a.clone(), extra)
        } else {
            self.transform_triplets(a, extra)
        }
    }

    /// [`Self::transform`] in general, by triplets.
    fn transform_triplets(
        &self,
        a: &SparseColMat<usize, f64>,
        extra: &[(usize, nalgebra::SMatrix<f64, 6, 6>)],
    ) -> SparseColMat<usize, f64> {
        let s = a.symbolic();
        let mut trip = Vec::with_capacity(a.compute_nnz() + 36 * extra.len());
        let (mut ri, mut rj) = (Vec::with_capacity(3), Vec::with_capacity(3));
        for j in 0..a.ncols() {
            self.row(j, &mut rj);
            for p in s.col_range(j) {
                let i = s.row_idx()[p];
                let v = a.val()[p];
                self.row(i, &mut ri);
                // entry (i, j) and, off the diagonal, its mirror (j, i)
                for &(ca, ta) in &ri {
                    for &(cb, tb) in &rj {
                        let w = ta * v * tb;
                        if ca >= cb {
                            trip.push(Triplet::new(ca, cb, w));
                        }
                        if i != j && cb >= ca {
                            trip.push(Triplet::new(cb, ca, w));
                        }
                    }
                }
            }
        }
        for (b, mm) in extra {
            for c in 0..6 {
                for r in c..6 {
                    trip.push(Triplet::new(b + r, b + c, mm[(r, c)]));
                }
            }
        }
        SparseColMat::try_new_from_triplets(self.n, self.n, &trip)
            .expect("indices are within the new numbering")
    }

    /// [`Self::transform`] of an assembled matrix that is not needed afterwards: when `T` is
    /// the identity the blocks are added to `a` in place. (A copy of `K` and `M` there, pattern
    /// and values, was 200 MB of fresh pages on the 37k cabinet, 7 % of `fem reduce`'s page
    /// faults.)
    fn transform_owned(
        &self,
        mut a: SparseColMat<usize, f64>,
        extra: &[(usize, nalgebra::SMatrix<f64, 6, 6>)],
    ) -> SparseColMat<usize, f64> {
        if self.add_blocks_in_place(&mut a, extra) {
            a
        } else {
            self.transform_triplets(&a, extra)
        }
    }

    /// [`Self::transform`] when there is no spider (no slave DOF): `T` is the identity, so
    /// `Tᵀ A T = A` with the 6×6 blocks added in place, without a triplet sort; `None` if
    /// `T` is not the identity or a block lies outside `a`'s pattern.
    #[cfg(test)]
    fn transform_identity(
        &self,
        a: &SparseColMat<usize, f64>,
        extra: &[(usize, nalgebra::SMatrix<f64, 6, 6>)],
    ) -> Option<SparseColMat<usize, f64>> {
        let mut out = a.clone();
        self.add_blocks_in_place(&mut out, extra).then_some(out)
    }

    /// Adds the 6×6 blocks to `a` in place and returns `true` when `T` is the identity and
    /// every block lies inside `a`'s pattern; otherwise leaves `a` untouched and returns
    /// `false`.
    fn add_blocks_in_place(
        &self,
        a: &mut SparseColMat<usize, f64>,
        extra: &[(usize, nalgebra::SMatrix<f64, 6, 6>)],
    ) -> bool {
        if !self.is_identity(a.ncols()) {
            return false;
        }
        let positions: Option<Vec<[[usize; 6]; 6]>> = (extra.iter())
            .map(|&(b, _)| block_positions(a.symbolic(), b))
            .collect();
        let Some(positions) = positions else {
            return false;
        };
        let vals = a.val_mut();
        for ((_, mm), pos) in extra.iter().zip(&positions) {
            for c in 0..6 {
                for r in c..6 {
                    vals[pos[c][r]] += mm[(r, c)];
                }
            }
        }
        true
    }

    /// Whether `T` is the identity on a matrix of `n_cols` columns: no spider, the new DOFs
    /// the free ones in order.
    fn is_identity(&self, n_cols: usize) -> bool {
        self.n == n_cols
            && (self.new_of_free.iter())
                .enumerate()
                .all(|(i, &k)| k as usize == i)
    }

    /// The new index of the full DOF `6 · node + k`, or `None` when it has none (fixed by the
    /// ground, inactive, or a spider's slave).
    pub(crate) fn new_index_of_full(&self, full: usize) -> Option<usize> {
        let f = *self.assembler.dofs.free.get(full)?;
        if f == u32::MAX {
            return None;
        }
        let n = self.new_of_free[f as usize];
        (n != SLAVE).then_some(n as usize)
    }

    /// The new DOF indices of the interface points (6 per point, in point order).
    pub fn boundary(&self) -> Vec<usize> {
        self.boundary_start.iter().flat_map(|&b| b..b + 6).collect()
    }

    /// Expand a vector on the new DOFs to all full DOFs `6 · node + k` of the mesh (slaves by
    /// the rigid links, ground-fixed and inactive DOFs zero).
    pub fn expand(&self, v: &[f64]) -> Vec<f64> {
        let mut out = vec![0.0; self.assembler.dofs.free.len()];
        self.expand_into(v, &mut out);
        out
    }

    /// [`Self::expand`] into `out` (length `6 · nodes`, overwritten).
    ///
    /// # Panics
    /// If `out` has the wrong length.
    pub fn expand_into(&self, v: &[f64], out: &mut [f64]) {
        let dofs = &self.assembler.dofs;
        assert_eq!(
            out.len(),
            dofs.free.len(),
            "output length must be 6 · nodes"
        );
        out.fill(0.0);
        let mut r = Vec::with_capacity(3);
        for (i, &f) in dofs.full.iter().enumerate() {
            self.row(i, &mut r);
            out[f as usize] = r.iter().map(|&(c, t)| t * v[c]).sum();
        }
    }

    /// The node tag and DOF name of new DOF `i`, for messages.
    pub fn describe(&self, model: &ShellModel, i: usize) -> (u64, &'static str) {
        if let Some(f) = self.new_of_free.iter().position(|&x| x as usize == i) {
            return self.assembler.describe(model, f);
        }
        (0, "master")
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::assembly::Operator;
    use crate::element::{Material, PointMass, ShellSection};
    use crate::model::ShellModelBuilder;

    /// The bundled 2k cabinet, 1 mm steel, and a small point mass.
    pub(crate) fn cabinet_2k() -> (ShellModel, PointMass) {
        let path =
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../meshes/cabinet_2k.msh");
        let (mesh, _) = crate::io::msh::read_msh(&path).unwrap();
        let model =
            ShellModelBuilder::new(mesh, ShellSection::new(1e-3, Material::steel_reference()))
                .build()
                .unwrap();
        (
            model,
            PointMass::diagonal(2e-3, [3e-6, 4e-6, 5e-6]).unwrap(),
        )
    }

    /// Without spiders the in-place path equals the general triplet path (same sums, so to
    /// round-off of the largest entry), and it is the one taken.
    #[test]
    fn identity_transform_equals_triplet_transform() {
        let (model, mass) = cabinet_2k();
        let pts: Vec<InterfacePoint> = ["spring_top_left", "damper_bottom_right"]
            .iter()
            .map(|g| InterfacePoint::node(g).with_mass(mass))
            .collect();
        let feet = vec![Fix::parse("feet").unwrap()];
        let sys = InterfaceSystem::new(&model, &pts, &feet, MassKind::Consistent).unwrap();
        // the same free DOFs as the system's (its own assembler has freed its maps)
        let fixed = fixed_dofs(&model.mesh, &feet).unwrap();
        let m0 = Assembler::new(&model, &fixed)
            .unwrap()
            .assemble(&model, Operator::Mass(MassKind::Consistent));
        let extra: Vec<(usize, nalgebra::SMatrix<f64, 6, 6>)> = sys
            .boundary_start
            .iter()
            .map(|&b| (b, mass.mass_matrix()))
            .collect();
        let fast = sys
            .transform_identity(&m0, &extra)
            .expect("no spider: identity path");
        let slow = sys.transform_triplets(&m0, &extra);
        // same pattern (that of the assembled matrix), same values
        let (fs, ss) = (fast.symbolic(), slow.symbolic());
        assert_eq!(fs.col_ptr(), ss.col_ptr());
        assert_eq!(fs.row_idx(), ss.row_idx());
        let scale = slow.val().iter().fold(0.0f64, |a, v| a.max(v.abs()));
        let err = fast
            .val()
            .iter()
            .zip(slow.val())
            .fold(0.0f64, |a, (x, y)| a.max((x - y).abs()));
        assert!(err <= 1e-15 * scale, "{err:e} of {scale:e}");
        let added = fast
            .val()
            .iter()
            .zip(m0.val())
            .fold(0.0f64, |a, (x, y)| a.max((x - y).abs()));
        assert!(
            added >= 0.5 * 2e-3,
            "the point masses were added: {added:e}"
        );
        assert_eq!(sys.m.val(), fast.val());
        // the in-place path `assemble` takes gives the copy's values
        let owned = sys.transform_owned(m0.clone(), &extra);
        assert_eq!(owned.val(), fast.val());
        assert_eq!(owned.symbolic().row_idx(), fs.row_idx());
    }

    /// The patterns that `reduce` analyses while K and M are assembled are those of the
    /// assembled K and M: with spiders (the triplet path) and point masses, and without.
    #[test]
    fn patterns_before_assembly_are_those_of_the_assembled_matrices() {
        let (model, mass) = cabinet_2k();
        let feet = vec![Fix::parse("feet").unwrap()];
        let spider = InterfacePoint {
            name: "hub".into(),
            location: InterfaceLocation::Spider {
                position: [0.0, 0.81, 0.0],
                radius: 0.05,
            },
            mass: Some(mass),
        };
        let nodes = vec![
            InterfacePoint::node("spring_top_left").with_mass(mass),
            InterfacePoint::node("damper_bottom_right"),
        ];
        let with_spider = [nodes.clone(), vec![spider]].concat();
        for (pts, copied) in [(nodes, false), (with_spider, true)] {
            let sys = InterfaceSystem::resolve(&model, &pts, &feet).unwrap();
            let patterns = sys.patterns();
            assert_eq!(
                patterns.is_some(),
                copied,
                "the pattern is copied only for spiders"
            );
            let (kp, mp) = patterns.unwrap_or_else(|| {
                let p = sys.assembler.pattern().to_owned().unwrap();
                (p.clone(), p)
            });
            let (k, m) = sys.assemble(&model, MassKind::Consistent);
            for (p, a) in [(&kp, &k), (&mp, &m)] {
                assert_eq!(p.col_ptr(), a.symbolic().col_ptr());
                assert_eq!(p.row_idx(), a.symbolic().row_idx());
            }
            assert!(sys.slave_of_free.iter().any(Option::is_some) == copied);
        }
    }
}
