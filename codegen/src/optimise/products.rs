//! Sharing of sub-products across products: `a·b·x`, `a·b·y`, `a·b·z` → `t = a·b` once.
//!
//! Hash-consing shares whole products only, and canonical products are flat, so a pair of
//! factors that occurs in many different products (`c3·s4` in dozens of terms of M) is
//! multiplied again in each. This pass repeatedly takes the pair of factors that occurs in
//! the most products, makes it one node, and puts that node into those products in place of
//! the pair — the classic greedy pairwise CSE. Ties go to the smaller ids, so the result is
//! deterministic. The new product nodes are built without flattening (a product may now
//! contain a product), which the emitter handles like any factor.

use crate::dag::{Dag, FastMap, Node, NodeId};

/// Upper bound on rounds of extraction, to bound the running time on huge functions.
const MAX_ROUNDS: usize = 400;

/// Rewrites the nodes reachable from `roots`; returns the new roots.
pub fn share_pairs(dag: &mut Dag, roots: &[NodeId]) -> Vec<NodeId> {
    let mut roots = roots.to_vec();
    // The reachable nodes and the counts of pairs of distinct factors over the reachable
    // products, kept from round to round: a round changes only the products it rebuilds.
    let mut reachable = dag.reachable(&roots);
    let mut count: FastMap<(NodeId, NodeId), usize> = FastMap::default();
    for &id in &reachable {
        count_pairs(dag, id, &mut count, true);
    }
    // Kept from round to round, so that a round allocates nothing the size of the DAG:
    // the rebuilt node of each reachable node and the chosen pair of each factor (both by
    // id, reset after the round), the factors paired, what the rebuild interned, and the
    // marks of `reachable_after`.
    let mut map: Vec<Option<NodeId>> = Vec::new();
    let mut partner: Vec<Option<(NodeId, NodeId, usize)>> = Vec::new();
    let mut paired: Vec<NodeId> = Vec::new();
    let mut rebuilt: Vec<NodeId> = Vec::new();
    let mut state: Vec<Mark> = Vec::new();
    for _ in 0..MAX_ROUNDS {
        // The most frequent pairs, taken greedily as long as they share no factor, are
        // extracted together in one rebuild (each is what the one-at-a-time greedy would
        // take next, as pairs with disjoint factors do not change each other's counts).
        let mut ranked: Vec<((NodeId, NodeId), usize)> = count
            .iter()
            .filter(|&(_, &n)| n >= 2)
            .map(|(&k, &n)| (k, n))
            .collect();
        if ranked.is_empty() {
            break;
        }
        ranked.sort_by(|a, b| b.1.cmp(&a.1).then(a.0.cmp(&b.0)));
        // Each factor is in at most one chosen pair: its partner, the pair's node and the
        // pair's rank among the chosen, by the factor's id.
        partner.resize(dag.len(), None);
        let mut chosen = 0usize;
        for ((a, b), _) in ranked {
            if partner[a.0 as usize].is_some() || partner[b.0 as usize].is_some() {
                continue;
            }
            let pair = dag.intern_raw(Node::Mul(1.0f64.to_bits(), vec![a, b]));
            rebuilt.push(pair);
            partner[a.0 as usize] = Some((b, pair, chosen));
            partner[b.0 as usize] = Some((a, pair, chosen));
            paired.extend([a, b]);
            chosen += 1;
        }
        let partner_of = |a: NodeId| partner.get(a.0 as usize).copied().flatten();
        // The chosen pairs whose both factors are in `fs` (a product other than the pair's
        // own node `id`), by rank, each once. They are found in the product as it was: a
        // pair's new node is not paired again in the same round (the next round counts it).
        let pairs_in = |id: NodeId, fs: &[NodeId]| -> Vec<(usize, NodeId, NodeId, NodeId)> {
            let mut found: Vec<(usize, NodeId, NodeId, NodeId)> = fs
                .iter()
                .filter_map(|&a| {
                    let (b, pair, rank) = partner_of(a)?;
                    (a < b && id != pair && fs.contains(&b)).then_some((rank, a, b, pair))
                })
                .collect();
            found.sort_unstable();
            found.dedup();
            found
        };
        // Rebuild bottom-up (ids grow from children to parents) with the pairs substituted.
        // A node none of whose children changed and that holds no chosen pair is kept as
        // it is: interning it again would give back its own id.
        map.resize(dag.len(), None);
        let mapped = |x: NodeId, map: &[Option<NodeId>]| map[x.0 as usize].unwrap_or(x);
        for &id in &reachable {
            let changed_child = dag.node(id).children().any(|c| map[c.0 as usize].is_some());
            let new = match dag.node(id) {
                Node::Mul(c, fs) => {
                    let c = *c;
                    // A lone factor with coefficient 1 is replaced by the factor.
                    let lone = fs.len() == 1 && f64::from_bits(c) == 1.0;
                    if !(changed_child || lone || !pairs_in(id, fs).is_empty()) {
                        id
                    } else {
                        let mut fs: Vec<NodeId> = fs.iter().map(|&f| mapped(f, &map)).collect();
                        for (_, a, b, pair) in pairs_in(id, &fs) {
                            if let (Some(i), Some(j)) = (
                                fs.iter().position(|&f| f == a),
                                fs.iter().position(|&f| f == b),
                            ) {
                                let (hi, lo) = if i > j { (i, j) } else { (j, i) };
                                fs.remove(hi);
                                fs.remove(lo);
                                fs.push(pair);
                            }
                        }
                        if fs.len() == 1 && f64::from_bits(c) == 1.0 {
                            fs[0]
                        } else {
                            dag.intern_raw(Node::Mul(c, fs))
                        }
                    }
                }
                _ if !changed_child => id,
                Node::Add(ts) => {
                    let ts: Vec<NodeId> = ts.iter().map(|&t| mapped(t, &map)).collect();
                    dag.intern_raw(Node::Add(ts))
                }
                &Node::Pow(x, n) => dag.intern_raw(Node::Pow(mapped(x, &map), n)),
                &Node::Div(x, y) => dag.intern_raw(Node::Div(mapped(x, &map), mapped(y, &map))),
                &Node::Sin(x) => dag.intern_raw(Node::Sin(mapped(x, &map))),
                &Node::Cos(x) => dag.intern_raw(Node::Cos(mapped(x, &map))),
                &Node::LaneOf(x, k) => dag.intern_raw(Node::LaneOf(mapped(x, &map), k)),
                Node::Const(_) | Node::Input(_) | Node::SinQ(_) | Node::CosQ(_) => id,
            };
            if new != id {
                map[id.0 as usize] = Some(new);
                rebuilt.push(new);
            }
        }
        roots = roots.iter().map(|&r| mapped(r, &map)).collect();
        for &id in &reachable {
            map[id.0 as usize] = None;
        }
        for a in paired.drain(..) {
            partner[a.0 as usize] = None;
        }
        rebuilt.sort_unstable();
        rebuilt.dedup();
        let next = reachable_after(dag, &roots, &reachable, &rebuilt, &mut state);
        // A reached node outside the candidates would be a bug of the bookkeeping above:
        // loud where debug assertions are on, the full search the answer elsewhere.
        debug_assert!(
            next.is_some(),
            "share_pairs: a reachable node outside the candidates"
        );
        let next = next.unwrap_or_else(|| dag.reachable(&roots));
        rebuilt.clear();
        // Both lists are ascending: what left and what joined the reachable set.
        let (mut i, mut j) = (0, 0);
        loop {
            match (reachable.get(i), next.get(j)) {
                (None, None) => break,
                (Some(a), Some(b)) if a == b => {
                    i += 1;
                    j += 1;
                }
                (Some(&a), Some(&b)) if a < b => {
                    count_pairs(dag, a, &mut count, false);
                    i += 1;
                }
                (Some(&a), None) => {
                    count_pairs(dag, a, &mut count, false);
                    i += 1;
                }
                (_, Some(&b)) => {
                    count_pairs(dag, b, &mut count, true);
                    j += 1;
                }
            }
        }
        count.retain(|_, n| *n > 0);
        reachable = next;
    }
    roots
}

