//! The finite-element model of a shell structure: the mesh, a section per shell element
//! (from physical groups), point masses at nodes, and the element objects built from them.
//!
//! ```
//! use fem::element::{Material, ShellSection};
//! use fem::model::ShellModelBuilder;
//! # let text = "$MeshFormat\n4.1 0 8\n$EndMeshFormat\n$Entities\n0 0 1 0\n1 0 0 0 1 1 0 1 7 0\n$EndEntities\n\
//! # $PhysicalNames\n1\n2 7 \"plate\"\n$EndPhysicalNames\n$Nodes\n1 4 1 4\n2 1 0 4\n1\n2\n3\n4\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n$EndNodes\n\
//! # $Elements\n1 1 1 1\n2 1 3 1\n1 1 2 3 4\n$EndElements\n";
//! # let (mesh, _) = fem::io::msh::parse_msh(text.as_bytes(), "plate.msh").unwrap();
//! let steel = Material::steel_reference();
//! let model = ShellModelBuilder::new(mesh, ShellSection::new(1e-3, steel))
//!     .section("plate", ShellSection::new(2e-3, steel))
//!     .build()
//!     .unwrap();
//! // ρ t A = 7800 · 0.002 · 1
//! assert!((model.total_mass() - 15.6).abs() < 1e-12);
//! ```

use nalgebra::Point3;
use rayon::prelude::*;

use crate::element::{
    ElementError, PointMass, ShellOptions, ShellQuad, ShellSection, ShellTriangle,
};
use crate::error::FemError;
use crate::mesh::{ElementKind, Mesh};

/// One shell element of the model: the kernel object and where it came from.
#[derive(Debug, Clone)]
pub enum ShellElement {
    /// A four-node quadrilateral.
    Quad(ShellQuad),
    /// A three-node triangle.
    Triangle(ShellTriangle),
}

impl ShellElement {
    /// The section of the element.
    pub fn section(&self) -> &ShellSection {
        match self {
            ShellElement::Quad(q) => q.section(),
            ShellElement::Triangle(t) => t.section(),
        }
    }

    /// Area of the element (m²), in its mean plane.
    pub fn area(&self) -> f64 {
        match self {
            ShellElement::Quad(q) => q.area(),
            ShellElement::Triangle(t) => t.area(),
        }
    }
}

/// A shell model ready for assembly.
#[derive(Debug, Clone)]
pub struct ShellModel {
    /// The mesh.
    pub mesh: Mesh,
    /// Shell elements, in the order of [`Mesh::shell_elements`].
    pub elements: Vec<ShellElement>,
    /// Index into `mesh.elements` of each entry of `elements`.
    pub mesh_element: Vec<u32>,
    /// Point masses: (node index, mass).
    pub point_masses: Vec<(u32, PointMass)>,
    /// Number of quads whose ANSYS warping factor exceeds [`WARPING_LIMIT`], and the worst
    /// (element tag, factor).
    pub warped: (usize, Option<(u64, f64)>),
    /// Formulation options used.
    pub options: ShellOptions,
}

/// Warping factor above which a warning is due (ANSYS warns for Shell63 above 0.1 and
/// refuses above 1.0).
pub const WARPING_LIMIT: f64 = 0.1;

/// Builds a [`ShellModel`] from a mesh: a default section, per-group sections (later calls
/// override earlier ones where groups overlap) and point masses on groups.
#[derive(Debug, Clone)]
pub struct ShellModelBuilder {
    mesh: Mesh,
    default: ShellSection,
    sections: Vec<(String, ShellSection)>,
    masses: Vec<(String, PointMass)>,
    options: ShellOptions,
}

impl ShellModelBuilder {
    /// Start from a mesh and the section of every element no group section covers.
    pub fn new(mesh: Mesh, default: ShellSection) -> Self {
        ShellModelBuilder {
            mesh,
            default,
            sections: Vec::new(),
            masses: Vec::new(),
            options: ShellOptions::default(),
        }
    }

    /// Give the elements of physical group `group` (by name or number) their own section.
    pub fn section(mut self, group: &str, section: ShellSection) -> Self {
        self.sections.push((group.to_string(), section));
        self
    }

    /// Put a point mass on every node of `group`.
    pub fn point_mass(mut self, group: &str, mass: PointMass) -> Self {
        self.masses.push((group.to_string(), mass));
        self
    }

    /// Element formulation options.
    pub fn options(mut self, options: ShellOptions) -> Self {
        self.options = options;
        self
    }

