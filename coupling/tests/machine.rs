//! `machine.toml`: the annotated example parses to the values SI arithmetic gives, every
//! bad input is refused with its field and line (the bad files are the example with one
//! line changed, so the expected line is computed from the text), defaults, and spans.

use std::f64::consts::PI;
use std::path::{Path, PathBuf};

use coupling::machine::*;
use fem::reduce::{Damping, InterfaceLocation, ModeSelection};
use multibody::Interpolation;

const EXAMPLE: &str = include_str!("../../examples/drum-washer/machine.toml");

fn example_path() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../examples/drum-washer/machine.toml")
}

fn parse(text: &str) -> Result<Machine, MachineError> {
    Machine::from_toml(text, Path::new("examples/drum-washer/machine.toml"))
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-12 * b.abs().max(1e-300)
}

/// 1-based line of the `nth` (0-based) line whose trimmed text starts with `prefix`.
fn line_of(text: &str, prefix: &str, nth: usize) -> usize {
    text.lines()
        .enumerate()
        .filter(|(_, l)| l.trim_start().starts_with(prefix))
        .nth(nth)
        .unwrap_or_else(|| panic!("no line {nth} starting with {prefix:?}"))
        .0
        + 1
}

/// The example with the `nth` line starting with `prefix` replaced by `new` (which may be
/// several lines, or empty to delete it); returns the text and the replaced line's number.
fn edit(prefix: &str, nth: usize, new: &str) -> (String, usize) {
    let at = line_of(EXAMPLE, prefix, nth);
    let mut out: Vec<&str> = EXAMPLE.lines().collect();
    out[at - 1] = new;
    (out.join("\n") + "\n", at)
}

/// The example with `new` inserted after the `nth` line starting with `prefix`; returns
/// the text and the inserted line's number.
fn insert_after(prefix: &str, nth: usize, new: &str) -> (String, usize) {
    let at = line_of(EXAMPLE, prefix, nth);
    let mut out: Vec<&str> = EXAMPLE.lines().collect();
    out.insert(at, new);
    (out.join("\n") + "\n", at + 1)
}

/// Assert `text` is refused at `line`, for a field containing `field`, with a message
/// containing every one of `words`.
#[track_caller]
fn refused(text: &str, line: usize, field: &str, words: &[&str]) -> MachineError {
    let e = match parse(text) {
        Ok(_) => panic!("accepted; expected an error at line {line} on {field}"),
        Err(e) => e,
    };
    let shown = e.to_string();
    assert_eq!(e.location.map(|l| l.line), Some(line), "{shown}");
    assert!(
        field.is_empty() || e.field.as_deref().is_some_and(|f| f.contains(field)),
        "field {:?} should contain {field:?}: {shown}",
        e.field
    );
    for w in words {
        assert!(shown.contains(w), "message should contain {w:?}: {shown}");
    }
    assert!(
        shown.starts_with(&format!("examples/drum-washer/machine.toml:{line}:")),
        "{shown}"
    );
    e
}

mod example {
    use super::*;

    #[test]
    fn parses_to_the_values_si_arithmetic_gives() {
        let m = Machine::load(&example_path()).expect("the example parses");
        assert_eq!(m.name, "drum-washer");
        assert!(close(m.gravity, 9.80665));
        // 7.5 N/mm = 7.5 N / 1e-3 m; 0.15 N/(mm/s) = 0.15 N / (1e-3 m/s)
        assert_eq!(m.springs.len(), 2);
        for s in &m.springs {
            assert!(close(s.stiffness, 7.5 / 1e-3));
            assert_eq!(s.length, SpringLengthSpec::Preload(248.0));
        }
        assert_eq!(m.springs[0].from, Endpoint::Tub("hook_left".into()));
        assert_eq!(m.springs[0].to, Endpoint::Cabinet("spring_top_left".into()));
        assert_eq!(m.dampers.len(), 2);
        for d in &m.dampers {
            match d.law {
                DamperLaw::Viscous { damping } => assert!(close(damping, 0.15 / 1e-3)),
                other => panic!("{other:?}"),
            }
        }
        // 1200 rpm = 1200 rev/min * 2 pi rad/rev / 60 s/min
        assert!(close(m.max_speed(), 1200.0 * 2.0 * PI / 60.0));
        assert!((m.max_speed() - 125.66).abs() < 0.01);
        let p = &m.drum.profile;
        assert_eq!(p.len(), 11);
        assert!(p.windows(2).all(|w| w[1].0 > w[0].0));
        assert!(close(p[3].1, 93.0 * 2.0 * PI / 60.0));
        assert_eq!(m.drum.interpolation, Interpolation::MonotoneCubic);
        assert_eq!(m.drum.unbalance.len(), 1);
        let u = m.drum.unbalance[0];
        assert!(close(u.mass, 0.3) && close(u.radius, 235.0 * 1e-3));
        assert_eq!((u.axial, u.phase), (0.0, 0.0));
        assert!(close(m.suspended_mass(), 35.0 + 6.0 + 0.3));
        assert!(close(m.tub.inertia[(0, 0)], 1.1) && m.tub.inertia[(0, 1)] == 0.0);
        assert_eq!(m.tub.markers.len(), 5);
        assert_eq!(m.tub.markers[0].name, "hook_left", "file order");
        assert!(close(m.drum.axial_inertia, 0.32));

        let CabinetSource::Mesh(c) = &m.cabinet.source else {
            panic!("mesh cabinet")
        };
        assert!(
            c.mesh.exists(),
            "{} resolved against the file's folder",
            c.mesh.display()
        );
        assert!(c.mesh.ends_with("meshes/cabinet_10k.msh"));
        assert!(close(c.material.youngs_modulus, 206.0 * 1e9));
        assert!(close(c.material.density, 7800.0));
        assert!(close(c.default_thickness, 0.7e-3));
        let names: Vec<&str> = c.sections.iter().map(|(n, _)| n.as_str()).collect();
        assert_eq!(
            names,
            [
                "front",
                "door_ring",
                "base_frame",
                "base_cross",
                "top_frame",
                "rear_flange",
                "beads"
            ],
            "file order, without `default`"
        );
        assert!(close(c.sections[2].1, 1.5e-3));
        assert_eq!(c.ground.len(), 1);
        assert_eq!(c.ground[0].group, "feet");
        assert_eq!(c.modes, ModeSelection::Count(20));
        assert_eq!(c.damping, Damping::Adams);
        assert!(!c.lumped_mass && c.stress_modes && !m.cabinet.rigid);

        let i = &m.cabinet.interface;
        assert_eq!(i.len(), 5);
        assert_eq!(
            i[0].location,
            Some(InterfaceLocation::Spider {
                position: [0.0, 0.81, -0.2975],
                radius: 0.025
            })
        );
        let pm = i[0].mass.as_ref().expect("Mass21");
        assert!(close(pm.mass, 1e-6) && close(pm.inertia[(2, 2)], 1e-6));
        assert_eq!(
            i[4].location,
            Some(InterfaceLocation::Spider {
                position: [0.27, 0.48, 0.0],
                radius: 0.17
            })
        );
        assert!(i[4].mass.is_none());

        assert_eq!(m.bushings.len(), 1);
        let b = &m.bushings[0];
        assert_eq!(b.stiffness, [3000.0, 1500.0, 1500.0, 20.0, 20.0, 20.0]);
        assert_eq!(b.damping, [20.0, 20.0, 20.0, 0.2, 0.2, 0.2]);

        let a = &m.analyses;
        assert_eq!(a.modes.unwrap().max_frequency_hz, 200.0);
        let f = a.frf.as_ref().unwrap();
        assert_eq!((f.band_hz, f.points), ((0.01, 20.0), 2000));
        assert_eq!(f.sweeps.len(), 2);
        assert_eq!(f.sweeps[0].parameter, SweepParameter::SpringStiffness);
        assert!(close(f.sweeps[0].values[0], 5.0 / 1e-3));
        assert!(close(f.sweeps[1].values[2], 0.25 / 1e-3));
        let t = a.transient.as_ref().unwrap();
        assert_eq!(t.duration, None);
        assert!(close(t.output_step, 0.01));
        assert!(a.rigid_comparison && a.shapes_vtk);
    }

