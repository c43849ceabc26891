//! A registry of function pointers into the dynamics `ur5-dyn-generated` emits for every robot
//! file in `robots/` (its build script runs the generator; this one only lists the files), so the
//! integration tests exercise the emitted code of every arm.

use std::fmt::Write as _;
use std::path::PathBuf;

/// A registry closure evaluating `function` of `module` over lane type `lanes` (three 6-vector
/// arguments, one state per lane).
fn lane3(module: &str, function: &str, lanes: &str) -> String {
    format!("|a, b, c| unpack({module}::{function}::<wide::{lanes}>(&pack(a), &pack(b), &pack(c)))")
}

fn main() {
    let manifest = PathBuf::from(std::env::var("CARGO_MANIFEST_DIR").expect("set by cargo"));
    let robots_dir = manifest.parent().expect("workspace").join("robots");
    let out_dir = PathBuf::from(std::env::var("OUT_DIR").expect("set by cargo"));
    println!("cargo:rerun-if-changed={}", robots_dir.display());
    let files = codegen::robot_files::robot_files(&robots_dir).unwrap_or_else(|e| panic!("{e}"));
    let mut registry = String::from(
        "/// Every robot file in `robots/`, generated.\npub const ROBOTS: &[GeneratedRobot] = &[\n",
    );
    let mut modules = String::new();
    for entry in &files {
        let path = &entry.path;
        println!("cargo:rerun-if-changed={}", path.display());
        let module = entry.module();
        let label = format!(
            "robots/{}",
            path.file_name().expect("file name").to_string_lossy()
        );
        writeln!(
            modules,
            "/// Generated from `{label}`.\npub use ur5_dyn_generated::{module};"
        )
        .expect("string write");
        let fd4 = lane3(&module, "forward_dynamics", "f64x4");
        let fd8 = lane3(&module, "forward_dynamics", "f64x8");
        let id4 = lane3(&module, "inverse_dynamics", "f64x4");
        let id8 = lane3(&module, "inverse_dynamics", "f64x8");
        let idf8 = lane3(&module, "inverse_dynamics", "f32x8");
        let idf16 = lane3(&module, "inverse_dynamics", "f32x16");
        let g4 = format!("|q| unpack({module}::gravity::<wide::f64x4>(&pack(q)))");
        let g8 = format!("|q| unpack({module}::gravity::<wide::f64x8>(&pack(q)))");
        let f4 = format!("|qd| unpack({module}::friction::<wide::f64x4>(&pack(qd)))");
        let f8 = format!("|qd| unpack({module}::friction::<wide::f64x8>(&pack(qd)))");
        let mh4 = format!(
            "|q, qd| unpack_matrix_and_vector({module}::mass_matrix_and_bias::<wide::f64x4>(&pack(q), &pack(qd)))"
        );
        let mh8 = format!(
            "|q, qd| unpack_matrix_and_vector({module}::mass_matrix_and_bias::<wide::f64x8>(&pack(q), &pack(qd)))"
        );
        let family = |k: &str, suffix: &str| {
            let k = format!("&{module}::{k}::<f64>(b.try_into().expect(\"B base parameters\"))");
            format!(
                "Parametric {{ inverse_dynamics: |b, q, qd, qdd| {module}::inverse_dynamics_{suffix}::<f64>({k}, q, qd, qdd), \
                 mass_matrix: |b, q| {module}::mass_matrix_{suffix}::<f64>({k}, q), \
                 bias: |b, q, qd| {module}::bias_{suffix}::<f64>({k}, q, qd), \
                 mass_matrix_and_bias: |b, q, qd| {module}::mass_matrix_and_bias_{suffix}::<f64>({k}, q, qd), \
                 forward_dynamics: |b, q, qd, tau| {module}::forward_dynamics_{suffix}::<f64>({k}, q, qd, tau) }}"
            )
        };
        let general = family("parametric_coefficients", "p");
        let sparse = family("sparse_parametric_coefficients", "ps");
        writeln!(
            registry,
            "    GeneratedRobot {{ file: {label:?}, toml: {module}::ROBOT_TOML, mass_matrix: {module}::mass_matrix::<f64>, \
             gravity: {module}::gravity::<f64>, coriolis: {module}::coriolis::<f64>, bias: {module}::bias::<f64>, \
             coriolis_matrix: {module}::coriolis_matrix::<f64>, inverse_dynamics: {module}::inverse_dynamics::<f64>, \
             mass_matrix_and_bias: {module}::mass_matrix_and_bias::<f64>, forward_dynamics: {module}::forward_dynamics::<f64>, \
             forward_kinematics: {module}::forward_kinematics::<f64>, friction: {module}::friction::<f64>, \
             solve_mass_matrix: {module}::solve_mass_matrix::<f64>, \
             nominal_base_parameters: &{module}::NOMINAL_BASE_PARAMETERS, \
             base_parameters: |pi| {module}::base_parameters::<f64>(pi.try_into().expect(\"P standard parameters\")).to_vec(), \
             parametric: [{general}, {sparse}], \
             sparse_base_parameters: &{module}::SPARSE_BASE_PARAMETERS, \
             regressor: |q, qd, qdd| {module}::regressor::<f64>(q, qd, qdd).iter().map(|r| r.to_vec()).collect(), \
             base_regressor: |q, qd, qdd| {module}::base_regressor::<f64>(q, qd, qdd).iter().map(|r| r.to_vec()).collect(), \
             forward_dynamics_lanes: [{fd4}, {fd8}], inverse_dynamics_lanes: [{id4}, {id8}], gravity_lanes: [{g4}, {g8}], friction_lanes: [{f4}, {f8}], \
             mass_matrix_and_bias_lanes: [{mh4}, {mh8}], \
             inverse_dynamics_f32: |q, qd, qdd| {module}::inverse_dynamics::<f32>(&q.map(|v| v as f32), &qd.map(|v| v as f32), &qdd.map(|v| v as f32)), \
             inverse_dynamics_f32_lanes: [{idf8}, {idf16}] }},"
        )
        .expect("string write");
    }
    registry.push_str("];\n");
    std::fs::write(out_dir.join("models.rs"), modules + &registry).expect("write registry");
}