    /// Build the elements.
    ///
    /// # Errors
    /// [`FemError::Group`] for a missing group, [`FemError::Section`] for an invalid section
    /// (naming the group), [`FemError::Element`] for a degenerate element (naming its tag),
    /// [`FemError::NoShellElements`], [`FemError::Input`] for a point mass on a node that no
    /// shell element holds.
    pub fn build(self) -> Result<ShellModel, FemError> {
        let mesh = self.mesh;
        let shell_idx: Vec<u32> = mesh.shell_elements().map(|(i, _)| i as u32).collect();
        if shell_idx.is_empty() {
            let skipped = if mesh.skipped.is_empty() {
                String::new()
            } else {
                format!(
                    "; it has {}, which drumvib does not read (it models 3- and 4-node shells, \
                     second-order ones on their corner nodes, lines and points): mesh the \
                     surfaces with triangles or quadrangles",
                    mesh.skipped_description()
                )
            };
            return Err(FemError::NoShellElements { skipped });
        }
        self.default
            .validate()
            .map_err(|source| FemError::Section {
                group: "(default)".into(),
                source,
            })?;
        let mut section_of: Vec<ShellSection> = vec![self.default; mesh.elements.len()];
        for (name, s) in &self.sections {
            let g = mesh.group(name)?;
            s.validate().map_err(|source| FemError::Section {
                group: name.clone(),
                source,
            })?;
            if g.elements
                .iter()
                .all(|&e| mesh.elements[e as usize].kind.dimension() != 2)
            {
                return Err(FemError::Input(format!(
                    "group '{name}' has no triangles or quads, so a shell section cannot apply to it"
                )));
            }
            for &e in &g.elements {
                section_of[e as usize] = *s;
            }
        }
        let options = self.options;
        let built: Result<Vec<ShellElement>, (u64, ElementError)> = shell_idx
            .par_iter()
            .map(|&i| {
                let e = &mesh.elements[i as usize];
                let p = |k: usize| mesh.nodes[e.nodes[k] as usize];
                let s = section_of[i as usize];
                match e.kind {
                    ElementKind::Quad => {
                        ShellQuad::with_options([p(0), p(1), p(2), p(3)], s, options)
                            .map(ShellElement::Quad)
                    }
                    _ => ShellTriangle::with_options([p(0), p(1), p(2)], s, options)
                        .map(ShellElement::Triangle),
                }
                .map_err(|err| (e.tag, err))
            })
            .collect();
        let elements = built.map_err(|(tag, source)| FemError::Element { tag, source })?;

        let mut on_shell = vec![false; mesh.nodes.len()];
        for &i in &shell_idx {
            for &n in mesh.elements[i as usize].node_indices() {
                on_shell[n as usize] = true;
            }
        }
        let mut point_masses = Vec::new();
        for (name, pm) in &self.masses {
            let g = mesh.group(name)?;
            if g.nodes.is_empty() {
                return Err(FemError::Input(format!(
                    "group '{name}' has no nodes to carry a point mass"
                )));
            }
            for &n in &g.nodes {
                if !on_shell[n as usize] {
                    return Err(FemError::Input(format!(
                        "node {} of group '{name}' carries a point mass but no shell element uses it: \
                         it would be a free mass; attach it to the shell (embed the point in the surface mesh)",
                        mesh.node_tags[n as usize]
                    )));
                }
                point_masses.push((n, *pm));
            }
        }
        let mut warped = (0usize, None::<(u64, f64)>);
        for (el, &i) in elements.iter().zip(&shell_idx) {
            if let ShellElement::Quad(q) = el {
                let w = q.warping().factor();
                if w > WARPING_LIMIT {
                    warped.0 += 1;
                }
                if w > 0.0 && warped.1.is_none_or(|(_, v)| w > v) {
                    warped.1 = Some((mesh.elements[i as usize].tag, w));
                }
            }
        }
        Ok(ShellModel {
            mesh,
            elements,
            mesh_element: shell_idx,
            point_masses,
            warped,
            options,
        })
    }
}

impl ShellModel {
    /// Total translational mass (kg): ρ t A of every element plus the point masses.
    pub fn total_mass(&self) -> f64 {
        let shells: f64 = self
            .elements
            .iter()
            .map(|e| {
                let s = e.section();
                s.material.density * s.thickness * e.area()
            })
            .sum();
        shells + self.point_masses.iter().map(|(_, p)| p.mass).sum::<f64>()
    }

    /// Centre of mass (m) of the shells (lumped at element centroids, exact for flat
    /// elements of uniform section) and the point masses.
    pub fn centre_of_mass(&self) -> Point3<f64> {
        let mut m = 0.0;
        let mut s = nalgebra::Vector3::zeros();
        for (e, &i) in self.elements.iter().zip(&self.mesh_element) {
            let sec = e.section();
            let w = sec.material.density * sec.thickness * e.area();
            let me = &self.mesh.elements[i as usize];
            s += self.mesh.element_centroid(me).coords * w;
            m += w;
        }
        for (n, p) in &self.point_masses {
            s += self.mesh.nodes[*n as usize].coords * p.mass;
            m += p.mass;
        }
        Point3::from(s / m)
    }

    /// The node indices of each shell element.
    pub fn element_nodes(&self, k: usize) -> &[u32] {
        self.mesh.elements[self.mesh_element[k] as usize].node_indices()
    }
}
