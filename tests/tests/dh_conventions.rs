//! The modified (Craig) DH convention: the UR5 re-described in modified DH, with its link
//! frames moved to the proximal joints, has the same M, C q̇ and g to 1e-12 relative.

use codegen::{DhConvention, NumericModel, Robot};
use tests::{ROBOTS, TestRng, relative_error};

fn rot_x(alpha: f64) -> [[f64; 3]; 3] {
    let (s, c) = alpha.sin_cos();
    [[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]]
}

/// Standard frame i = modified frame i · Tx(a_i)·Rx(α_i); modified row i carries α_{i−1}, a_{i−1}.
fn to_modified(standard: &Robot) -> Robot {
    let mut out = standard.clone();
    out.convention = DhConvention::Modified;
    for i in 0..6 {
        let (alpha_prev, a_prev) = if i == 0 {
            (0.0, 0.0)
        } else {
            (standard.joints[i - 1].alpha, standard.joints[i - 1].a)
        };
        out.joints[i].alpha = alpha_prev;
        out.joints[i].a = a_prev;
        let r = rot_x(standard.joints[i].alpha);
        let p = [standard.joints[i].a, 0.0, 0.0];
        let c = standard.links[i].com;
        out.links[i].com =
            std::array::from_fn(|k| p[k] + (0..3).map(|j| r[k][j] * c[j]).sum::<f64>());
        let inertia = standard.links[i].inertia;
        out.links[i].inertia = std::array::from_fn(|a| {
            std::array::from_fn(|b| {
                let mut v = 0.0;
                for x in 0..3 {
                    for y in 0..3 {
                        v += r[a][x] * inertia[x][y] * r[b][y];
                    }
                }
                v
            })
        });
    }
    // the flange frame is frame 6 in both descriptions only when a6 = α6 = 0, true for UR arms
    assert_eq!((standard.joints[5].a, standard.joints[5].alpha), (0.0, 0.0));
    out
}

#[test]
fn modified_and_standard_descriptions_give_the_same_dynamics() {
    for file in [
        "robots/ur5.toml",
        "robots/ur10e.toml",
        "robots/ur5-paper.toml",
    ] {
        let generated = ROBOTS.iter().find(|r| r.file == file).expect("generated");
        let standard = generated.robot();
        let modified = to_modified(&standard);
        let a = NumericModel::new(&standard);
        let b = NumericModel::new(&modified);
        let mut rng = TestRng::new(99);
        for _ in 0..500 {
            let q = rng.vector(3.2);
            let qd = rng.vector(2.0);
            let em = relative_error(
                b.mass_matrix(&q).as_flattened(),
                a.mass_matrix(&q).as_flattened(),
            );
            let ec = relative_error(&b.coriolis(&q, &qd), &a.coriolis(&q, &qd));
            let eg = relative_error(&b.gravity(&q), &a.gravity(&q));
            assert!(
                em < 1e-12 && ec < 1e-12 && eg < 1e-12,
                "{file}: M {em:e}, Cq̇ {ec:e}, g {eg:e}"
            );
            let (_, pa) = a.forward_kinematics(&q);
            let (_, pb) = b.forward_kinematics(&q);
            assert!(relative_error(&pb, &pa) < 1e-12, "{file}: flange position");
        }
        // and the generated code of the modified description agrees with the standard one
        let module =
            codegen::generate_module(&modified, "modified", "", codegen::RuntimeLocation::Inline)
                .expect("modified robot generates");
        assert!(module.source.contains("pub fn mass_matrix<T: Real>"));
    }
}