    #[test]
    fn the_report_gives_counts_mass_and_top_speed() {
        let m = parse(EXAMPLE).unwrap();
        let r = m.check_report();
        for w in [
            "drum-washer",
            "2 spring(s), 2 damper(s), 1 bushing(s)",
            "suspended mass: 41.300 kg",
            "max 1200 rpm",
            "interface points: 5",
            "transient (100 s)",
            "hot spots (15 at least 50 mm apart, verified)",
            "design variables: DV1 spring stiffness 3.75-11.25 N/mm (nominal 7.5), DV2 damper damping 0.075-0.225 N/(mm/s) (nominal 0.15)",
        ] {
            assert!(r.contains(w), "{w:?} in\n{r}");
        }
    }

    #[test]
    fn a_missing_file_is_an_error_naming_it() {
        let e = Machine::load(Path::new("/nonexistent/machine.toml")).unwrap_err();
        assert!(
            e.to_string()
                .starts_with("/nonexistent/machine.toml: cannot read"),
            "{e}"
        );
    }
}

mod spans {
    use super::*;

    #[test]
    fn every_nested_key_has_its_line() {
        let m = parse(EXAMPLE).unwrap();
        let at = |f: &str| m.locate(f).unwrap_or_else(|| panic!("{f}")).line;
        assert_eq!(
            at("cabinet.sections.front"),
            line_of(EXAMPLE, "front = ", 0)
        );
        assert_eq!(
            at("cabinet.sections.beads"),
            line_of(EXAMPLE, "beads = ", 0)
        );
        assert_eq!(at("cabinet.mesh"), line_of(EXAMPLE, "mesh = ", 0));
        assert_eq!(at("cabinet.ground[0]"), line_of(EXAMPLE, "ground = ", 0));
        assert_eq!(
            at("cabinet.interface[4]"),
            line_of(EXAMPLE, "[[cabinet.interface]]", 4)
        );
        assert_eq!(
            at("cabinet.interface[4].position"),
            line_of(EXAMPLE, "position = ", 4)
        );
        assert_eq!(
            at("cabinet.interface[1].radius"),
            line_of(EXAMPLE, "radius = ", 1)
        );
        assert_eq!(at("tub.markers.front"), line_of(EXAMPLE, "front = [", 0));
        assert_eq!(at("spring[1]"), line_of(EXAMPLE, "[[spring]]", 1));
        assert_eq!(
            at("spring[1].stiffness"),
            line_of(EXAMPLE, "stiffness = \"7.5", 1)
        );
        assert_eq!(
            at("damper[0].damping"),
            line_of(EXAMPLE, "damping = \"0.15", 0)
        );
        assert_eq!(at("drum.speed_profile[3]"), line_of(EXAMPLE, "[18, ", 0));
        assert_eq!(at("drum.speed_profile[3][1]"), line_of(EXAMPLE, "[18, ", 0));
        assert_eq!(
            at("drum.unbalance[0].radius"),
            line_of(EXAMPLE, "radius = \"235", 0)
        );
        assert_eq!(
            at("bushing[0].stiffness[3]"),
            line_of(EXAMPLE, "stiffness = [3000", 0)
        );
        assert_eq!(
            at("analyses.frf.sweep[1].values"),
            line_of(EXAMPLE, "values = [\"0.05", 0)
        );
        assert_eq!(
            at("analyses.transient.output_step"),
            line_of(EXAMPLE, "output_step", 0)
        );
        // a field the file does not have falls back to its parent
        assert_eq!(
            at("cabinet.sections.no_such_group"),
            line_of(EXAMPLE, "[cabinet.sections]", 0)
        );
        // columns count characters, 1-based: `front` is indented by nothing
        assert_eq!(m.locate("cabinet.sections.front").unwrap().column, 1);
        assert_eq!(
            m.locate("drum.speed_profile[3]").unwrap().column,
            EXAMPLE
                .lines()
                .nth(line_of(EXAMPLE, "[18, ", 0) - 1)
                .unwrap()
                .find('[')
                .unwrap()
                + 1
        );
    }
}

mod refused {
    use super::*;

    #[test]
    fn toml_syntax_errors() {
        let (t, l) = edit("mass = \"35 kg\"", 0, "mass = \"35 kg");
        refused(&t, l, "", &["TOML syntax error"]);
        // a duplicate key is reported at its second occurrence
        let (t, _) = insert_after("name = \"gasket\"", 0, "radius = 0.1");
        let second = line_of(&t, "radius = \"0.17 m\"", 0);
        refused(&t, second, "", &["TOML syntax error", "duplicate key"]);
        let (t, l) = edit("[tub.markers]", 0, "[tub.markers");
        refused(&t, l, "", &["TOML syntax error"]);
    }

    #[test]
    fn unknown_keys_anywhere_with_the_allowed_ones_and_the_closest() {
        let (t, l) = insert_after("gravity = ", 0, "colour = \"white\"");
        refused(
            &t,
            l,
            "colour",
            &["unknown key `colour`", "cabinet", "analyses"],
        );
        let (t, l) = edit("stiffness = \"7.5 N/mm\"", 1, "stifness = \"7.5 N/mm\"");
        refused(
            &t,
            l,
            "spring[1].stifness",
            &["Did you mean `stiffness`?", "preload"],
        );
        let (t, l) = edit("youngs_modulus", 0, "youngs_modulu = \"206 GPa\"");
        refused(
            &t,
            l,
            "cabinet.material.youngs_modulu",
            &["`youngs_modulus`"],
        );
        let (t, l) = edit("ground = [", 0, "fix = [\"feet\"]");
        refused(&t, l, "cabinet.fix", &["Did you mean `ground`?"]);
        let (t, l) = insert_after("parameter = \"damper.damping\"", 0, "step = 2");
        refused(&t, l, "analyses.frf.sweep[1].step", &["parameter, values"]);
        let (t, l) = insert_after("[analyses.transient]", 0, "enable = false");
        refused(
            &t,
            l,
            "analyses.transient.enable",
            &["Did you mean `enabled`?"],
        );
        let (t, l) = insert_after("[[drum.unbalance]]", 0, "massa = 1");
        refused(&t, l, "drum.unbalance[0].massa", &["Did you mean `mass`?"]);
    }

    #[test]
    fn wrong_types_and_missing_keys() {
        let (t, l) = edit("points = 2000", 0, "points = \"many\"");
        refused(&t, l, "analyses.frf.points", &["wrong type"]);
        let (t, l) = edit("rigid = false", 0, "rigid = 1");
        refused(&t, l, "cabinet.rigid", &["wrong type"]);
        let (t, l) = edit("stiffness = [3000", 0, "stiffness = true");
        refused(&t, l, "bushing[0].stiffness", &["wrong type"]);
        let (t, l) = edit("from = \"tub.hook_left\"", 0, "from = 3");
        refused(&t, l, "spring[0].from", &["tub.MARKER"]);
        // missing: reported at the table's header, naming the key
        let (t, _) = edit("stiffness = \"7.5 N/mm\"", 0, "");
        let header = line_of(&t, "[[spring]]", 0);
        refused(
            &t,
            header,
            "spring[0].stiffness",
            &["required key `stiffness`"],
        );
        let (t, _) = edit("mass = \"35 kg\"", 0, "");
        refused(
            &t,
            line_of(&t, "[tub]", 0),
            "tub.mass",
            &["required key `mass`"],
        );
    }

    #[test]
    fn wrong_or_unknown_units() {
        let (t, l) = edit("stiffness = \"7.5 N/mm\"", 0, "stiffness = \"7.5 mm\"");
        refused(
            &t,
            l,
            "spring[0].stiffness",
            &["stiffness is expected", "N/mm"],
        );
        let (t, l) = edit(
            "damping = \"0.15 N/(mm/s)\"",
            1,
            "damping = \"0.15 N/furlong\"",
        );
        refused(&t, l, "damper[1].damping", &["unknown unit 'furlong'"]);
        let (t, l) = edit("[90, ", 0, "    [90, \"1200 N\"],");
        refused(&t, l, "drum.speed_profile[9][1]", &["rotational speed"]);
        let (t, l) = edit("gravity = ", 0, "gravity = \"9.81 m/s\"");
        refused(&t, l, "gravity", &["acceleration", "m/s^2"]);
        let (t, l) = edit(
            "stiffness = [3000",
            0,
            "stiffness = [3000, 1500, 1500, \"20 N/m\", 20, 20]",
        );
        refused(&t, l, "bushing[0].stiffness[3]", &["rotational stiffness"]);
    }

