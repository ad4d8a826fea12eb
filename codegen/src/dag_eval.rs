//! Evaluates DAG nodes in f64: the numeric check of derived expressions (the derivation
//! is tested by evaluating its nodes against the independent reference).

use crate::dag::{Dag, Node, NodeId};
use dynamics_spec::{InputId, InputKind};

impl Dag {
    /// The values of `roots`, with each input's value given by `input`. Every node
    /// reachable from the roots is evaluated once, children first.
    pub fn eval(&self, roots: &[NodeId], input: &dyn Fn(InputId) -> f64) -> Vec<f64> {
        let order = self.reachable(roots);
        let mut value = vec![f64::NAN; self.len()];
        let q = |i: u8| InputId::of(InputKind::Q(i)).map_or(f64::NAN, input);
        for id in order {
            let v = |n: NodeId| value[n.0 as usize];
            value[id.0 as usize] = match self.node(id) {
                Node::Const(b) => f64::from_bits(*b),
                Node::Input(i) => input(*i),
                Node::SinQ(i) => q(*i).sin(),
                Node::CosQ(i) => q(*i).cos(),
                Node::Sin(a) => v(*a).sin(),
                Node::Cos(a) => v(*a).cos(),
                Node::Add(ts) => ts.iter().map(|&t| v(t)).sum(),
                Node::Mul(c, fs) => fs.iter().fold(f64::from_bits(*c), |acc, &f| acc * v(f)),
                Node::Pow(b, n) => v(*b).powi(*n as i32),
                Node::Div(a, b) => v(*a) / v(*b),
                // The inputs are one lane's: a read of another lane is valued as an opaque
                // function of its operand, which checks that a rewrite kept it as it was
                // (the lanes' own values are checked by the lane fingerprints).
                Node::LaneOf(a, k) => lane_read_stand_in(v(*a), *k),
            };
        }
        roots.iter().map(|r| value[r.0 as usize]).collect()
    }
}

/// The value [`Dag::eval`] gives lane `k` of a value `a`: an opaque, injective stand-in.
fn lane_read_stand_in(a: f64, k: u8) -> f64 {
    (a + f64::from(k) + 1.0).atan()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn evaluates_sums_products_powers_and_joint_trigonometry() {
        let mut d = Dag::default();
        let q2 = InputId::of(InputKind::Q(2)).expect("q2");
        let a = d.input(InputId(30));
        let s2 = d.trig_q(2, true);
        let c2 = d.trig_q(2, false);
        let three = d.constant(3.0);
        // 3·a·s2 + c2² − a / s2
        let t1 = d.mul(&[three, a, s2]);
        let t2 = d.pow(c2, 2);
        let t3 = d.div(a, s2);
        let t12 = d.add(&[t1, t2]);
        let e = d.sub(t12, t3);
        let val = |i: InputId| if i == q2 { 0.7 } else { 1.5 };
        let want = 3.0 * 1.5 * 0.7f64.sin() + 0.7f64.cos().powi(2) - 1.5 / 0.7f64.sin();
        let got = d.eval(&[e], &val)[0];
        assert!((got - want).abs() <= 1e-15 * want.abs(), "{got} vs {want}");
    }

    /// A lane read is neither its operand nor another lane's read in the one-lane
    /// evaluation, and a constant is its own lane.
    #[test]
    fn a_lane_read_is_opaque() {
        let mut d = Dag::default();
        let x = d.input(InputId(40));
        let (r0, r1) = (d.lane_of(x, 0), d.lane_of(x, 1));
        let two = d.constant(2.0);
        assert_eq!(d.lane_of(two, 3), two);
        let v = d.eval(&[x, r0, r1], &|_| 0.5);
        assert!(v[0] != v[1] && v[1] != v[2] && v[0] != v[2], "{v:?}");
    }
}
