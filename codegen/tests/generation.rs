//! The emitter's promises: deterministic output, no branches, loops or allocation in the
//! generated code, a header naming the robot file, and dead code eliminated.

use codegen::{Robot, RuntimeLocation, generate_module};
use proc_macro2::{TokenStream, TokenTree};

const UR5: &str = include_str!("../../robots/ur5.toml");

fn generate() -> codegen::GeneratedModule {
    let robot = Robot::from_toml_str(UR5, "robots/ur5.toml").expect("valid robot");
    generate_module(&robot, "robots/ur5.toml", UR5, RuntimeLocation::Inline).expect("generates")
}

fn idents(ts: TokenStream, out: &mut Vec<String>) {
    for tt in ts {
        match tt {
            TokenTree::Ident(i) => out.push(i.to_string()),
            TokenTree::Group(g) => idents(g.stream(), out),
            _ => {}
        }
    }
}

#[test]
fn output_is_byte_identical_run_to_run() {
    assert_eq!(generate().source, generate().source);
}

#[test]
fn generated_code_has_no_branches_loops_or_allocation() {
    let robot = Robot::from_toml_str(UR5, "robots/ur5.toml").expect("valid robot");
    let model = generate_module(&robot, "robots/ur5.toml", UR5, RuntimeLocation::Parent)
        .expect("generates");
    let runtime = codegen::generate_runtime().expect("runtime generates");
    for (what, source, forbidden) in [
        (
            "model",
            &model.source,
            &[
                "if", "match", "for", "while", "loop", "Vec", "Box", "vec", "alloc", "String",
            ][..],
        ),
        // the runtime's only `for` is `impl Real for f64`
        (
            "runtime",
            &runtime,
            &[
                "if", "match", "while", "loop", "Vec", "Box", "vec", "alloc", "String",
            ][..],
        ),
    ] {
        let tokens: TokenStream = source.parse().expect("generated source tokenizes");
        let mut names = Vec::new();
        idents(tokens, &mut names);
        for word in forbidden {
            assert!(
                !names.iter().any(|n| n == word),
                "generated {what} contains `{word}`"
            );
        }
    }
    let module = generate();
    for f in [
        "mass_matrix",
        "gravity",
        "coriolis",
        "bias",
        "coriolis_matrix",
        "inverse_dynamics",
        "mass_matrix_and_bias",
        "forward_dynamics",
        "forward_kinematics",
        "friction",
    ] {
        assert!(
            module.source.contains(&format!("pub fn {f}<T: Real>(")),
            "missing {f}"
        );
    }
}

#[test]
fn header_names_the_robot_file_and_the_regeneration_command() {
    let source = generate().source;
    let header: String = source.lines().take(4).collect::<Vec<_>>().join("\n");
    assert!(header.contains("robots/ur5.toml"), "{header}");
    assert!(header.contains("cargo run -p codegen"), "{header}");
}

#[test]
fn sin_cos_are_computed_once_per_joint_and_unused_joints_are_dropped() {
    let module = generate();
    let source = &module.source;
    let start = source
        .find("pub fn gravity<T: Real>")
        .expect("gravity emitted");
    let end = start + source[start..].find("\n}\n").expect("end of gravity");
    let body = &source[start..end];
    // one batched sin/cos evaluation; g(q) of an arm with a vertical first axis ignores q1
    assert_eq!(body.matches("T::sin_cos6(q)").count(), 1);
    assert!(
        !body.contains("sin_q[0]") && !body.contains("cos_q[0]"),
        "gravity must not use q1"
    );
    // joint j's sin/cos appear exactly when g depends on q_j (numeric reference, q_j swept)
    let robot = Robot::from_toml_str(UR5, "robots/ur5.toml").expect("valid robot");
    let numeric = codegen::NumericModel::new(&robot);
    let base = [0.3, -1.1, 0.7, 0.4, -0.9, 1.3];
    let mut used = 0;
    for j in 1..6 {
        let depends = (0..8).any(|k| {
            let mut q = base;
            q[j] += 0.7 * k as f64;
            let (a, b) = (numeric.gravity(&base), numeric.gravity(&q));
            (0..6).any(|i| (a[i] - b[i]).abs() > 1e-9)
        });
        used += usize::from(depends);
        assert_eq!(
            body.matches(&format!("let s{} = sin_q[{j}];", j + 1))
                .count(),
            usize::from(depends),
            "joint {}: g depends on it: {depends}",
            j + 1
        );
    }
    // the UR5's wrist-3 centre of mass lies on its axis, so g ignores q6 as well as q1
    assert_eq!(used, 4);
    let stats = module
        .stats
        .functions
        .iter()
        .find(|(n, _, _)| *n == "gravity")
        .expect("stats");
    assert_eq!(stats.1.sincos, used);
}