    #[test]
    fn out_of_range_values() {
        let (t, l) = edit("stiffness = \"7.5 N/mm\"", 0, "stiffness = \"-7.5 N/mm\"");
        refused(&t, l, "spring[0].stiffness", &["must be > 0"]);
        let (t, l) = edit("damping = \"0.15 N/(mm/s)\"", 0, "damping = 0");
        refused(&t, l, "damper[0].damping", &["must be > 0"]);
        let (t, l) = edit("mass = \"35 kg\"", 0, "mass = 0");
        refused(&t, l, "tub.mass", &["must be > 0"]);
        let (t, l) = edit("mass = \"6 kg\"", 0, "mass = nan");
        refused(&t, l, "drum.mass", &["finite"]);
        let (t, l) = edit("radius = \"235 mm\"", 0, "radius = \"-235 mm\"");
        refused(&t, l, "drum.unbalance[0].radius", &["must be > 0"]);
        let (t, l) = edit("inertia = [1.1, 0.9, 0.9]", 0, "inertia = [1.1, -0.9, 0.9]");
        refused(&t, l, "tub.inertia", &["positive definite"]);
        let (t, l) = edit(
            "inertia = [1.1, 0.9, 0.9]",
            0,
            "inertia = [1.0, 1.0, 1.0, 2.0, 0, 0]",
        );
        refused(&t, l, "tub.inertia", &["positive definite"]);
        let (t, l) = edit("radius = \"0.17 m\"", 0, "radius = \"0 mm\"");
        refused(&t, l, "cabinet.interface[4].radius", &["must be > 0"]);
        let (t, l) = edit("axial_inertia", 0, "axial_inertia = inf");
        refused(&t, l, "drum.axial_inertia", &["finite"]);
        let (t, l) = edit("poisson_ratio", 0, "poisson_ratio = 0.5");
        refused(&t, l, "cabinet.material.poisson_ratio", &["(-1, 0.5)"]);
        let (t, l) = edit("stiffness = [3000", 0, "stiffness = [0, 0, 0, 0, 0, 0]");
        refused(&t, l, "bushing[0].stiffness", &["at least one"]);
        let (t, l) = edit("damping = [20", 0, "damping = [20, 20, -20, 0.2, 0.2, 0.2]");
        refused(&t, l, "bushing[0].damping[2]", &[">= 0"]);
    }

    #[test]
    fn speed_profiles_that_go_back_in_time_or_backwards() {
        let (t, l) = edit("[18, ", 0, "    [12, \"93 rpm\"],");
        refused(
            &t,
            l,
            "drum.speed_profile[3]",
            &["goes back in time", "t = 12 s", "t = 15 s"],
        );
        let (t, l) = edit("[15, ", 0, "    [3, \"50 rpm\"],");
        refused(&t, l, "drum.speed_profile[2]", &["goes back in time"]);
        let (t, l) = edit("[45, ", 0, "    [45, \"-400 rpm\"],");
        refused(&t, l, "drum.speed_profile[5]", &["negative drum speed"]);
        let (t, l) = edit("[45, ", 0, "    [45],");
        refused(&t, l, "drum.speed_profile[5]", &["[time, speed]"]);
        let start = EXAMPLE.find("speed_profile = [").unwrap();
        let end = start + EXAMPLE[start..].find("\n]\n").unwrap() + 2;
        let t = format!(
            "{}speed_profile = [[0, 0]]{}",
            &EXAMPLE[..start],
            &EXAMPLE[end..]
        );
        let l = line_of(&t, "speed_profile = ", 0);
        refused(&t, l, "drum.speed_profile", &["at least 2 points"]);
        let t = format!(
            "{}speed_profile = {{ time = [0, 10, 5], speed = [0, \"1200 rpm\", \"1200 rpm\"] }}{}",
            &EXAMPLE[..start],
            &EXAMPLE[end..]
        );
        refused(&t, l, "drum.speed_profile.time[2]", &["goes back in time"]);
        let t = format!(
            "{}speed_profile = {{ time = [0, 10], speeds = [0, 1] }}{}",
            &EXAMPLE[..start],
            &EXAMPLE[end..]
        );
        refused(
            &t,
            l,
            "drum.speed_profile.speeds",
            &["Did you mean `speed`?"],
        );
    }

    #[test]
    fn endpoints_that_do_not_parse_or_do_not_exist() {
        let (t, l) = edit("from = \"tub.hook_left\"", 0, "from = \"tub.hook_lft\"");
        refused(
            &t,
            l,
            "spring[0].from",
            &[
                "no tub marker named 'hook_lft'",
                "Did you mean \"tub.hook_left\"?",
            ],
        );
        let (t, l) = edit(
            "to = \"cabinet.damper_bottom_right\"",
            0,
            "to = \"cabinet.damper_bottom\"",
        );
        refused(
            &t,
            l,
            "damper[1].to",
            &["no cabinet interface point", "damper_bottom_left"],
        );
        let (t, l) = edit("to = \"cabinet.gasket\"", 0, "to = \"drum.front\"");
        refused(
            &t,
            l,
            "bushing[0].to",
            &["cannot read the endpoint", "\"ground\""],
        );
        let (t, l) = edit("to = \"cabinet.spring_top_left\"", 0, "to = \"ground\"");
        refused(
            &t,
            l,
            "spring[0].to",
            &["needs a position", "at = [x, y, z]"],
        );
        let (t, l) = edit(
            "to = \"cabinet.spring_top_left\"",
            0,
            "to = [0.0, \"810 mm\"]",
        );
        refused(&t, l, "spring[0].to", &["3 components"]);
        let (t, l) = insert_after(
            "to = \"cabinet.spring_top_left\"",
            0,
            "at = [0, 0.81, -0.3]",
        );
        refused(
            &t,
            l,
            "spring[0].at",
            &["neither from nor to is \"ground\""],
        );
        let (t, l) = edit(
            "to = \"cabinet.spring_top_left\"",
            0,
            "to = \"tub.hook_left\"",
        );
        refused(&t, l, "spring[0].to", &["same point"]);
    }

    #[test]
    fn duplicate_names() {
        let (t, l) = edit("name = \"spring_right\"", 0, "name = \"spring_left\"");
        refused(&t, l, "spring[1].name", &["duplicate", "spring_left"]);
        let (t, l) = edit("name = \"gasket\"", 1, "name = \"damper_left\"");
        refused(&t, l, "bushing[0].name", &["duplicate"]);
        let (t, l) = edit(
            "name = \"spring_top_right\"",
            0,
            "name = \"spring_top_left\"",
        );
        refused(
            &t,
            l,
            "cabinet.interface[1].name",
            &["duplicate interface point"],
        );
    }

    #[test]
    fn interface_points_need_exactly_one_location() {
        let (t, l) = insert_after(
            "position = [0.0, 0.81, 0.2975]",
            0,
            "group = \"spring_top_right\"",
        );
        refused(
            &t,
            l,
            "cabinet.interface[1].group",
            &["both group and position"],
        );
        let (t, _) = edit("position = [0.0, 0.81, 0.2975]", 0, "");
        let at = line_of(&t, "radius = ", 1);
        let t: String = t
            .lines()
            .enumerate()
            .filter(|(i, _)| i + 1 != at)
            .map(|(_, l)| format!("{l}\n"))
            .collect();
        let header = line_of(&t, "[[cabinet.interface]]", 1);
        refused(
            &t,
            header,
            "cabinet.interface[1]",
            &["needs group", "position"],
        );
        let (t, l) = edit(
            "position = [0.0, 0.81, 0.2975]",
            0,
            "group = \"spring_top_right\"",
        );
        refused(
            &t,
            l + 1,
            "cabinet.interface[1].radius",
            &["only used with position"],
        );
        let (t, l) = edit("inertia = \"1e-6 kg m^2\"", 0, "inertia = [1e-6, 1e-6]");
        refused(&t, l, "cabinet.interface[0].inertia", &["[Ixx, Iyy, Izz]"]);
    }