/// A node's mark in [`reachable_after`]; `Unseen` outside it.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Mark {
    Unseen,
    Candidate,
    Reached,
}

/// The nodes reachable from `roots` after a round, ascending, found among the candidates:
/// the nodes reachable before it (`before`) and those its rebuild interned (`rebuilt`,
/// new or found again), both ascending. Every child of a candidate that the round kept or
/// built is a candidate, so one sweep from the highest id down finds them (children have
/// smaller ids than parents), without a stack and without sorting. `None` if a root or a
/// reached node's child is not a candidate (then the sweep cannot be trusted). `state` is
/// all `Unseen` before and after.
fn reachable_after(
    dag: &Dag,
    roots: &[NodeId],
    before: &[NodeId],
    rebuilt: &[NodeId],
    state: &mut Vec<Mark>,
) -> Option<Vec<NodeId>> {
    state.resize(dag.len(), Mark::Unseen);
    let mut candidates = Vec::with_capacity(before.len() + rebuilt.len());
    let (mut i, mut j) = (0, 0);
    while i < before.len() || j < rebuilt.len() {
        let next = match (before.get(i), rebuilt.get(j)) {
            (Some(&a), Some(&b)) if a == b => {
                i += 1;
                j += 1;
                a
            }
            (Some(&a), Some(&b)) if a < b => {
                i += 1;
                a
            }
            (Some(&a), None) => {
                i += 1;
                a
            }
            (_, Some(&b)) => {
                j += 1;
                b
            }
            (None, None) => unreachable!("the loop runs while a list has entries"),
        };
        candidates.push(next);
        state[next.0 as usize] = Mark::Candidate;
    }
    let mut complete = true;
    let mut reach = |id: NodeId, state: &mut Vec<Mark>| match state[id.0 as usize] {
        Mark::Unseen => complete = false,
        _ => state[id.0 as usize] = Mark::Reached,
    };
    for &r in roots {
        reach(r, state);
    }
    for &id in candidates.iter().rev() {
        if state[id.0 as usize] == Mark::Reached {
            for c in dag.node(id).children() {
                reach(c, state);
            }
        }
    }
    let found = candidates
        .iter()
        .copied()
        .filter(|id| state[id.0 as usize] == Mark::Reached)
        .collect();
    for &id in &candidates {
        state[id.0 as usize] = Mark::Unseen;
    }
    complete.then_some(found)
}

