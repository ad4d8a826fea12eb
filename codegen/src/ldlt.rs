//! The unrolled LDLᵀ factorisation M = L D Lᵀ of a symmetric 6×6 matrix of DAG nodes, and
//! what is built on it: the solution of M x = b and the inverse M⁻¹.
//!
//! Everything is written as DAG nodes after M's own, with no loop, branch or pivoting in
//! the emitted code: a symmetric positive definite M needs no pivoting, and whether M is
//! positive definite is decided by the caller from the pivots D_1…D_6, which the
//! generated functions return for that purpose. Each pivot is divided into once (its
//! reciprocal r_j = 1/D_j is a node of its own); everything else is multiplications and
//! additions, which the emitter writes as fused multiply-adds.

// Triangular factorisations read and write several matrices at the same indices, which
// index loops say most plainly.
#![allow(clippy::needless_range_loop)]

use crate::dag::{Dag, Node, NodeId};

/// c·a·b as one product of the two nodes as they are. The canonical `Dag::mul` would
/// flatten a product operand into its factors (u_ik·L_jk into u_ik·u_jk·r_k), so that
/// L_jk, computed once, would be multiplied out again in every term that uses it. A
/// constant operand (the unit diagonal of L⁻¹) is folded into the coefficient.
fn product(dag: &mut Dag, c: f64, a: NodeId, b: NodeId) -> NodeId {
    let (k, other) = match (dag.const_value(a), dag.const_value(b)) {
        (Some(x), Some(y)) => return dag.constant(c * x * y),
        (Some(x), None) => (c * x, b),
        (None, Some(y)) => (c * y, a),
        (None, None) => {
            let (a, b) = if a <= b { (a, b) } else { (b, a) };
            return dag.intern_raw(Node::Mul(c.to_bits(), vec![a, b]));
        }
    };
    if k == 0.0 {
        dag.constant(0.0)
    } else if k == 1.0 {
        other
    } else {
        dag.intern_raw(Node::Mul(k.to_bits(), vec![other]))
    }
}

/// The factorisation M = L D Lᵀ as nodes: L unit lower triangular, D diagonal.
pub(crate) struct Ldlt {
    /// The pivots D_1…D_6.
    pub d: [NodeId; 6],
    /// Their reciprocals 1/D_j, one division each.
    pub r: [NodeId; 6],
    /// `l[i][j]` = L_ij for j < i (the other entries are not used).
    pub l: [[NodeId; 6]; 6],
}

/// Factorises the symmetric `m` (only the lower triangle, `m[i][j]` with j ≤ i, is read),
/// column by column: with u_ij = M_ij − Σ_{k<j} u_ik L_jk (so u_ij = L_ij D_j),
/// D_j = u_jj and L_ij = u_ij / D_j.
pub(crate) fn factor(dag: &mut Dag, m: &[[NodeId; 6]; 6]) -> Ldlt {
    let zero = dag.constant(0.0);
    let one = dag.constant(1.0);
    let mut u = [[zero; 6]; 6];
    let mut l = [[zero; 6]; 6];
    let mut d = [zero; 6];
    let mut r = [zero; 6];
    for j in 0..6 {
        for i in j..6 {
            let mut terms = vec![m[i][j]];
            for k in 0..j {
                terms.push(product(dag, -1.0, u[i][k], l[j][k]));
            }
            u[i][j] = dag.add(&terms);
        }
        d[j] = u[j][j];
        r[j] = dag.div(one, d[j]);
        for i in j + 1..6 {
            l[i][j] = product(dag, 1.0, u[i][j], r[j]);
        }
    }
    Ldlt { d, r, l }
}

/// x with M x = b: forward substitution L y = b, scaling z = D⁻¹ y, back substitution
/// Lᵀ x = z.
pub(crate) fn solve(dag: &mut Dag, f: &Ldlt, b: &[NodeId; 6]) -> [NodeId; 6] {
    let mut y = *b;
    for i in 0..6 {
        let mut terms = vec![b[i]];
        for k in 0..i {
            terms.push(product(dag, -1.0, f.l[i][k], y[k]));
        }
        y[i] = dag.add(&terms);
    }
    let mut x = y;
    for i in (0..6).rev() {
        let mut terms = vec![product(dag, 1.0, y[i], f.r[i])];
        for k in i + 1..6 {
            terms.push(product(dag, -1.0, f.l[k][i], x[k]));
        }
        x[i] = dag.add(&terms);
    }
    x
}

/// Forward dynamics in the DAG: M = L D Lᵀ and q̈ = M⁻¹(τ − bias), with τ the torque
/// inputs τ1…τ6. The factorisation is returned too, for more solves with it.
///
/// # Errors
/// A torque input the spec's symbols do not have.
pub(crate) fn forward_dynamics(
    dag: &mut Dag,
    m: &[[NodeId; 6]; 6],
    bias: &[NodeId; 6],
) -> Result<(Ldlt, [NodeId; 6]), String> {
    let mut rhs = *bias;
    for (k, r) in rhs.iter_mut().enumerate() {
        let kind = dynamics_spec::InputKind::Tau(k as u8 + 1);
        let tau = dynamics_spec::InputId::of(kind)
            .ok_or_else(|| format!("no torque input for joint {}", k + 1))?;
        let tau = dag.input(tau);
        *r = dag.sub(tau, bias[k]);
    }
    let f = factor(dag, m);
    let qdd = solve(dag, &f, &rhs);
    Ok((f, qdd))
}