    #[test]
    fn exclusive_choices() {
        let (t, l) = insert_after("mesh = ", 0, "reduced_body = \"cabinet.dvb\"");
        refused(&t, l, "cabinet.reduced_body", &["not both"]);
        let (t, _) = edit("mesh = ", 0, "");
        refused(
            &t,
            line_of(&t, "[cabinet]", 0),
            "cabinet",
            &["mesh =", "reduced_body ="],
        );
        let (t, l) = edit("mesh = ", 0, "reduced_body = \"cabinet.dvb\"");
        let e = refused(
            &t,
            line_of(&t, "ground = ", 0),
            "cabinet.ground",
            &["only used with cabinet.mesh"],
        );
        assert_ne!(e.location.unwrap().line, l);
        let (t, l) = insert_after("modes = 20", 0, "cutoff = \"300 Hz\"");
        refused(&t, l, "cabinet.cutoff", &["not both"]);
        let (t, l) = insert_after("preload = \"248 N\"", 1, "free_length = \"120 mm\"");
        refused(&t, l, "spring[1].free_length", &["not both"]);
        let (t, l) = edit(
            "preload = \"248 N\"",
            0,
            "free_length = \"12 cm\"\npreload = \"248 N\"",
        );
        refused(&t, l + 1, "spring[0].preload", &["not both"]);
        let (t, l) = insert_after("damping = \"0.15 N/(mm/s)\"", 1, "friction = \"40 N\"");
        refused(
            &t,
            l,
            "damper[1].friction",
            &["only used with type = \"friction\""],
        );
        let (t, l) = edit("type = \"viscous\"", 0, "type = \"hydraulic\"");
        refused(&t, l, "damper[0].type", &["unknown damper type"]);
        let (t, l) = edit("interpolation = ", 0, "interpolation = \"cubik\"");
        refused(&t, l, "drum.interpolation", &["Did you mean \"cubic\"?"]);
        let (t, l) = edit("modes = 20", 0, "modes = 0");
        refused(&t, l, "cabinet.modes", &["at least 1"]);
        let (t, l) = edit("damping = \"adams\"", 0, "damping = \"lots\"");
        refused(&t, l, "cabinet.damping", &["\"adams\""]);
    }

    #[test]
    fn analyses_settings() {
        let (t, l) = edit(
            "parameter = \"spring.stiffness\"",
            0,
            "parameter = \"spring.stifness\"",
        );
        refused(
            &t,
            l,
            "analyses.frf.sweep[0].parameter",
            &["Did you mean \"spring.stiffness\"?"],
        );
        let (t, l) = edit("values = [\"5 N/mm\"", 0, "values = []");
        refused(&t, l, "analyses.frf.sweep[0].values", &["no values"]);
        let (t, l) = edit(
            "values = [\"5 N/mm\"",
            0,
            "values = [\"5 N/mm\", \"0.1 N/(mm/s)\"]",
        );
        refused(
            &t,
            l,
            "analyses.frf.sweep[0].values[1]",
            &["stiffness is expected"],
        );
        let (t, l) = edit("band = ", 0, "band = [\"20 Hz\", \"0.01 Hz\"]");
        refused(&t, l, "analyses.frf.band", &["0 < f_min < f_max"]);
        let (t, l) = edit("band = ", 0, "band = [0, 20]");
        refused(&t, l, "analyses.frf.band", &["0 < f_min < f_max"]);
        let (t, l) = edit("points = 2000", 0, "points = 1");
        refused(&t, l, "analyses.frf.points", &["at least 2"]);
        let (t, l) = edit("output_step", 0, "output_step = \"-1 ms\"");
        refused(&t, l, "analyses.transient.output_step", &["must be > 0"]);
    }
}

mod defaults {
    use super::*;

    const MINIMAL: &str = r#"
[cabinet]
mesh = "cab.msh"

[[cabinet.interface]]
name = "top"
position = [0, 0.8, 0]

[tub]
mass = 30
centre_of_mass = [0, 0.5, 0]
inertia = [1, 1, 1, 0.1, 0, 0]
markers = { hook = [0, 0.7, 0] }

[drum]
centre = [0, 0.5, 0]
mass = 5
axial_inertia = 0.3
transverse_inertia = 0.2
speed_profile = { time = [0, "1 min"], speed = [0, "1200 rpm"] }

[[spring]]
from = "tub.hook"
to = "cabinet.top"
stiffness = 7500

[[spring]]
from = "tub.hook"
to = "ground"
at = [0, 1.0, 0]
stiffness = "1 kN/m"

[[damper]]
from = "tub.hook"
to = [0, 0, 0]
type = "friction"
friction = "40 N"

[[bushing]]
from = "tub.hook"
to = "cabinet.top"
stiffness = ["1 N/mm", 0, 0, "20 N m/rad", "0.1 N m/deg", "5 N m"]
damping = [0, 0, 0, "0.2 N m s/rad", 0, 0]
"#;

    #[test]
    fn everything_left_out_takes_its_documented_default() {
        let m = Machine::from_toml(MINIMAL, Path::new("/data/washers/w1.toml")).unwrap();
        assert_eq!(m.name, "w1");
        assert_eq!(m.gravity, 9.80665);
        let CabinetSource::Mesh(c) = &m.cabinet.source else {
            panic!()
        };
        assert_eq!(c.mesh, Path::new("/data/washers/cab.msh"));
        assert_eq!(c.material, fem::element::Material::steel_reference());
        assert_eq!(c.default_thickness, 0.7e-3);
        assert!(c.sections.is_empty() && c.point_masses.is_empty());
        assert_eq!(c.ground, vec![fem::constraint::Fix::parse("feet").unwrap()]);
        assert_eq!(c.modes, ModeSelection::Count(20));
        assert_eq!(c.damping, Damping::Adams);
        assert!(!c.lumped_mass && c.stress_modes && !m.cabinet.rigid);
        assert_eq!(
            m.cabinet.interface[0].location,
            Some(InterfaceLocation::Spider {
                position: [0.0, 0.8, 0.0],
                radius: 0.03
            })
        );
        assert!(m.cabinet.interface[0].mass.is_none());
        assert_eq!(m.tub.inertia[(0, 1)], 0.1);
        assert_eq!(m.tub.inertia[(1, 0)], 0.1);
        assert_eq!(m.drum.axis, nalgebra::Vector3::x());
        assert_eq!(m.drum.interpolation, Interpolation::MonotoneCubic);
        assert_eq!(m.drum.profile[1].0, 60.0);
        assert_eq!(
            m.drum.unbalance,
            vec![UnbalanceSpec {
                mass: 0.3,
                radius: 0.235,
                axial: 0.0,
                phase: 0.0
            }]
        );
        let names: Vec<&str> = m.springs.iter().map(|s| s.name.as_str()).collect();
        assert_eq!(names, ["spring_1", "spring_2"]);
        assert_eq!(m.springs[0].length, SpringLengthSpec::Preload(0.0));
        assert_eq!(
            m.springs[1].to,
            Endpoint::Ground(nalgebra::Vector3::new(0.0, 1.0, 0.0))
        );
        assert_eq!(m.springs[1].stiffness, 1000.0);
        assert_eq!(m.dampers[0].name, "damper_1");
        assert_eq!(
            m.dampers[0].to,
            Endpoint::Ground(nalgebra::Vector3::zeros())
        );
        assert_eq!(
            m.dampers[0].law,
            DamperLaw::Friction {
                friction: 40.0,
                velocity_scale: 2e-3,
                damping: 0.0
            }
        );
        let b = &m.bushings[0];
        assert_eq!(b.name, "bushing_1");
        assert!(close(b.stiffness[0], 1e3));
        assert!(close(b.stiffness[3], 20.0));
        assert!(
            close(b.stiffness[4], 0.1 * 180.0 / PI),
            "N m/deg -> N m/rad"
        );
        assert!(close(b.stiffness[5], 5.0), "N m taken per radian");
        assert!(close(b.damping[3], 0.2));
        let a = &m.analyses;
        assert_eq!(
            a.modes,
            Some(ModesAnalysis {
                max_frequency_hz: 200.0
            })
        );
        let f = a.frf.as_ref().unwrap();
        assert_eq!(
            (f.band_hz, f.points, f.spin_gyroscopics),
            ((0.01, 20.0), 2000, true)
        );
        assert_eq!(
            f.sweeps,
            vec![
                Sweep {
                    parameter: SweepParameter::SpringStiffness,
                    values: vec![5e3, 7.5e3, 10e3]
                },
                Sweep {
                    parameter: SweepParameter::DamperDamping,
                    values: vec![50.0, 150.0, 250.0]
                }
            ]
        );
        assert_eq!(
            a.transient,
            Some(TransientAnalysis {
                duration: None,
                output_step: 0.01,
                points_per_period: 25.0,
                max_frequency_hz: 20.0
            })
        );
        assert!(a.rigid_comparison && a.shapes_vtk);
    }