#[test]
fn structural_zeros_of_right_angle_twists_vanish() {
    // with α ∈ {0, ±π/2} the constants cos α, sin α are exact, so no literal 6.123e-17 appears
    let source = generate().source;
    assert!(
        !source.contains("e-17"),
        "cos(π/2) leaked into the generated code"
    );
    assert!(!source.contains("T::lit(0.0) *") && !source.contains("* T::lit(1.0)"));
}

/// `--stats`' operations by input class: every function's classes add up to its operation count,
/// and the classes respect what each function reads — g and M read only q, C q̇ never reads q̈,
/// the solve with a given M reads no q at all, and τ's q̈ part is there.
#[test]
fn operations_by_input_class_add_up_and_follow_each_function_inputs() {
    let module = generate();
    let stats = &module.stats;
    assert_eq!(stats.functions.len(), stats.by_inputs.len());
    let by = |name: &str| {
        let k = stats
            .functions
            .iter()
            .position(|f| f.0 == name)
            .expect("function generated");
        (&stats.functions[k].1, &stats.by_inputs[k])
    };
    for ((name, counts, _), by_inputs) in stats.functions.iter().zip(&stats.by_inputs) {
        assert_eq!(by_inputs.total(), counts.total(), "{name}");
    }
    for name in ["gravity", "mass_matrix", "forward_kinematics"] {
        let (counts, b) = by(name);
        assert_eq!(b.count(|c| c.is_position_only()), counts.total(), "{name}");
    }
    let (_, coriolis) = by("coriolis");
    assert_eq!(coriolis.count(|c| c.reads_acceleration()), 0);
    assert!(coriolis.count(|c| c.reads_velocity()) > 0);
    let (_, solve) = by("solve_mass_matrix");
    assert_eq!(solve.count(|c| c.is_position_only()), 0);
    let (_, tau) = by("inverse_dynamics");
    assert!(tau.count(|c| c.reads_acceleration()) >= 6);
}

/// The parametric functions over coefficients (UR5): the sparse family (`…_ps`, β with the
/// file's zeros) has the arithmetic of the fixed functions, within 15 % of their operation
/// counts; the general family (`…_p`) pays for the products with β that the file has zero but
/// stays within 2.5×; neither reads β itself (only the coefficients k), and
/// `sparse_parametric_coefficients` reads exactly the β that `SPARSE_BASE_PARAMETERS` keeps.
#[test]
fn the_parametric_families_cost_what_the_fixed_functions_do_plus_the_file_s_zeros() {
    let module = generate();
    let total = |name: &str| {
        module
            .stats
            .functions
            .iter()
            .find(|f| f.0 == name)
            .unwrap_or_else(|| panic!("{name} generated"))
            .1
            .total()
    };
    for name in [
        "inverse_dynamics",
        "mass_matrix",
        "bias",
        "mass_matrix_and_bias",
        "forward_dynamics",
    ] {
        let (fixed, sparse, general) = (
            total(name),
            total(&format!("{name}_ps")),
            total(&format!("{name}_p")),
        );
        assert!(
            sparse as f64 <= 1.15 * fixed as f64,
            "{name}: sparse {sparse} vs fixed {fixed}"
        );
        assert!(
            sparse <= general && general as f64 <= 2.5 * fixed as f64,
            "{name}: general {general} vs sparse {sparse}, fixed {fixed}"
        );
    }
    let source = &module.source;
    let body = |name: &str| {
        let start = source
            .find(&format!("pub fn {name}<"))
            .unwrap_or_else(|| panic!("{name} emitted"));
        let end = source[start + 1..]
            .find("pub fn ")
            .map_or(source.len(), |e| start + 1 + e);
        &source[start..end]
    };
    for function in [
        "inverse_dynamics",
        "mass_matrix",
        "bias",
        "mass_matrix_and_bias",
        "forward_dynamics",
    ] {
        for suffix in ["p", "ps"] {
            let name = format!("{function}_{suffix}");
            assert!(!body(&name).contains("beta["), "{name} reads only k");
            assert!(body(&name).contains("k["), "{name} reads k");
        }
    }
    let support_start = source
        .find("pub const SPARSE_BASE_PARAMETERS")
        .expect("support emitted");
    let support: Vec<bool> = source[support_start..]
        .split_once('=')
        .and_then(|(_, rest)| rest.split_once(';'))
        .map(|(list, _)| list)
        .expect("an array")
        .split(|c: char| !c.is_alphabetic())
        .filter(|w| !w.is_empty())
        .map(|w| w == "true")
        .collect();
    assert_eq!(support.len(), 36);
    assert!(support.iter().any(|&kept| !kept), "the UR5 file has zeros");
    let sparse = body("sparse_parametric_coefficients");
    let general = body("parametric_coefficients");
    for (b, &kept) in support.iter().enumerate() {
        let read = format!("beta[{b}]");
        assert_eq!(sparse.contains(&read), kept, "sparse family and β{}", b + 1);
        assert!(general.contains(&read), "general family reads β{}", b + 1);
    }
}
