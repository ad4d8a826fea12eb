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
        // pair's rank among the chosen.
        let mut partner: FastMap<NodeId, (NodeId, NodeId, usize)> = FastMap::default();
        let mut chosen = 0usize;
        for ((a, b), _) in ranked {
            if partner.contains_key(&a) || partner.contains_key(&b) {
                continue;
            }
            let pair = dag.intern_raw(Node::Mul(1.0f64.to_bits(), vec![a, b]));
            partner.insert(a, (b, pair, chosen));
            partner.insert(b, (a, pair, chosen));
            chosen += 1;
        }
        // The chosen pairs whose both factors are in `fs` (a product other than the pair's
        // own node `id`), by rank, each once. They are found in the product as it was: a
        // pair's new node is not paired again in the same round (the next round counts it).
        let pairs_in = |id: NodeId, fs: &[NodeId]| -> Vec<(usize, NodeId, NodeId, NodeId)> {
            let mut found: Vec<(usize, NodeId, NodeId, NodeId)> = fs
                .iter()
                .filter_map(|&a| {
                    let &(b, pair, rank) = partner.get(&a)?;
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
        let mut map: Vec<Option<NodeId>> = vec![None; dag.len()];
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
            }
        }
        roots = roots.iter().map(|&r| mapped(r, &map)).collect();
        // Both lists are ascending: what left and what joined the reachable set.
        let next = dag.reachable(&roots);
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