    #[test]
    fn switches_and_empty_lists() {
        let text = MINIMAL.replace(
            "transverse_inertia = 0.2",
            "transverse_inertia = 0.2\nunbalance = []",
        ) + "\n[analyses]\nshapes = false\nrigid_comparison = false\n[analyses.modes]\nenabled = false\n[analyses.frf]\nsweep = []\n[analyses.transient]\nenabled = false\n";
        let text = text.replace(
            "friction = \"40 N\"",
            "friction = \"40 N\"\nvelocity_scale = \"5 mm/s\"\ndamping = \"0.1 N/(mm/s)\"",
        );
        let m = Machine::from_toml(&text, Path::new("m.toml")).unwrap();
        assert_eq!(
            m.dampers[0].law,
            DamperLaw::Friction {
                friction: 40.0,
                velocity_scale: 5e-3,
                damping: 100.0
            }
        );
        assert!(m.drum.unbalance.is_empty());
        assert!(m.analyses.modes.is_none() && m.analyses.transient.is_none());
        assert!(m.analyses.frf.as_ref().unwrap().sweeps.is_empty());
        assert!(!m.analyses.shapes_vtk && !m.analyses.rigid_comparison);
    }

    #[test]
    fn the_study_tables_left_out_or_empty_take_their_defaults() {
        let m = Machine::from_toml(MINIMAL, Path::new("m.toml")).unwrap();
        let a = &m.analyses;
        assert_eq!(
            a.hot_spots,
            Some(HotSpotsAnalysis {
                count: 15,
                separation: 0.05,
                verify: true
            })
        );
        // DV1 from the first spring; no DV2: the only damper is friction without a viscous
        // part
        assert_eq!(
            a.design_variables,
            vec![DesignVariableSpec {
                name: "DV1".into(),
                parameter: DesignParameter::SpringStiffness,
                nominal: 7500.0,
                lower: 3750.0,
                upper: 11250.0
            }]
        );
        assert!(a.design_study.is_none() && a.doe.is_none() && a.optimisation.is_none());
        let text = MINIMAL.to_string()
            + "\n[analyses.hot_spots]\nenabled = false\n[analyses.design_study]\n[analyses.doe]\n[analyses.optimisation]\n[[analyses.design_variable]]\nparameter = \"tub.mass\"\n";
        let m = Machine::from_toml(&text, Path::new("m.toml")).unwrap();
        let a = &m.analyses;
        assert_eq!(a.hot_spots, None);
        assert_eq!(
            a.design_study,
            Some(DesignStudyAnalysis {
                levels: 5,
                half_step_check: true
            })
        );
        assert_eq!(
            a.doe,
            Some(DoeAnalysis {
                plan: DoePlan::FullFactorial { levels: 3 }
            })
        );
        assert_eq!(
            a.optimisation,
            Some(OptimisationAnalysis {
                goal: OptimisationGoal::WeightedSum { weights: [1.0; 4] },
                max_evaluations: 60
            })
        );
        assert_eq!(
            a.design_variables,
            vec![DesignVariableSpec {
                name: "DV1".into(),
                parameter: DesignParameter::TubMass,
                nominal: 30.0,
                lower: 15.0,
                upper: 45.0
            }]
        );
    }

    #[test]
    fn a_design_variable_the_machine_does_not_have_is_refused() {
        let at = |t: &str, p: &str| t.lines().position(|l| l.starts_with(p)).expect("the line") + 1;
        let check = |text: &str, words: &[&str]| {
            let e = Machine::from_toml(text, Path::new("m.toml")).unwrap_err();
            let shown = e.to_string();
            assert_eq!(
                e.location.map(|l| l.line),
                Some(at(text, "parameter = ")),
                "{shown}"
            );
            assert_eq!(
                e.field.as_deref(),
                Some("analyses.design_variable[0].parameter")
            );
            for w in words {
                assert!(shown.contains(w), "{w:?}: {shown}");
            }
        };
        // only a friction damper without a viscous part
        let text = MINIMAL.to_string()
            + "\n[[analyses.design_variable]]\nparameter = \"damper.damping\"\n";
        check(&text, &["no damper with a viscous coefficient"]);
        // no unbalance
        let text = MINIMAL.replace(
            "transverse_inertia = 0.2",
            "transverse_inertia = 0.2\nunbalance = []",
        ) + "\n[[analyses.design_variable]]\nparameter = \"unbalance.mass\"\n";
        check(&text, &["no unbalance"]);
        // a friction damper with a viscous part has one
        let text = MINIMAL.replace("friction = \"40 N\"", "friction = \"40 N\"\ndamping = 80")
            + "\n[[analyses.design_variable]]\nparameter = \"damper.damping\"\nupper = \"200 %\"\n";
        let m = Machine::from_toml(&text, Path::new("m.toml")).unwrap();
        let v = &m.analyses.design_variables[0];
        assert_eq!((v.nominal, v.lower, v.upper), (80.0, 40.0, 160.0));
        // no design variable at all, and a study switched on
        let text = MINIMAL.to_string() + "\n[analyses]\ndesign_variable = []\n[analyses.doe]\n";
        let e = Machine::from_toml(&text, Path::new("m.toml")).unwrap_err();
        assert_eq!(e.field.as_deref(), Some("analyses.doe"));
        assert_eq!(
            e.location.map(|l| l.line),
            Some(at(&text, "[analyses.doe]"))
        );
        assert!(e.message.contains("at least one design variable"), "{e}");
        // ... which is fine with the study off
        let text = text.replace("[analyses.doe]\n", "[analyses.doe]\nenabled = false\n");
        let m = Machine::from_toml(&text, Path::new("m.toml")).unwrap();
        assert!(m.analyses.design_variables.is_empty() && m.analyses.doe.is_none());
    }

    #[test]
    fn a_reduced_body_may_leave_interface_locations_to_the_file() {
        let text = MINIMAL
            .replace("mesh = \"cab.msh\"", "reduced_body = \"cab.dvb\"")
            .replace("position = [0, 0.8, 0]\n", "");
        let m = Machine::from_toml(&text, Path::new("dir/m.toml")).unwrap();
        match &m.cabinet.source {
            CabinetSource::Reduced { path } => assert_eq!(path, Path::new("dir/cab.dvb")),
            other => panic!("{other:?}"),
        }
        assert_eq!(m.cabinet.interface[0].location, None);
        // the same file with a mesh needs the location
        let text = text.replace("reduced_body = \"cab.dvb\"", "mesh = \"cab.msh\"");
        let e = Machine::from_toml(&text, Path::new("m.toml")).unwrap_err();
        assert_eq!(e.field.as_deref(), Some("cabinet.interface[0]"));
    }
}

mod coverage {
    use super::*;

    /// The keys serde allows in a table, read back from the unknown-key message.
    fn allowed_in(text: &str) -> Vec<String> {
        let e = parse(text).expect_err("the probe key is refused");
        let m = e.message;
        let list = m
            .split("the keys allowed here are: ")
            .nth(1)
            .unwrap_or_else(|| panic!("{m}"));
        let list = list.split(". ").next().unwrap();
        list.split(", ").map(str::to_string).collect()
    }