/// The upper triangle of M⁻¹ = L⁻ᵀ D⁻¹ L⁻¹, row by row (`(i, j)` with i ≤ j): with
/// X = L⁻¹ (unit lower triangular, X_ij = −Σ_{j≤k<i} L_ik X_kj) and W = D⁻¹ X,
/// (M⁻¹)_ij = Σ_{k ≥ j} X_ki W_kj.
pub(crate) fn inverse(dag: &mut Dag, f: &Ldlt) -> Vec<NodeId> {
    let zero = dag.constant(0.0);
    let one = dag.constant(1.0);
    let mut x = [[zero; 6]; 6];
    for j in 0..6 {
        x[j][j] = one;
        for i in j + 1..6 {
            let terms: Vec<NodeId> = (j..i)
                .map(|k| product(dag, -1.0, f.l[i][k], x[k][j]))
                .collect();
            x[i][j] = dag.add(&terms);
        }
    }
    let mut w = [[zero; 6]; 6];
    for k in 0..6 {
        for j in 0..=k {
            w[k][j] = product(dag, 1.0, f.r[k], x[k][j]);
        }
    }
    let mut out = Vec::with_capacity(21);
    for i in 0..6 {
        for j in i..6 {
            let terms: Vec<NodeId> = (j..6)
                .map(|k| product(dag, 1.0, x[k][i], w[k][j]))
                .collect();
            out.push(dag.add(&terms));
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use dynamics_spec::InputId;

    /// The values of `roots` with the inputs given by index (`Input(InputId(k))` = `vals[k]`).
    fn eval(dag: &Dag, roots: &[NodeId], vals: &[f64]) -> Vec<f64> {
        dag.eval(roots, &|id: InputId| vals[usize::from(id.0)])
    }

    /// A symmetric positive definite matrix of inputs 0…20 and its values: A Aᵀ + 6 I for a
    /// seeded A.
    fn spd_matrix(dag: &mut Dag) -> ([[NodeId; 6]; 6], Vec<f64>, [[f64; 6]; 6]) {
        let mut state = 7u64;
        let mut next = move || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((state >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
        };
        let a: [[f64; 6]; 6] = std::array::from_fn(|_| std::array::from_fn(|_| next()));
        let mut m = [[0.0; 6]; 6];
        for i in 0..6 {
            for j in 0..6 {
                m[i][j] = (0..6).map(|k| a[i][k] * a[j][k]).sum::<f64>();
            }
            m[i][i] += 6.0;
        }
        let mut nodes = [[NodeId(0); 6]; 6];
        let mut vals = vec![0.0; 27];
        let mut k = 0u16;
        for i in 0..6 {
            for j in 0..=i {
                let n = dag.input(InputId(k));
                vals[usize::from(k)] = m[i][j];
                nodes[i][j] = n;
                nodes[j][i] = n;
                k += 1;
            }
        }
        for (i, v) in vals.iter_mut().enumerate().skip(21) {
            *v = (i as f64 - 23.5) * 0.75;
        }
        (nodes, vals, m)
    }

    #[test]
    fn the_factorisation_solves_and_inverts() {
        let mut dag = Dag::default();
        let (m, vals, mv) = spd_matrix(&mut dag);
        let b: [NodeId; 6] = std::array::from_fn(|i| dag.input(InputId(21 + i as u16)));
        let f = factor(&mut dag, &m);
        let x = solve(&mut dag, &f, &b);
        let inv = inverse(&mut dag, &f);
        let xv = eval(&dag, &x, &vals);
        let iv = eval(&dag, &inv, &vals);
        let dv = eval(&dag, &f.d, &vals);
        for i in 0..6 {
            let mx: f64 = (0..6).map(|k| mv[i][k] * xv[k]).sum();
            assert!((mx - vals[21 + i]).abs() < 1e-12, "(M x)_{i}: {mx}");
        }
        let at = |i: usize, j: usize| {
            let (a, b) = if i <= j { (i, j) } else { (j, i) };
            let idx = (0..a).map(|r| 6 - r).sum::<usize>() + (b - a);
            iv[idx]
        };
        for i in 0..6 {
            for j in 0..6 {
                let e: f64 = (0..6).map(|k| mv[i][k] * at(k, j)).sum();
                let want = if i == j { 1.0 } else { 0.0 };
                assert!((e - want).abs() < 1e-12, "(M M⁻¹)_{i}{j} = {e}");
            }
        }
        // The pivots are those of the factorisation: their product is det M.
        let det: f64 = dv.iter().product();
        let lu = det_by_elimination(&mv);
        assert!((det - lu).abs() < 1e-9 * lu.abs(), "{det} vs {lu}");
    }

    /// det M by Gaussian elimination with partial pivoting, written independently of
    /// `factor`.
    fn det_by_elimination(m: &[[f64; 6]; 6]) -> f64 {
        let mut a = *m;
        let mut det = 1.0;
        for c in 0..6 {
            let p = (c..6)
                .max_by(|&x, &y| a[x][c].abs().total_cmp(&a[y][c].abs()))
                .unwrap_or(c);
            if p != c {
                a.swap(p, c);
                det = -det;
            }
            det *= a[c][c];
            for r in c + 1..6 {
                let f = a[r][c] / a[c][c];
                for k in c..6 {
                    a[r][k] -= f * a[c][k];
                }
            }
        }
        det
    }
}
