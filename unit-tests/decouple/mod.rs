//! Unit tests of [`frfkit::decouple`].

#![allow(unused_imports)]

pub(crate) use frfkit::C64;
pub(crate) use frfkit::control::closed_loop::closed_loop;
pub(crate) use frfkit::decouple::align::Compensators;
pub use frfkit::decouple::*;
pub(crate) use frfkit::error::{Error, Result};
pub(crate) use frfkit::frf::Frf;
pub(crate) use frfkit::numerics::linalg::to_rows as rows;
pub(crate) use frfkit::rng::{SeededRng, Stream};
pub(crate) use nalgebra::{DMatrix, Matrix2};
pub(crate) mod align;
pub(crate) mod mu;

mod tests {
    pub(crate) use super::*;
    pub(crate) use crate::lti::default_names;

    fn c(re: f64, im: f64) -> C64 {
        C64::new(re, im)
    }

    /// FRFs `P·diag(g1, g2)·Q` at `freq` for first-order `gk = kk/(1 + jf/fk)` per operating point.
    fn synthetic(p: &DMatrix<f64>, q: &DMatrix<f64>, ops: &[(f64, f64, f64, f64)], freq: &[f64]) -> Vec<Frf> {
        ops.iter()
            .map(|&(k1, f1, k2, f2)| {
                let mats: Vec<DMatrix<C64>> = freq
                    .iter()
                    .map(|&f| {
                        let g1 = k1 / c(1.0, f / f1);
                        let g2 = k2 / c(1.0, f / f2);
                        let d = DMatrix::from_diagonal(&nalgebra::DVector::from_vec(vec![g1, g2]));
                        p.map(|v| c(v, 0.0)) * d * q.map(|v| c(v, 0.0))
                    })
                    .collect();
                Frf::from_matrices(default_names("u", 2), default_names("y", 2), freq.to_vec(), &mats)
                    .unwrap()
            })
            .collect()
    }

    #[test]
    fn interaction_measures_have_their_textbook_values() {
        let g = DMatrix::from_row_slice(2, 2, &[c(2.0, 0.0), c(1.0, 1.0), c(0.5, 0.0), c(-1.0, 2.0)]);
        let e = interaction_matrix(&g).unwrap();
        assert_eq!(e[(0, 1)], c(1.0, 1.0) / c(-1.0, 2.0));
        assert_eq!(e[(1, 0)], c(0.25, 0.0));
        assert!((mu_interaction(&e) - (e[(0, 1)] * e[(1, 0)]).norm().sqrt()).abs() < 1e-15);
        // RGA of a 2×2: λ11 = 1/(1 − g12 g21/(g11 g22)), rows and columns sum to 1
        let l = rga(&g).unwrap();
        let l11 = 1.0 / (1.0 - g[(0, 1)] * g[(1, 0)] / (g[(0, 0)] * g[(1, 1)]));
        assert!((l[(0, 0)] - l11).norm() < 1e-14);
        assert!((l[(0, 0)] + l[(0, 1)] - 1.0).norm() < 1e-14 && (l[(0, 0)] + l[(1, 0)] - 1.0).norm() < 1e-14);
        // a triangular E: µ = 0 although one-way interaction is large
        let tri = DMatrix::from_row_slice(2, 2, &[c(1.0, 0.0), c(5.0, 0.0), c(0.0, 0.0), c(1.0, 0.0)]);
        let e = interaction_matrix(&tri).unwrap();
        assert_eq!(mu_interaction(&e), 0.0);
        assert_eq!(one_way(&e), 5.0);
        let sing = DMatrix::from_row_slice(2, 2, &[c(0.0, 0.0), c(1.0, 0.0), c(1.0, 0.0), c(1.0, 0.0)]);
        assert!(interaction_matrix(&sing).unwrap_err().to_string().contains("(1, 1) is zero"));
    }

