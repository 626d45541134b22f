//! The `fem` binary: mesh inspection (and, as they land, modal analysis and reduction).

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};

mod mesh_info;
mod modal;
mod reduce;
mod sidecar;

/// drumvib finite-element tools.
#[derive(Debug, Parser)]
#[command(
    name = "fem",
    version,
    about = "drumvib finite-element tools: meshes, modes, reduction"
)]
pub struct FemCli {
    #[command(subcommand)]
    command: FemCommand,
}

#[derive(Debug, Subcommand)]
enum FemCommand {
    /// Natural frequencies and mode shapes (shift-invert block Lanczos).
    Modal(Box<modal::ModalArgs>),
    /// Craig-Bampton reduced flexible body (the MNF equivalent) with interface points and stress modes.
    Reduce(Box<reduce::ReduceArgs>),
    /// Summarise a reduced flexible body file.
    Inspect {
        /// The reduced body file.
        file: PathBuf,
        /// Also write the summary as JSON.
        #[arg(long, value_name = "PATH")]
        json: Option<PathBuf>,
    },
    /// Summarise a Gmsh mesh: element counts, groups, bounding box, area and quality.
    MeshInfo {
        /// The mesh file (MSH 2.2 or 4.1, ASCII or binary, optionally .gz).
        mesh: PathBuf,
        /// Also write the summary as JSON to this file.
        #[arg(long, value_name = "PATH")]
        json: Option<PathBuf>,
    },
}

/// Entry point of the `fem` binary.
pub fn fem_main() -> ExitCode {
    let cli = FemCli::parse();
    let result = match cli.command {
        FemCommand::MeshInfo { mesh, json } => mesh_info::run(&mesh, json.as_deref()),
        FemCommand::Modal(a) => modal::run(&a),
        FemCommand::Reduce(a) => reduce::run(&a),
        FemCommand::Inspect { file, json } => reduce::inspect(&file, json.as_deref()),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => crate::report_error("fem", &e),
    }
}