    /// Whether the example documents `key`: as `key = ...` (maybe commented out), as a
    /// table header, or named in backticks in a comment.
    fn documented(key: &str) -> bool {
        EXAMPLE.lines().any(|l| {
            let t = l.trim_start().trim_start_matches('#').trim_start();
            t.starts_with(&format!("{key} ="))
                || t.contains(&format!("`{key}`"))
                || t.contains(&format!("`{key} ="))
                || t.contains(&format!(".{key}]"))
                || t.contains(&format!("[{key}]"))
        })
    }

    #[test]
    fn the_example_documents_every_key_of_every_table() {
        let probe = "zz_probe = 1";
        let with_point_mass = EXAMPLE
            .replace("# [[cabinet.point_mass]]", "[[cabinet.point_mass]]")
            .replace("# group = \"door_ring\"", "group = \"door_ring\"")
            .replace("# mass = \"0.5 kg\"", "mass = \"0.5 kg\"");
        let mut tables = 0;
        for header in [
            "name = \"drum-washer\"",
            "[cabinet]",
            "[cabinet.material]",
            "[[cabinet.interface]]",
            "[tub]",
            "[drum]",
            "[[drum.unbalance]]",
            "[[spring]]",
            "[[damper]]",
            "[[bushing]]",
            "[analyses]",
            "[analyses.modes]",
            "[analyses.frf]",
            "[[analyses.frf.sweep]]",
            "[analyses.transient]",
            "[analyses.hot_spots]",
            "[[analyses.design_variable]]",
            "[analyses.design_study]",
            "[analyses.doe]",
            "[analyses.optimisation]",
        ] {
            let (text, _) = insert_after(header, 0, probe);
            for key in allowed_in(&text) {
                assert!(
                    documented(&key),
                    "`{key}` (after {header}) is not documented"
                );
            }
            tables += 1;
        }
        let at = line_of(&with_point_mass, "mass = \"0.5 kg\"", 0);
        let mut lines: Vec<&str> = with_point_mass.lines().collect();
        lines.insert(at, probe);
        let keys = allowed_in(&lines.join("\n"));
        assert_eq!(keys, ["group", "mass", "inertia"]);
        assert!(keys.iter().all(|k| documented(k)));
        assert_eq!(tables, 20);
        // the keys of the inline table `limits`
        let (text, _) = edit("goal = \"weighted_sum\"", 0, "goal = \"constrained\"");
        let text = text
            .replace("weights = [1, 1, 1, 1]", "objective = \"ob3\"")
            .replace(
                "max_evaluations = 60",
                "max_evaluations = 60\nlimits = { zz_probe = 1 }",
            );
        let keys = allowed_in(&text);
        assert_eq!(keys, ["ob1", "ob2", "ob3", "ob4"]);
        for k in keys {
            assert!(EXAMPLE.contains(&format!("`{k}`")), "{k}");
        }
    }

    #[test]
    fn every_key_line_of_the_example_has_a_span() {
        let m = parse(EXAMPLE).unwrap();
        let lines: std::collections::BTreeSet<usize> =
            m.spans.iter().map(|(_, l)| l.line).collect();
        let mut checked = 0;
        for (i, l) in EXAMPLE.lines().enumerate() {
            let t = l.trim_start();
            if t.is_empty() || t.starts_with('#') || t.starts_with(']') {
                continue;
            }
            assert!(
                lines.contains(&(i + 1)),
                "line {}: {l:?} has no recorded key",
                i + 1
            );
            checked += 1;
        }
        assert!(checked > 100, "{checked}");
        // and the recorded paths are the dotted ones
        assert!(
            m.spans
                .iter()
                .any(|(f, _)| f == "analyses.frf.sweep[1].values[2]")
        );
        assert!(m.spans.len() > 200, "{}", m.spans.len());
    }
}

/// Issue 7: hot spots, design variables and the design-study analyses.
mod studies {
    use super::*;

    /// The example with every `enabled = false` (the three study tables) switched on.
    fn all_enabled(text: &str) -> String {
        text.replace("enabled = false", "enabled = true")
    }

    #[test]
    fn the_example_gives_the_reference_study_bounds() {
        let m = parse(EXAMPLE).unwrap();
        let a = &m.analyses;
        assert_eq!(
            a.hot_spots,
            Some(HotSpotsAnalysis {
                count: 15,
                separation: 0.05,
                verify: true
            })
        );
        let dv = &a.design_variables;
        assert_eq!(dv.len(), 2);
        assert_eq!(
            (dv[0].name.as_str(), dv[0].parameter),
            ("DV1", DesignParameter::SpringStiffness)
        );
        // 3.75 N/mm = 3.75 N / 1e-3 m; the reference study's Table 3: 7.5 N/mm +-50 %
        assert!(close(dv[0].nominal, 7500.0), "{}", dv[0].nominal);
        assert!(close(dv[0].lower, 3750.0), "{}", dv[0].lower);
        assert!(close(dv[0].upper, 11250.0), "{}", dv[0].upper);
        assert_eq!(
            (dv[1].name.as_str(), dv[1].parameter),
            ("DV2", DesignParameter::DamperDamping)
        );
        // 0.075 N/(mm/s) = 0.075 N / (1e-3 m/s); Table 4: 0.15 N/(mm/s) +-50 %
        assert!(close(dv[1].nominal, 150.0), "{}", dv[1].nominal);
        assert!(close(dv[1].lower, 75.0), "{}", dv[1].lower);
        assert!(close(dv[1].upper, 225.0), "{}", dv[1].upper);
        // the same as the defaults the file would get without the tables
        let defaults: Vec<(f64, f64, f64)> = dv
            .iter()
            .map(|v| (v.nominal, 0.5 * v.nominal, 1.5 * v.nominal))
            .collect();
        for (v, (n, lo, hi)) in dv.iter().zip(defaults) {
            assert!(close(v.nominal, n) && close(v.lower, lo) && close(v.upper, hi));
        }
        // off in the default run
        assert!(a.design_study.is_none() && a.doe.is_none() && a.optimisation.is_none());
    }

    #[test]
    fn switched_on_the_example_studies_take_their_settings() {
        let m = parse(&all_enabled(EXAMPLE)).unwrap();
        let a = &m.analyses;
        assert_eq!(
            a.design_study,
            Some(DesignStudyAnalysis {
                levels: 5,
                half_step_check: true
            })
        );
        assert_eq!(
            a.doe,
            Some(DoeAnalysis {
                plan: DoePlan::FullFactorial { levels: 3 }
            })
        );
        assert_eq!(
            a.optimisation,
            Some(OptimisationAnalysis {
                goal: OptimisationGoal::WeightedSum { weights: [1.0; 4] },
                max_evaluations: 60
            })
        );
        let r = m.check_report();
        for w in [
            "design study (5 levels)",
            "doe (full factorial, 3 levels)",
            "optimisation (weighted sum, at most 60 evaluations)",
        ] {
            assert!(r.contains(w), "{w:?} in\n{r}");
        }
        // hot spots switched off
        let t = EXAMPLE.replacen(
            "[analyses.hot_spots]\nenabled = true",
            "[analyses.hot_spots]\nenabled = false",
            1,
        );
        assert_ne!(t, EXAMPLE);
        assert_eq!(parse(&t).unwrap().analyses.hot_spots, None);
    }

    #[test]
    fn tables_can_be_forced_on_for_couple_run_only() {
        let tables = ["design_study", "doe", "optimisation"];
        // the example's own settings, not the defaults: change them to tell them apart
        let t = EXAMPLE
            .replace("levels = 5", "levels = 7")
            .replace("weights = [1, 1, 1, 1]", "weights = [2, 0, 1, 1]");
        let m = Machine::from_toml_enabling(&t, Path::new("m.toml"), &tables).unwrap();
        let a = &m.analyses;
        assert_eq!(a.design_study.map(|d| d.levels), Some(7));
        assert_eq!(
            a.doe,
            Some(DoeAnalysis {
                plan: DoePlan::FullFactorial { levels: 3 }
            })
        );
        assert_eq!(
            a.optimisation.as_ref().map(|o| o.goal.clone()),
            Some(OptimisationGoal::WeightedSum {
                weights: [2.0, 0.0, 1.0, 1.0]
            })
        );
        // without forcing, the same file keeps them off; a table left out stays absent
        let m = Machine::from_toml(&t, Path::new("m.toml")).unwrap();
        assert!(m.analyses.design_study.is_none() && m.analyses.doe.is_none());
        let m = Machine::load_enabling(&example_path(), &["doe"]).unwrap();
        assert!(m.analyses.doe.is_some() && m.analyses.design_study.is_none());
        let t = EXAMPLE.replace(
            "[analyses.transient]\nenabled = true",
            "[analyses.transient]\nenabled = false",
        );
        assert_ne!(t, EXAMPLE);
        let m = Machine::from_toml_enabling(&t, Path::new("m.toml"), &["transient"]).unwrap();
        assert!(m.analyses.transient.is_some());
    }