    #[test]
    fn optimal_decouples_a_constant_mixing_of_diagonal_plants() {
        // five operating points, different first-order g's, the same real P and Q
        let p = DMatrix::from_row_slice(2, 2, &[1.0, 0.6, -0.8, 1.3]);
        let q = DMatrix::from_row_slice(2, 2, &[0.9, -0.4, 0.5, 1.1]);
        let ops = [
            (1.0, 2.0, 3.0, 5.0),
            (2.0, 1.0, 1.5, 8.0),
            (0.7, 4.0, 2.2, 3.0),
            (1.3, 0.5, 0.9, 12.0),
            (3.0, 6.0, 0.4, 1.0),
        ];
        let freq: Vec<f64> = (1..=40).map(|k| 0.25 * k as f64).collect();
        let frfs = synthetic(&p, &q, &ops, &freq);
        let names: Vec<String> = (0..ops.len()).map(|i| format!("op{i}")).collect();
        let set = PlantSet::new(&frfs, &names).unwrap();
        let weight = vec![1.0; freq.len()];
        let none = Compensators { tu: DMatrix::identity(2, 2), ty: DMatrix::identity(2, 2) };
        assert!(sup_weighted(&set.mu(&none), &weight) > 0.1, "the plant is coupled");
        let opts = OptimalOptions { ty_identity: false, one_way_weight: 1e-3, random_starts: 4, seed: 1 };
        let r = optimal(&set, &weight, &[], &opts).unwrap();
        let mu = set.mu(&r.t);
        let worst = sup_weighted(&mu, &weight);
        assert!(worst < 1e-6, "sup µ = {worst}");
        // the one-way tie-break makes it a true decoupling: T_y G T_u diagonal
        assert!(sup_weighted(&set.one_way(&r.t), &weight) < 1e-5, "{:?}", r.t);
        // pre-compensator only cannot undo the output mixing P: clearly worse
        let pre = optimal(&set, &weight, &[], &OptimalOptions { ty_identity: true, ..opts.clone() }).unwrap();
        assert_eq!(pre.t.ty, DMatrix::identity(2, 2));
        assert!(sup_weighted(&set.mu(&pre.t), &weight) > 100.0 * worst.max(1e-9));
    }

    #[test]
    fn align_methods_are_exact_at_their_line_and_selection_scores_candidates() {
        // G = P D P⁻¹ at every point: eigenvectors real and constant → align-eig exact everywhere
        let p = DMatrix::from_row_slice(2, 2, &[1.0, 0.6, -0.4, 1.2]);
        let pinv = p.clone().try_inverse().unwrap();
        let ops = [(1.0, 2.0, 3.0, 5.0), (2.0, 1.0, 1.5, 8.0)];
        let freq: Vec<f64> = (1..=10).map(|k| k as f64).collect();
        let frfs = synthetic(&p, &pinv, &ops, &freq);
        let set = PlantSet::new(&frfs, &["a".into(), "b".into()]).unwrap();
        let weight = vec![1.0; freq.len()];
        let s = select(&set, AlignMethod::Eig, &(0..freq.len()).collect::<Vec<_>>(), &weight).unwrap();
        assert!(s.criterion < 1e-12, "{}", s.criterion);
        // bad input
        let mut other = frfs[1].clone();
        other.inputs = vec!["x".into(), "y".into()];
        let e = PlantSet::new(&[frfs[0].clone(), other], &["a".into(), "b".into()]).unwrap_err().to_string();
        assert!(e.contains("b: channels"), "{e}");
        let mut shifted = frfs[1].clone();
        shifted.freq_hz[3] += 0.5;
        let e =
            PlantSet::new(&[frfs[0].clone(), shifted], &["a".into(), "b".into()]).unwrap_err().to_string();
        assert!(e.contains("b: its lines differ from a's"), "{e}");
        let siso =
            Frf::new(default_names("u", 1), default_names("y", 1), vec![1.0], vec![c(1.0, 0.0)]).unwrap();
        assert!(PlantSet::new(&[siso], &["s".into()]).unwrap_err().to_string().contains("square plant"));
    }

    #[test]
    fn unit_vector_angles_round_trip() {
        for v in [vec![0.6, 0.8], vec![-0.48, 0.6, 0.64], vec![0.5, -0.5, 0.5, -0.5]] {
            let a = angles_of(&v);
            let back = unit_vector(&a);
            for (x, y) in v.iter().zip(&back) {
                assert!((x - y).abs() < 1e-15, "{v:?} → {back:?}");
            }
        }
    }

