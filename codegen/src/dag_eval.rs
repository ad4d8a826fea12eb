//! Evaluates DAG nodes in f64: the numeric check of derived expressions (the derivation
//! is tested by evaluating its nodes against the independent reference).

use crate::dag::{Dag, Node, NodeId};
use dynamics_spec::{InputId, InputKind};

/// The value of node `id` from its operands' (`v`), shared by the one-lane and the
/// four-lane evaluation: `input` values an input, `q` the joint angle q_i, and `lane_of` a
/// read of lane k of a node.
#[inline(always)]
fn value_of_node(
    dag: &Dag,
    id: NodeId,
    v: impl Fn(NodeId) -> f64,
    input: impl Fn(InputId) -> f64,
    q: impl Fn(u8) -> f64,
    lane_of: impl Fn(NodeId, u8) -> f64,
) -> f64 {
    match dag.node(id) {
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
        Node::LaneOf(a, k) => lane_of(*a, *k),
    }
}

impl Dag {
    /// The values of `roots`, with each input's value given by `input`. Every node
    /// reachable from the roots is evaluated once, children first. This is one lane's view
    /// with every lane alike: a read of lane k ([`Node::LaneOf`]) is its operand's value, as
    /// [`Dag::lane_of`] makes it of a constant (so that folding an operand to a constant
    /// keeps the value); [`Dag::eval_lanes`] values a vectorised DAG lane by lane.
    pub fn eval(&self, roots: &[NodeId], input: &dyn Fn(InputId) -> f64) -> Vec<f64> {
        let mut value = vec![f64::NAN; self.len()];
        let q = |i: u8| InputId::of(InputKind::Q(i)).map_or(f64::NAN, input);
        for id in self.reachable(roots) {
            let v = |n: NodeId| value[n.0 as usize];
            value[id.0 as usize] = value_of_node(self, id, v, input, q, |a, _| v(a));
        }
        roots.iter().map(|r| value[r.0 as usize]).collect()
    }

    /// The values of `roots` in each of the four lanes (`[root][lane]`): each lane constant
    /// ([`InputKind::Lane`]) its whole number in that lane (`constants`; one it lacks is
    /// valued by `input`, in every lane), a read of lane k its operand's value in lane k, in
    /// every lane, and every other input `input`'s value in every lane.
    pub fn eval_lanes(
        &self,
        roots: &[NodeId],
        input: &dyn Fn(InputId) -> f64,
        constants: &[[i8; 4]],
    ) -> Vec<[f64; 4]> {
        let mut value = vec![[f64::NAN; 4]; self.len()];
        let q = |i: u8| InputId::of(InputKind::Q(i)).map_or(f64::NAN, input);
        for id in self.reachable(roots) {
            let mut x = [0.0; 4];
            for (l, slot) in x.iter_mut().enumerate() {
                let lane_input = |i: InputId| match i.kind() {
                    InputKind::Lane(k) => constants
                        .get(usize::from(k))
                        .map_or_else(|| input(i), |c| f64::from(c[l])),
                    _ => input(i),
                };
                let v = |n: NodeId| value[n.0 as usize][l];
                let lane_of = |a: NodeId, k: u8| value[a.0 as usize][usize::from(k).min(3)];
                *slot = value_of_node(self, id, v, lane_input, q, lane_of);
            }
            value[id.0 as usize] = x;
        }
        roots.iter().map(|r| value[r.0 as usize]).collect()
    }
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

    /// In lanes a read of lane k holds the operand's lane-k value in every lane; in the
    /// one-lane view it is its operand, as a constant operand's read is the constant.
    #[test]
    fn a_lane_read_takes_its_lane() {
        let mut d = Dag::default();
        let x = d.input(InputId(40));
        let ramp = d.input(InputId::lane(0).expect("lane constant 0"));
        let rx = d.mul(&[ramp, x]);
        let reads: Vec<NodeId> = (0..4).map(|k| d.lane_of(rx, k)).collect();
        let two = d.constant(2.0);
        assert_eq!(d.lane_of(two, 3), two);
        let mut roots = reads.clone();
        roots.push(rx);
        let v = d.eval_lanes(&roots, &|_| 0.5, &[[1, 2, 3, 4]]);
        for (k, read) in v.iter().take(4).enumerate() {
            assert_eq!(*read, [0.5 * (k + 1) as f64; 4], "read of lane {k}");
        }
        assert_eq!(v[4], [0.5, 1.0, 1.5, 2.0]);
        let one = d.eval(&[reads[2], rx], &|i| {
            if i == InputId(40) { 0.5 } else { 3.0 }
        });
        assert_eq!(one, [1.5, 1.5]);
    }
}