    #[test]
    fn percentages_resolve_against_the_nominal_value() {
        let t = EXAMPLE
            .replace("lower = \"3.75 N/mm\"", "lower = \"50 %\"")
            .replace("upper = \"11.25 N/mm\"", "upper = \"150%\"")
            .replace("lower = \"0.075 N/(mm/s)\"", "lower = \"40 %\"")
            .replace("upper = \"0.225 N/(mm/s)\"", "upper = 200");
        let dv = parse(&t).unwrap().analyses.design_variables;
        assert!(close(dv[0].lower, 0.5 * 7500.0) && close(dv[0].upper, 1.5 * 7500.0));
        assert!(close(dv[1].lower, 0.4 * 150.0), "{}", dv[1].lower);
        assert!(close(dv[1].upper, 200.0), "a bare number is SI");
        // tub and unbalance masses, with the default bounds and a percentage
        let t = EXAMPLE
            .replace(
                "name = \"DV1\"\nparameter = \"spring.stiffness\"",
                "parameter = \"tub.mass\"",
            )
            .replace("lower = \"3.75 N/mm\"", "lower = \"80 %\"")
            .replace("upper = \"11.25 N/mm\"", "upper = \"40 kg\"")
            .replace(
                "name = \"DV2\"\nparameter = \"damper.damping\"",
                "name = \"mu\"\nparameter = \"unbalance.mass\"",
            )
            .replace("lower = \"0.075 N/(mm/s)\"", "")
            .replace("upper = \"0.225 N/(mm/s)\"", "");
        let dv = parse(&t).unwrap().analyses.design_variables;
        assert_eq!(dv[0].parameter, DesignParameter::TubMass);
        assert!(close(dv[0].nominal, 35.0) && close(dv[0].lower, 0.8 * 35.0));
        assert!(close(dv[0].upper, 40.0));
        assert_eq!(dv[0].name, "DV1", "default name by position");
        assert_eq!(dv[1].name, "mu");
        assert_eq!(dv[1].parameter, DesignParameter::UnbalanceMass);
        assert!(close(dv[1].nominal, 0.3));
        assert!(close(dv[1].lower, 0.5 * 0.3) && close(dv[1].upper, 1.5 * 0.3));
    }

    #[test]
    fn bad_hot_spot_settings() {
        let (t, l) = edit("count = 15", 0, "count = 0");
        refused(&t, l, "analyses.hot_spots.count", &["at least 1"]);
        let (t, l) = edit("count = 15", 0, "count = -3");
        refused(
            &t,
            l,
            "analyses.hot_spots.count",
            &["wrong type", "whole number"],
        );
        let (t, l) = edit("separation = \"50 mm\"", 0, "separation = \"-5 mm\"");
        refused(&t, l, "analyses.hot_spots.separation", &["must be >= 0"]);
        let (t, l) = edit("separation = \"50 mm\"", 0, "separation = \"50 N\"");
        refused(
            &t,
            l,
            "analyses.hot_spots.separation",
            &["length is expected"],
        );
        let (t, l) = edit("count = 15", 0, "counts = 15");
        refused(
            &t,
            l,
            "analyses.hot_spots.counts",
            &["Did you mean `count`?"],
        );
        // checked even when switched off
        let t = EXAMPLE
            .replacen(
                "[analyses.hot_spots]\nenabled = true",
                "[analyses.hot_spots]\nenabled = false",
                1,
            )
            .replace("count = 15", "count = 0");
        refused(
            &t,
            line_of(&t, "count = 0", 0),
            "analyses.hot_spots.count",
            &["at least 1"],
        );
    }

    #[test]
    fn bad_design_variables() {
        let f0 = "analyses.design_variable[0]";
        let f1 = "analyses.design_variable[1]";
        let (t, l) = edit(
            "parameter = \"spring.stiffness\"",
            1,
            "parameter = \"spring.stifness\"",
        );
        refused(
            &t,
            l,
            &format!("{f0}.parameter"),
            &[
                "unknown design parameter",
                "Did you mean \"spring.stiffness\"?",
            ],
        );
        let (t, l) = edit(
            "parameter = \"spring.stiffness\"",
            1,
            "parameter = \"drum.mass\"",
        );
        refused(
            &t,
            l,
            &format!("{f0}.parameter"),
            &["\"spring.stiffness\", \"damper.damping\", \"unbalance.mass\", \"tub.mass\""],
        );
        let (t, l) = edit(
            "parameter = \"damper.damping\"",
            1,
            "parameter = \"spring.stiffness\"",
        );
        refused(
            &t,
            l,
            &format!("{f1}.parameter"),
            &["already design variable DV1"],
        );
        let (t, l) = edit("name = \"DV2\"", 0, "name = \"DV1\"");
        refused(
            &t,
            l,
            &format!("{f1}.name"),
            &["duplicate design variable name 'DV1'"],
        );
        // a default name taken by an explicit one: at the table
        let (t, _) = edit("name = \"DV1\"", 0, "name = \"DV2\"");
        let t = t.replace(
            "name = \"DV2\"\nparameter = \"damper.damping\"",
            "parameter = \"damper.damping\"",
        );
        refused(
            &t,
            line_of(&t, "[[analyses.design_variable]]", 1),
            f1,
            &["duplicate", "'DV2'"],
        );
        let (t, l) = edit("lower = \"3.75 N/mm\"", 0, "lower = \"8 N/mm\"");
        refused(
            &t,
            l,
            &format!("{f0}.lower"),
            &["0 < lower < nominal < upper", "7500 N/m", "not below"],
        );
        let (t, l) = edit("upper = \"11.25 N/mm\"", 0, "upper = \"7 N/mm\"");
        refused(
            &t,
            l,
            &format!("{f0}.upper"),
            &["0 < lower < nominal < upper", "not above"],
        );
        let (t, l) = edit("upper = \"11.25 N/mm\"", 0, "upper = \"100 %\"");
        refused(&t, l, &format!("{f0}.upper"), &["not above"]);
        let (t, l) = edit("lower = \"3.75 N/mm\"", 0, "lower = \"0 %\"");
        refused(&t, l, &format!("{f0}.lower"), &["got lower = 0"]);
        let (t, l) = edit("lower = \"3.75 N/mm\"", 0, "lower = -1");
        refused(&t, l, &format!("{f0}.lower"), &["0 < lower"]);
        let (t, l) = edit("lower = \"3.75 N/mm\"", 0, "lower = \"0.1 N/(mm/s)\"");
        refused(
            &t,
            l,
            &format!("{f0}.lower"),
            &["stiffness is expected", "percentage"],
        );
        let (t, l) = edit("lower = \"0.075 N/(mm/s)\"", 0, "lower = \"half %\"");
        refused(&t, l, &format!("{f1}.lower"), &["not a number", "\"50 %\""]);
        let (t, l) = insert_after("parameter = \"damper.damping\"", 1, "step = 2");
        refused(
            &t,
            l,
            &format!("{f1}.step"),
            &["name, parameter, lower, upper"],
        );
        let (t, _) = edit("parameter = \"damper.damping\"", 1, "");
        refused(
            &t,
            line_of(&t, "[[analyses.design_variable]]", 1),
            f1,
            &["required key `parameter`"],
        );
        let (t, l) = insert_after("[analyses]", 0, "design_variables = []");
        refused(
            &t,
            l,
            "analyses.design_variables",
            &["Did you mean `design_variable`?"],
        );
    }