    #[test]
    fn ranking_puts_optimal_first_on_a_mixed_diagonal_plant() {
        let p = DMatrix::from_row_slice(2, 2, &[1.0, 0.6, -0.8, 1.3]);
        let q = DMatrix::from_row_slice(2, 2, &[0.9, -0.4, 0.5, 1.1]);
        let ops = [(1.0, 2.0, 3.0, 5.0), (2.0, 1.0, 1.5, 8.0), (0.7, 4.0, 2.2, 3.0)];
        let freq: Vec<f64> = (1..=20).map(|k| 0.5 * k as f64).collect();
        let frfs = synthetic(&p, &q, &ops, &freq);
        let set = PlantSet::new(&frfs, &["a".into(), "b".into(), "c".into()]).unwrap();
        let opts = DecoupleOptions {
            lines: (0..freq.len()).collect(),
            weight: vec![1.0; freq.len()],
            one_way_weight: 1e-3,
            random_starts: 2,
            seed: 0,
        };
        let (table, failed) = compare(&set, &opts).unwrap();
        assert!(failed.is_empty(), "{failed:?}");
        assert_eq!(table.len(), 5);
        assert_eq!(table[0].method, Method::Optimal);
        assert!(table[0].criterion < 1e-6, "{table:?}");
        assert!(table.windows(2).all(|w| w[0].criterion <= w[1].criterion));
        for r in &table {
            let t = Compensators { tu: from_rows(&r.tu), ty: from_rows(&r.ty) };
            // the stored scores are those of the stored compensators
            assert!(
                (criterion(&set.mu(&t), &opts.weight) - r.criterion).abs() <= 1e-12 * r.criterion.max(1e-300)
            );
            assert!((r.s_bound_factors[0] * r.s_bound_factors[1] - 1.0).abs() < 1e-12);
        }
    }

    #[test]
    fn decoupled_frf_and_sensitivities_follow_their_definitions() {
        let p = DMatrix::from_row_slice(2, 2, &[1.0, 0.6, -0.8, 1.3]);
        let q = DMatrix::from_row_slice(2, 2, &[0.9, -0.4, 0.5, 1.1]);
        let freq = vec![0.5, 2.0, 7.0];
        let mut frf = synthetic(&p, &q, &[(1.0, 2.0, 3.0, 5.0)], &freq).remove(0);
        frf.std = Some((0..12).map(|k| 0.01 * (1.0 + k as f64)).collect());
        let t = Compensators {
            tu: DMatrix::from_row_slice(2, 2, &[0.8, -0.6, 0.6, 0.8]),
            ty: DMatrix::from_row_slice(2, 2, &[1.2, 0.3, -0.5, 0.9]),
        };
        let d = decoupled_frf(&frf, &t).unwrap();
        assert_eq!(d.inputs, ["u1_T", "u2_T"]);
        for l in 0..3 {
            let g = DMatrix::from_fn(2, 2, |o, i| frf.at(o, i, l));
            let gd = t.ty.map(|v| c(v, 0.0)) * &g * t.tu.map(|v| c(v, 0.0));
            for k in 0..2 {
                for m in 0..2 {
                    assert!((d.at(k, m, l) - gd[(k, m)]).norm() < 1e-14);
                    // σ² = Σ_ij Ty_ki² σ_ij² Tu_jm², written out
                    let s = |i: usize, j: usize| frf.element_std(i, j).unwrap()[l];
                    let var: f64 = (0..2)
                        .flat_map(|i| (0..2).map(move |j| (i, j)))
                        .map(|(i, j)| (t.ty[(k, i)] * t.tu[(j, m)] * s(i, j)).powi(2))
                        .sum();
                    assert!((d.element_std(k, m).unwrap()[l] - var.sqrt()).abs() < 1e-15);
                }
            }
            // eq. (5.8): S = T_y⁻¹ S_d T_y, and the bound of eq. (5.11)
            let ctrl = DMatrix::from_diagonal(&nalgebra::DVector::from_vec(vec![c(2.0, -1.0), c(0.5, 0.3)]));
            let (sd, s) = sensitivities(&g, &ctrl, &t).unwrap();
            let tyc = t.ty.map(|v| c(v, 0.0));
            let back = tyc.clone().try_inverse().unwrap() * &sd * &tyc;
            assert!((&back - &s).iter().map(|v| v.norm()).fold(0.0, f64::max) < 1e-13);
            let f = s_bound_factors(&t.ty).unwrap();
            let (ss, ssd) = (crate::numerics::linalg::sigma_max(&s), crate::numerics::linalg::sigma_max(&sd));
            assert!(
                ss >= ssd * f[0] * (1.0 - 1e-12) && ss <= ssd * f[1] * (1.0 + 1e-12),
                "{ss} vs {ssd} {f:?}"
            );
        }
    }

    #[test]
    fn weight_table_interpolates_in_log_frequency() {
        let w = weight_from_table(&[(1.0, 1.0), (100.0, 3.0)], &[0.5, 1.0, 10.0, 100.0, 200.0]).unwrap();
        assert_eq!(w, vec![1.0, 1.0, 2.0, 3.0, 3.0]);
        assert!(
            weight_from_table(&[(1.0, 1.0), (1.0, 2.0)], &[1.0]).unwrap_err().to_string().contains("row 2")
        );
        assert!(weight_from_table(&[(1.0, -1.0)], &[1.0]).unwrap_err().to_string().contains("row 1"));
    }

