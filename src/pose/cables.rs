//! Cable geometry at a translational pose (Section II).

use crate::design::{Design, Vec3, PAIRS};

/// The three pair cables at a pose: l_k = A*_k - p, rho_k = |l_k| and the
/// unit directions e_k (e_1, e_3, e_5 of the paper), pointing from B_i to A_i.
#[derive(Debug, Clone, Copy)]
pub struct PairCables {
    /// l_k = A*_k - p (unnormalised cable vectors).
    pub l: [Vec3; 3],
    /// rho_k = |l_k|, the common length of the pair's two cables.
    pub rho: [f64; 3],
    /// e_k = l_k / rho_k; zero when rho_k = 0 (a pose with a zero-length
    /// cable is reported singular, see [`crate::pose::SingularFlags`]).
    pub e: [Vec3; 3],
}

/// Cable vectors, lengths and directions of the three pairs at position `p`.
pub fn pair_cables(design: &Design, p: &Vec3) -> PairCables {
    let l = design.a_star().map(|a| a - p);
    let rho = l.map(|v| v.norm());
    let mut e = [Vec3::zeros(); 3];
    for k in 0..3 {
        if rho[k] > 0.0 {
            e[k] = l[k] / rho[k];
        }
    }
    PairCables { l, rho, e }
}

/// Cable lengths rho_i = |a_i - p - b_i| of all six cables, each from its own
/// exit and attachment point.
pub fn cable_lengths(design: &Design, p: &Vec3) -> [f64; 6] {
    std::array::from_fn(|i| (design.a()[i] - p - design.b()[i]).norm())
}

/// Each cable's own unit direction e_i = (a_i - p - b_i) / rho_i (zero for a
/// zero-length cable).
pub fn cable_directions(design: &Design, p: &Vec3) -> [Vec3; 6] {
    std::array::from_fn(|i| {
        let l = design.a()[i] - p - design.b()[i];
        let n = l.norm();
        if n > 0.0 {
            l / n
        } else {
            Vec3::zeros()
        }
    })
}

/// pi_i = e_i x b_i for the six cables, with the pair's direction (eq. 6).
pub fn pi_vectors(design: &Design, cables: &PairCables) -> [Vec3; 6] {
    let mut pi = [Vec3::zeros(); 6];
    for (k, &(i, j)) in PAIRS.iter().enumerate() {
        pi[i] = cables.e[k].cross(&design.b()[i]);
        pi[j] = cables.e[k].cross(&design.b()[j]);
    }
    pi
}