/// Adds (or with `add` false, takes back) the pairs of distinct factors of `id`, if it is a
/// product, to `count`: each pair of positions once, the smaller id first.
fn count_pairs(dag: &Dag, id: NodeId, count: &mut FastMap<(NodeId, NodeId), usize>, add: bool) {
    if let Node::Mul(_, fs) = dag.node(id) {
        for i in 0..fs.len() {
            for j in i + 1..fs.len() {
                if fs[i] != fs[j] {
                    let key = (fs[i].min(fs[j]), fs[i].max(fs[j]));
                    let n = count.entry(key).or_insert(0);
                    *n = if add { *n + 1 } else { *n - 1 };
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::stats;
    use dynamics_spec::InputId;

    fn inputs(d: &mut Dag, n: u16) -> Vec<NodeId> {
        (0..n).map(|k| d.input(InputId(k))).collect()
    }

    /// `sum` costs `before` operations; after `share_pairs`, `after`, with the same value
    /// (dyadic inputs: every product is exact, whatever its order). The new roots.
    fn shared(d: &mut Dag, sum: NodeId, before: u64, after: u64) -> Vec<NodeId> {
        assert_eq!(stats::emitted(d, &[sum]).total(), before);
        let roots = share_pairs(d, &[sum]);
        assert_eq!(stats::emitted(d, &roots).total(), after);
        let value = |i: InputId| [1.5, -2.0, 0.25, 3.0, -0.75, 0.5, 2.0, -4.0][i.0 as usize];
        assert_eq!(d.eval(&roots, &value), d.eval(&[sum], &value));
        roots
    }

    #[test]
    fn a_pair_in_three_products_is_multiplied_once() {
        let mut d = Dag::default();
        let v = inputs(&mut d, 5);
        let (a, b) = (v[0], v[1]);
        let terms: Vec<NodeId> = v[2..].iter().map(|&x| d.mul(&[a, b, x])).collect();
        let sum = d.add(&terms);
        // a·b·x + a·b·y + a·b·z: six products and two sums, then one product fewer each
        // after the first (a·b once, times x, y and z).
        let roots = shared(&mut d, sum, 8, 6);
        let ab = d.intern_raw(Node::Mul(1.0f64.to_bits(), vec![a, b]));
        let users = d
            .reachable(&roots)
            .into_iter()
            .filter(|&id| matches!(d.node(id), Node::Mul(_, fs) if fs.contains(&ab)))
            .count();
        assert_eq!(users, 3);
    }

    #[test]
    fn a_pair_of_a_pair_and_a_factor_is_taken_in_the_next_round() {
        let mut d = Dag::default();
        let v = inputs(&mut d, 6);
        let (a, b, c) = (v[0], v[1], v[2]);
        let terms: Vec<NodeId> = v[3..].iter().map(|&x| d.mul(&[a, b, c, x])).collect();
        let sum = d.add(&terms);
        // Three products of four factors and two sums: 11. The first round can take one of
        // a·b, a·c, b·c (they share factors), a·b by the smaller ids; the second takes
        // (a·b)·c, which only then occurs three times: 1 + 1 + 3 + 2 = 7 (one round: 9).
        shared(&mut d, sum, 11, 7);
    }

    #[test]
    fn a_factor_paired_in_one_round_can_pair_again_in_the_next() {
        let mut d = Dag::default();
        let v = inputs(&mut d, 8);
        let (a, b, c) = (v[0], v[1], v[2]);
        let mut terms: Vec<NodeId> = v[3..6].iter().map(|&x| d.mul(&[a, b, x])).collect();
        terms.extend(v[6..].iter().map(|&y| d.mul(&[a, c, y])));
        let sum = d.add(&terms);
        // a·b in three products, a·c in two: the first round takes a·b only (they share
        // a), the second a·c: a·b once and three products, a·c once and two, four sums.
        shared(&mut d, sum, 14, 11);
    }

    /// A DAG, its roots, and after a round's like: new nodes over old reachable ones and
    /// over each other, an old unreached node found again, roots among both, an old node
    /// no longer reached. Returns the DAG, the new roots, the nodes reachable
    /// before, the round's interned nodes (ascending), the node that left and the one
    /// found again.
    fn before_and_after() -> (Dag, Vec<NodeId>, Vec<NodeId>, Vec<NodeId>, NodeId, NodeId) {
        let mut d = Dag::default();
        let v = inputs(&mut d, 8);
        let p: Vec<NodeId> = (0..6)
            .map(|k| d.mul(&[v[k], v[k + 1], v[(k + 3) % 8]]))
            .collect();
        let s1 = d.add(&[p[0], p[1], p[2]]);
        let s2 = d.add(&[p[3], p[4], p[5]]);
        // Built before the round but not reached from the old roots.
        let stray = d.intern_raw(Node::Mul(1.0f64.to_bits(), vec![v[2], v[6]]));
        let old_roots = vec![s1, s2, p[5]];
        let before = d.reachable(&old_roots);
        assert!(!before.contains(&stray));
        // s1 rebuilt from new products (one over the stray node, found again); s2 kept;
        // p[5] replaced by a new product of it.
        let n1 = d.intern_raw(Node::Mul(1.0f64.to_bits(), vec![v[0], v[1]]));
        let again = d.intern_raw(Node::Mul(1.0f64.to_bits(), vec![v[2], v[6]]));
        assert_eq!(again, stray);
        let n2 = d.intern_raw(Node::Mul(1.0f64.to_bits(), vec![n1, v[3], again]));
        let t1 = d.intern_raw(Node::Add(vec![n2, p[1], p[2]]));
        let n3 = d.intern_raw(Node::Mul(2.0f64.to_bits(), vec![p[5], v[7]]));
        // What a round records: every node it interned, new or found again, and a kept
        // factor that replaced a product (p[1], reachable before too).
        let mut rebuilt = vec![n1, again, n2, t1, n3, p[1]];
        rebuilt.sort_unstable();
        rebuilt.dedup();
        // A node built later and not reached.
        let _ = d.intern_raw(Node::Mul(3.0f64.to_bits(), vec![p[0], v[7]]));
        (d, vec![t1, s2, n3], before, rebuilt, p[0], stray)
    }

    #[test]
    fn the_sweep_over_the_candidates_is_the_full_search() {
        let (d, roots, before, rebuilt, left, stray) = before_and_after();
        let mut state = Vec::new();
        let found = reachable_after(&d, &roots, &before, &rebuilt, &mut state);
        assert_eq!(found.as_deref(), Some(&d.reachable(&roots)[..]));
        let found = found.unwrap_or_default();
        // p[0] (reached only through the old s1) is gone; the stray node found again is in.
        assert!(!found.contains(&left));
        assert!(found.contains(&stray));
        assert!(state.iter().all(|&m| m == Mark::Unseen));
        // The marks are left clean: a second search gives the same.
        assert_eq!(
            reachable_after(&d, &roots, &before, &rebuilt, &mut state),
            Some(found)
        );
    }

    #[test]
    fn a_reached_node_outside_the_candidates_is_reported() {
        let (d, roots, before, rebuilt, _, stray) = before_and_after();
        let mut state = Vec::new();
        // Without the round's nodes among the candidates, a root is outside them.
        assert_eq!(reachable_after(&d, &roots, &before, &[], &mut state), None);
        // Without the stray node found again, a reached child is outside them.
        let without: Vec<NodeId> = rebuilt.iter().copied().filter(|&n| n != stray).collect();
        assert_eq!(without.len() + 1, rebuilt.len());
        assert_eq!(
            reachable_after(&d, &roots, &before, &without, &mut state),
            None
        );
        assert!(state.iter().all(|&m| m == Mark::Unseen));
    }
}