    #[test]
    fn the_two_by_two_fast_path_agrees_with_the_definition() {
        let mut r = SeededRng::new(3, Stream::Study(41));
        for _ in 0..200 {
            let g = Matrix2::from_fn(|_, _| c(r.normal(), r.normal()));
            let tu = Matrix2::from_fn(|_, _| r.normal());
            let ty = Matrix2::from_fn(|_, _| r.normal());
            let t = Compensators {
                tu: DMatrix::from_fn(2, 2, |i, j| tu[(i, j)]),
                ty: DMatrix::from_fn(2, 2, |i, j| ty[(i, j)]),
            };
            let e = interaction_matrix(&t.apply(&DMatrix::from_fn(2, 2, |i, j| g[(i, j)]))).unwrap();
            let (m, o) = interaction_2x2(&g, &tu, &ty).unwrap();
            assert!((m - mu_interaction(&e)).abs() <= 1e-12 * m.max(1e-300));
            assert!((o - one_way(&e)).abs() <= 1e-12 * o.max(1e-300));
        }
    }

    #[test]
    fn three_by_three_plants_are_decoupled_too() {
        // G_m = P·diag(g)·Q with 3×3 real P, Q at two operating points, 6 lines
        let p = DMatrix::from_row_slice(3, 3, &[1.0, 0.3, -0.2, -0.4, 1.2, 0.5, 0.2, -0.6, 0.9]);
        let q = DMatrix::from_row_slice(3, 3, &[0.8, -0.3, 0.1, 0.4, 1.1, -0.2, -0.1, 0.3, 1.0]);
        let freq: Vec<f64> = (1..=6).map(|k| k as f64).collect();
        let frfs: Vec<Frf> = [(1.0, 2.0, 3.0), (0.5, 4.0, 1.5)]
            .iter()
            .map(|&(a, b, cc)| {
                let mats: Vec<DMatrix<C64>> = freq
                    .iter()
                    .map(|&f| {
                        let d = DMatrix::from_diagonal(&nalgebra::DVector::from_vec(vec![
                            a / c(1.0, f / 2.0),
                            b / c(1.0, f / 5.0),
                            cc / c(1.0, f / 9.0),
                        ]));
                        p.map(|v| c(v, 0.0)) * d * q.map(|v| c(v, 0.0))
                    })
                    .collect();
                Frf::from_matrices(default_names("u", 3), default_names("y", 3), freq.clone(), &mats).unwrap()
            })
            .collect();
        let set = PlantSet::new(&frfs, &["a".into(), "b".into()]).unwrap();
        let weight = vec![1.0; freq.len()];
        // Nelder–Mead in 12 dimensions does not reach the exact decoupling (as it does for 2×2);
        // what holds: it improves on every ALIGN solution it starts from and removes most of the
        // interaction
        let none = Compensators { tu: DMatrix::identity(3, 3), ty: DMatrix::identity(3, 3) };
        let before = sup_weighted(&set.mu(&none), &weight);
        let opts = DecoupleOptions {
            lines: (0..freq.len()).collect(),
            weight: weight.clone(),
            one_way_weight: 1e-3,
            random_starts: 0,
            seed: 0,
        };
        let (table, failed) = compare(&set, &opts).unwrap();
        assert!(failed.is_empty(), "{failed:?}");
        let sup = |m: &str| table.iter().find(|r| r.method.name() == m).unwrap().sup_mu;
        let worst = sup("optimal");
        eprintln!("3×3: sup µ {before:.3e} undecoupled, {worst:.3e} optimal; {table:#?}");
        assert!(worst <= sup("align-eig") && worst <= sup("svd") && worst <= sup("align-direct"));
        assert!(worst < 0.05 * before, "{worst} vs {before}");
        let best = table.iter().find(|r| r.method == Method::Optimal).unwrap();
        let r = OptimalResult {
            t: Compensators { tu: from_rows(&best.tu), ty: from_rows(&best.ty) },
            objective: worst,
            starts: 0,
            evaluations: 0,
        };
        let m = measures(&set, 0, &r.t).unwrap();
        let lower = m.mu_after_lower.unwrap();
        assert!(lower.iter().zip(&m.mu_after).all(|(l, u)| l <= &(u * (1.0 + 1e-9) + 1e-300)));
    }
}