    #[test]
    fn bad_design_study_and_doe() {
        let (t, l) = edit("levels = 5", 0, "levels = 2");
        refused(&t, l, "analyses.design_study.levels", &["at least 3"]);
        let (t, l) = insert_after("half_step_check", 0, "steps = 3");
        refused(
            &t,
            l,
            "analyses.design_study.steps",
            &["enabled, levels, half_step_check"],
        );
        let f = "analyses.doe";
        let (t, l) = edit("levels = 3", 0, "levels = 1");
        refused(&t, l, &format!("{f}.levels"), &["at least 2"]);
        let (t, l) = insert_after("levels = 3", 0, "trials = 9");
        refused(
            &t,
            l,
            &format!("{f}.trials"),
            &[
                "only used with design = \"latin_hypercube\"",
                "not with \"full_factorial\"",
            ],
        );
        let (t, _) = edit(
            "design = \"full_factorial\"",
            0,
            "design = \"latin_hypercube\"",
        );
        refused(
            &t,
            line_of(&t, "levels = 3", 0),
            &format!("{f}.levels"),
            &["only used with design = \"full_factorial\""],
        );
        let t = t.replace("levels = 3\n", "");
        refused(
            &t,
            line_of(&t, "[analyses.doe]", 0),
            f,
            &["needs trials = N"],
        );
        let t2 = t.replacen(
            "design = \"latin_hypercube\"",
            "design = \"latin_hypercube\"\ntrials = 1",
            1,
        );
        refused(
            &t2,
            line_of(&t2, "trials = 1", 0),
            &format!("{f}.trials"),
            &["at least 2"],
        );
        let t2 = t.replacen(
            "design = \"latin_hypercube\"",
            "design = \"latin_hypercube\"\ntrials = 20\nseed = 7",
            1,
        );
        let doe = parse(&all_enabled(&t2)).unwrap().analyses.doe;
        assert_eq!(
            doe,
            Some(DoeAnalysis {
                plan: DoePlan::LatinHypercube {
                    trials: 20,
                    seed: 7
                }
            })
        );
        let t2 = t.replacen(
            "design = \"latin_hypercube\"",
            "design = \"latin_hypercube\"\ntrials = 20",
            1,
        );
        let doe = parse(&all_enabled(&t2)).unwrap().analyses.doe;
        assert_eq!(
            doe,
            Some(DoeAnalysis {
                plan: DoePlan::LatinHypercube {
                    trials: 20,
                    seed: 1
                }
            })
        );
        let (t, _) = edit(
            "design = \"full_factorial\"",
            0,
            "design = \"central_composite\"",
        );
        refused(
            &t,
            line_of(&t, "levels = 3", 0),
            &format!("{f}.levels"),
            &["only used with design = \"full_factorial\""],
        );
        let t = t.replace("levels = 3\n", "");
        let doe = parse(&all_enabled(&t)).unwrap().analyses.doe;
        assert_eq!(
            doe,
            Some(DoeAnalysis {
                plan: DoePlan::CentralComposite
            })
        );
        let (t, l) = edit(
            "design = \"full_factorial\"",
            0,
            "design = \"full_factorail\"",
        );
        refused(
            &t,
            l,
            &format!("{f}.design"),
            &["unknown design", "Did you mean \"full_factorial\"?"],
        );
        let (t, l) = edit("design = \"full_factorial\"", 0, "design = \"box_behnken\"");
        refused(
            &t,
            l,
            &format!("{f}.design"),
            &["\"latin_hypercube\"", "\"central_composite\""],
        );
    }

    #[test]
    fn bad_optimisation_settings() {
        let f = "analyses.optimisation";
        let (t, l) = edit("[analyses.optimisation]", 0, "[analyses.optimization]");
        refused(
            &t,
            l,
            "analyses.optimization",
            &["unknown key `optimization`", "Did you mean `optimisation`?"],
        );
        let (t, l) = edit("weights = [1, 1, 1, 1]", 0, "weights = [1, 1, 1]");
        refused(&t, l, &format!("{f}.weights"), &["needs 4 weights"]);
        let (t, l) = edit("weights = [1, 1, 1, 1]", 0, "weights = [0, 0, 0, 0]");
        refused(&t, l, &format!("{f}.weights"), &["every weight is zero"]);
        let (t, l) = edit("weights = [1, 1, 1, 1]", 0, "weights = [1, -1, 1, 1]");
        refused(&t, l, &format!("{f}.weights[1]"), &["must be >= 0"]);
        let (t, l) = edit(
            "weights = [1, 1, 1, 1]",
            0,
            "weights = [1, 1, 1, 1]\nobjective = \"ob3\"",
        );
        refused(
            &t,
            l + 1,
            &format!("{f}.objective"),
            &["only used with goal = \"constrained\""],
        );
        let (t, l) = edit("max_evaluations = 60", 0, "max_evaluations = 4");
        refused(&t, l, &format!("{f}.max_evaluations"), &["at least 5"]);
        let (t, l) = edit("goal = \"weighted_sum\"", 0, "goal = \"pareto\"");
        refused(
            &t,
            l,
            &format!("{f}.goal"),
            &["unknown goal", "\"constrained\""],
        );
        // constrained
        let (t, _) = edit("goal = \"weighted_sum\"", 0, "goal = \"constrained\"");
        refused(
            &t,
            line_of(&t, "weights = ", 0),
            &format!("{f}.weights"),
            &["only used with goal = \"weighted_sum\""],
        );
        let t = t.replace(
            "weights = [1, 1, 1, 1]        # (optional) OB1-OB4; default [1, 1, 1, 1]\n",
            "",
        );
        refused(
            &t,
            line_of(&t, "[analyses.optimisation]", 0),
            f,
            &["needs objective = "],
        );
        let with = |extra: &str| {
            t.replace(
                "goal = \"constrained\"\n",
                &format!("goal = \"constrained\"\n{extra}\n"),
            )
        };
        let t2 = with("objective = \"ob3\"");
        refused(
            &t2,
            line_of(&t2, "[analyses.optimisation]", 0),
            f,
            &["needs limits"],
        );
        let t2 = with("objective = \"ob5\"\nlimits = { ob1 = \"8 mm\" }");
        refused(
            &t2,
            line_of(&t2, "objective = ", 0),
            &format!("{f}.objective"),
            &["unknown objective \"ob5\""],
        );
        let t2 = with("objective = \"ob3\"\nlimits = { ob1 = \"8 N\" }");
        refused(
            &t2,
            line_of(&t2, "limits = ", 0),
            &format!("{f}.limits.ob1"),
            &["length is expected"],
        );
        let t2 = with("objective = \"ob3\"\nlimits = { ob4 = \"60 mm\" }");
        refused(
            &t2,
            line_of(&t2, "limits = ", 0),
            &format!("{f}.limits.ob4"),
            &["force is expected"],
        );
        let t2 = with("objective = \"ob3\"\nlimits = { ob3 = \"60 N\" }");
        refused(
            &t2,
            line_of(&t2, "limits = ", 0),
            &format!("{f}.limits.ob3"),
            &["objective minimised"],
        );
        let t2 = with("objective = \"ob3\"\nlimits = {}");
        refused(
            &t2,
            line_of(&t2, "limits = ", 0),
            &format!("{f}.limits"),
            &["at least one"],
        );
        let t2 = with("objective = \"ob3\"\nlimits = { ob1 = \"-8 mm\" }");
        refused(
            &t2,
            line_of(&t2, "limits = ", 0),
            &format!("{f}.limits.ob1"),
            &["must be > 0"],
        );
        let t2 = with("objective = \"ob3\"\nlimits = { ob5 = 1 }");
        refused(
            &t2,
            line_of(&t2, "limits = ", 0),
            "ob5",
            &["unknown key `ob5`", "ob1, ob2, ob3, ob4"],
        );
        let t2 = with("objective = \"OB3\"\nlimits = { ob1 = \"8 mm\", ob4 = \"60 N\" }");
        let o = parse(&all_enabled(&t2))
            .unwrap()
            .analyses
            .optimisation
            .unwrap();
        assert_eq!(
            o.goal,
            OptimisationGoal::Constrained {
                objective: 2,
                limits: [Some(8e-3), None, None, Some(60.0)]
            }
        );
        let r = parse(&all_enabled(&t2)).unwrap().check_report();
        assert!(r.contains("optimisation (minimise OB3 under limits"), "{r}");
    }
}
