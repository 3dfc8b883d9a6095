//! Composite rigid body algorithm (Featherstone 2008, §6.2, Table 6.2): the joint-space inertia
//! matrix M(q), symmetric positive definite (Table 3.2.1, property 1).

use super::spatial::{Spatial, Spatial6, Transform};
use super::{Chain, JointMat, JointVec, MAX_JOINTS};

/// M(q): the leading n×n block, zero elsewhere.
pub fn crba(chain: &Chain, q: &JointVec) -> JointMat {
    crba_at(chain, &chain.transforms(q))
}

/// [`crba`] with the joint transforms at q already computed ([`Chain::transforms`]).
pub(crate) fn crba_at(chain: &Chain, x: &[Transform; MAX_JOINTS]) -> JointMat {
    let n = chain.joints();
    // Composite inertia of body i and everything beyond it, in body i's frame.
    let mut ic = [Spatial6::zeros(); MAX_JOINTS];
    for (i, c) in ic.iter_mut().enumerate().take(n) {
        *c = *chain.inertia(i);
    }
    for i in (1..n).rev() {
        let xm = x[i].matrix();
        let add = xm.transpose() * ic[i] * xm;
        ic[i - 1] += add;
    }
    let mut m = JointMat::zeros();
    for i in 0..n {
        let mut f: Spatial = ic[i] * chain.subspace(i);
        m[(i, i)] = chain.subspace(i).dot(&f) + chain.armature(i);
        for j in (0..i).rev() {
            f = x[j + 1].force_back(&f);
            let mij = chain.subspace(j).dot(&f);
            m[(i, j)] = mij;
            m[(j, i)] = mij;
        }
    }
    m
}

#[cfg(test)]
mod tests {
    use super::super::test_chains::{all, random_state};
    use super::*;

    #[test]
    fn mass_matrix_is_symmetric_positive_definite() {
        for (name, chain, _) in all() {
            let n = chain.joints();
            for seed in 0..50 {
                let (q, _, _) = random_state(&chain, seed);
                let m = crba(&chain, &q);
                assert_eq!(m, m.transpose(), "{name}");
                let block = m.view((0, 0), (n, n)).clone_owned();
                let eig = block.symmetric_eigenvalues();
                assert!(eig.min() > 0.0, "{name} seed {seed}: eigenvalues {eig}");
                assert!(m
                    .view((n, 0), (MAX_JOINTS - n, MAX_JOINTS))
                    .iter()
                    .all(|v| *v == 0.0));
            }
        }
    }
}
