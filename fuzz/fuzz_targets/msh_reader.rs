//! Fuzz the Gmsh reader: any byte sequence must be read or refused with an error, never
//! panic, and whatever it reads must survive a write/read round trip.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok((mesh, _)) = fem::io::msh::parse_msh(data, "fuzz.msh") {
        assert!(mesh.validate().is_ok());
        let mut out = Vec::new();
        fem::io::msh::write_msh41(&mesh, &mut out).expect("writing to memory");
        let (back, _) = fem::io::msh::parse_msh(&out, "fuzz-round-trip.msh")
            .expect("a mesh we wrote must read back");
        assert_eq!(back.nodes.len(), mesh.nodes.len());
        assert_eq!(back.elements.len(), mesh.elements.len());
    }
});
