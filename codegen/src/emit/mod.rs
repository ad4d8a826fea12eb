//! Turns the optimised DAG of one generated function into Rust tokens: a `let` per shared
//! node (`t_3fa91`, named by a hash of what it computes, written just before its first
//! use), one `let` per output with its value fingerprint, and a struct literal.

pub mod hash;

use crate::dag::{Dag, Node, NodeId};
use crate::stats::OpCount;
use dynamics_spec::{GEOMETRY, InputId, InputKind, TENSOR_ENTRIES};
use proc_macro2::{Ident, Literal, Span, TokenStream};
use quote::{ToTokens, format_ident, quote};
use std::collections::BTreeSet;

/// An argument of a generated function.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Param {
    /// `q: &[f64; 6]`
    Q,
    /// `qd: &[f64; 6]`
    Qd,
    /// `qdd: &[f64; 6]`
    Qdd,
    /// `g: &Geometry`
    Geometry,
    /// `ip: &InertialParams`
    Inertials,
    /// `p: &BaseParams`
    BaseParams,
    /// `pg: &GravityParams`
    GravityParams,
    /// `g0: f64`
    GravityMagnitude,
    /// `prm: &Parameters`: the parameters a model declares itself, one field each.
    Declared,
    /// `tau: &[f64; 6]`: the joint torques (forward dynamics).
    Tau,
    /// `pp: &PreparedPhysical`: the geometry and inertial parameters prepared once, with
    /// the parameter-only values of the functions computed (see `hoist`).
    Prepared,
}

/// How generated code names the inputs whose names are not the language's (a model's
/// declared parameters and the hoisted values of a prepared parameter set), and what its
/// outputs' value fingerprints are valued from.
#[derive(Clone, Copy, Default)]
pub struct InputNames<'a> {
    /// The model's declared parameters ([`InputKind::Declared`]), by index.
    pub declared: &'a [String],
    /// The fields of the prepared parameter set ([`InputKind::Hoisted`]), by index.
    pub hoisted: &'a [String],
    /// The hashes and residues of the hoisted values, so that temporaries and value
    /// fingerprints are those of the function they were hoisted from.
    pub leaves: Option<&'a hash::Leaves>,
    /// The outputs' value fingerprints, in root order, given instead of computed from the
    /// emitted DAG: a specialised function carries its run-time sibling's, valued exactly
    /// at the parameters (see `specialise::exact_fingerprints`).
    pub fingerprints: Option<&'a [String]>,
}

/// One field of the output struct.
#[derive(Clone)]
pub struct OutputValue {
    /// Field name in the struct (`m13`, `omega4`, `p26`).
    pub field: String,
    /// One node for a scalar, three for a vector.
    pub nodes: Vec<NodeId>,
    /// Doc line of the field.
    pub doc: String,
    /// One comment per node, placed above its `let` (equation and spec location).
    pub comments: Vec<String>,
}

/// Everything needed to emit one function.
#[derive(Clone)]
pub struct FunctionPlan {
    /// Function name.
    pub name: String,
    /// Doc comment lines of the function.
    pub doc: Vec<String>,
    /// Arguments, in order.
    pub params: Vec<Param>,
    /// Output struct name.
    pub output_struct: String,
    /// Doc lines of the output struct.
    pub struct_doc: Vec<String>,
    /// Whether the output struct is defined in this file (false: it is defined elsewhere).
    pub define_struct: bool,
    /// The outputs, in order.
    pub outputs: Vec<OutputValue>,
    /// `Some` for a vectorised function: several directions of a derivative at once, one
    /// per lane of `crate::F64x4`, each output entry one lane of a vector value.
    pub lanes: Option<Lanes>,
}

/// The lanes of a vectorised function ([`FunctionPlan::lanes`]).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Lanes {
    /// The value of lane constant k ([`InputKind::Lane`]) in each of the four lanes.
    pub constants: Vec<[i8; 4]>,
    /// The lane of each output entry, in the order of [`FunctionPlan::roots`].
    pub of_roots: Vec<u8>,
}

impl Lanes {
    /// The lane of output entry `r`: lane 0 where `of_roots` has none, and at most lane 3
    /// (`check_lanes` rejects both before anything is emitted or fingerprinted).
    pub fn of_root(&self, r: usize) -> usize {
        usize::from(self.of_roots.get(r).copied().unwrap_or(0)).min(3)
    }
}

impl FunctionPlan {
    /// The outputs' nodes replaced, in order, by `roots` (those of another DAG of the same
    /// function); nodes beyond `roots` stay.
    pub fn set_roots(&mut self, roots: &[NodeId]) {
        let mut it = roots.iter();
        for n in self.outputs.iter_mut().flat_map(|o| o.nodes.iter_mut()) {
            if let Some(&r) = it.next() {
                *n = r;
            }
        }
    }

    /// The outputs' nodes, in order: the roots of the function's DAG.
    #[must_use]
    pub fn roots(&self) -> Vec<NodeId> {
        self.outputs
            .iter()
            .flat_map(|o| o.nodes.iter().copied())
            .collect()
    }
}

/// The emitted function and its operation counts.
pub struct Emitted {
    /// Tokens of the struct and function.
    pub tokens: TokenStream,
    /// `(variable name, comment)` pairs, to be put above `let NAME =` after formatting.
    pub comments: Vec<(String, String)>,
    /// `(variable name, value fingerprint)` of every output value, in output order.
    pub values: Vec<(String, String)>,
    /// Operations of the emitted code, with common subexpressions shared.
    pub ops: OpCount,
    /// The same operations as costed on the DAG by [`crate::stats::emitted`], which the
    /// optimiser chooses by; a difference from `ops` is a bug of one of the two.
    pub dag_ops: OpCount,
    /// Outputs (by variable name) whose code needed a constant that is not finite, an
    /// overflow or a division by zero of constant folding. Such a function is not
    /// written: `finish_emitted` turns a non-empty list into an error.
    pub non_finite: Vec<String>,
    /// The optimised DAG this was emitted from and the outputs' nodes in it, in order, for a
    /// form optimised without the polynomial expansion (a recursion or a factorisation):
    /// its specialisation folds the parameters into this form instead of optimising again
    /// (see `crate::specialise`). `None` otherwise.
    pub form: Option<Box<(Dag, Vec<NodeId>)>>,
}

/// What precedes an output's value fingerprint in its comment (`// M56: (B.21) … · value
/// #3fa91c0d`); `cargo xtask regen` reads it back from the files on disk.
pub const VALUE_MARK: &str = " · value #";

/// Hex digits of a temporary's name at least; more where two names would share them.
const NAME_DIGITS: usize = 5;

/// The name of each shared node: `t_` and the shortest prefix (at least [`NAME_DIGITS`]
/// hex digits) of its structural hash that no other temporary of the function shares. A
/// name thus depends on the subexpression and on the few temporaries whose hashes begin
/// alike, never on node ids. Equal 64-bit hashes of different nodes (about one function in
/// 10¹³) are told apart by a suffix in id order.
fn temp_names(hashes: &[u64], shared: &[NodeId]) -> Vec<(NodeId, Ident)> {
    hash_names("t_", hashes, shared)
}

/// Names as [`temp_names`] gives them, after `prefix` (`t_` for temporaries, `h_` for the
/// hoisted values of a prepared parameter set).
pub(crate) fn hash_names(prefix: &str, hashes: &[u64], shared: &[NodeId]) -> Vec<(NodeId, Ident)> {
    let mut hex: Vec<(String, NodeId)> = shared
        .iter()
        .map(|&id| (format!("{:016x}", hashes[id.0 as usize]), id))
        .collect();
    hex.sort();
    let common = |a: &str, b: &str| a.bytes().zip(b.bytes()).take_while(|(x, y)| x == y).count();
    let mut out = Vec::with_capacity(hex.len());
    for (k, (h, id)) in hex.iter().enumerate() {
        let before = k.checked_sub(1).map_or(0, |j| common(&hex[j].0, h));
        let after = hex.get(k + 1).map_or(0, |n| common(&n.0, h));
        let digits = (before.max(after) + 1).clamp(NAME_DIGITS, h.len());
        let mut name = format!("{prefix}{}", &h[..digits]);
        // Only a full 64-bit tie is left; number the tied nodes in id order.
        if before.max(after) == h.len() {
            let rank = hex.iter().filter(|(g, n)| g == h && n < id).count();
            name.push_str(&format!("_{rank}"));
        }
        out.push((*id, ident(&name)));
    }
    out
}

/// The Rust field name of a geometric constant of the spec (`xS2` → `x_s2`, `xcT` → `x_ct`).
pub fn geometry_field(spec_name: &str) -> String {
    if spec_name.len() == 3 {
        format!(
            "{}_{}",
            &spec_name[..1],
            spec_name[1..].to_ascii_lowercase()
        )
    } else {
        spec_name.to_string()
    }
}

/// The field and local of the model's k-th declared parameter: its own name (the model
/// checks that it is a lower-case identifier no generated local uses).
fn declared_name(names: &InputNames<'_>, k: u8) -> Ident {
    match names.declared.get(usize::from(k)) {
        Some(name) => ident(name),
        // Not reached for a checked model; the compiler then names the missing field.
        None => format_ident!("undeclared_parameter_{}", k),
    }
}

/// The field and local of the k-th hoisted value of a prepared parameter set.
fn hoisted_name(names: &InputNames<'_>, k: u16) -> Ident {
    match names.hoisted.get(usize::from(k)) {
        Some(name) => ident(name),
        // Not reached: `hoist` names every value it makes; the compiler names the field.
        None => format_ident!("unnamed_prepared_value_{}", k),
    }
}

fn input_tokens(id: InputId, names: &InputNames<'_>) -> TokenStream {
    match id.kind() {
        InputKind::Declared(k) => {
            let f = declared_name(names, k);
            quote!(prm.#f)
        }
        InputKind::Hoisted(k) => {
            let f = hoisted_name(names, k);
            quote!(pp.#f)
        }
        InputKind::Q(i) => ident(&format!("q{i}")).into_token_stream(),
        InputKind::Qd(i) => ident(&format!("qd{i}")).into_token_stream(),
        InputKind::Qdd(i) => ident(&format!("qdd{i}")).into_token_stream(),
        InputKind::Tau(i) => ident(&format!("tau{i}")).into_token_stream(),
        InputKind::Geometry(k) => {
            let f = ident(&geometry_field(GEOMETRY[usize::from(k)]));
            quote!(g.#f)
        }
        InputKind::Mass(b) => {
            let f = if b == 7 {
                ident("m_t")
            } else {
                format_ident!("m{}", b)
            };
            quote!(ip.#f)
        }
        InputKind::Inertia(b, e) => {
            let body = if b == 7 {
                ident("i_t")
            } else {
                format_ident!("i{}", b)
            };
            let entry = ident(TENSOR_ENTRIES[usize::from(e)]);
            quote!(ip.#body.#entry)
        }
        InputKind::BaseParam(k) => {
            let f = format_ident!("p{}", k);
            quote!(p.#f)
        }
        InputKind::GravityParam(k) => {
            let f = format_ident!("pg{}", k);
            quote!(pg.#f)
        }
        InputKind::GravityMagnitude => quote!(g0),
        // Defined at the top of a vectorised function from its constants.
        InputKind::Lane(k) => format_ident!("lane{}", k).into_token_stream(),
    }
}

fn ident(s: &str) -> Ident {
    Ident::new(s, Span::call_site())
}

/// The local of a non-joint input in a generic function (`p13`, `a1`, `x_s2`, `pg3`, `g0`).
pub(crate) fn splat_name(id: InputId, names: &InputNames<'_>) -> Ident {
    match id.kind() {
        InputKind::Declared(k) => declared_name(names, k),
        InputKind::Hoisted(k) => hoisted_name(names, k),
        InputKind::Geometry(k) => ident(&geometry_field(GEOMETRY[usize::from(k)])),
        InputKind::BaseParam(k) => format_ident!("p{}", k),
        InputKind::GravityParam(k) => format_ident!("pg{}", k),
        InputKind::GravityMagnitude => ident("g0"),
        InputKind::Mass(b) => {
            if b == 7 {
                ident("m_t")
            } else {
                format_ident!("m{}", b)
            }
        }
        InputKind::Inertia(b, e) => {
            let body = if b == 7 {
                "i_t".to_string()
            } else {
                format!("i{b}")
            };
            ident(&format!("{body}_{}", TENSOR_ENTRIES[usize::from(e)]))
        }
        InputKind::Q(i) => format_ident!("q{}", i),
        InputKind::Qd(i) => format_ident!("qd{}", i),
        InputKind::Qdd(i) => format_ident!("qdd{}", i),
        InputKind::Tau(i) => format_ident!("tau{}", i),
        InputKind::Lane(k) => format_ident!("lane{}", k),
    }
}

fn literal(x: f64) -> TokenStream {
    let lit = Literal::f64_unsuffixed(x.abs());
    if x < 0.0 { quote!(-#lit) } else { quote!(#lit) }
}

struct Emitter<'a> {
    /// Whether the function is generic over the scalar type `T: crate::Real` (those with
    /// joint-state inputs, so that several states can run in SIMD lanes).
    generic: bool,
    /// Inputs that are not joint states, converted to `T` once at the top (generic only).
    splats: BTreeSet<InputId>,
    /// Constants, named and converted to `T` once at the top (generic only).
    consts: std::collections::BTreeMap<u64, Ident>,
    dag: &'a Dag,
    /// The names of the inputs that are not the language's.
    names: InputNames<'a>,
    uses: Vec<u32>,
    temp_name: Vec<Option<Ident>>,
    ops: OpCount,
    /// Whether `fma` was emitted (the function then imports it).
    used_fma: bool,
    /// The output being emitted, which a non-finite constant is reported against.
    current: String,
    /// See [`Emitted::non_finite`].
    non_finite: Vec<String>,
}

/// How an operand is used by its parent: decides where brackets are needed.
#[derive(Clone, Copy, PartialEq)]
enum Ctx {
    Top,
    Factor,
}

impl Emitter<'_> {
    /// An input as an operand: a joint value, a field of an argument, or (generic) the
    /// local it was converted into.
    fn input(&mut self, id: InputId) -> TokenStream {
        let joint = matches!(
            id.kind(),
            InputKind::Q(_) | InputKind::Qd(_) | InputKind::Qdd(_) | InputKind::Tau(_)
        );
        if !self.generic || joint {
            return input_tokens(id, &self.names);
        }
        self.splats.insert(id);
        splat_name(id, &self.names).into_token_stream()
    }

    /// A constant as an operand; negative constants as `-k`.
    fn lit(&mut self, x: f64) -> TokenStream {
        if !x.is_finite() {
            // A literal cannot be infinite or NaN (and proc_macro2 would panic on one):
            // record the output and write a placeholder that is never emitted.
            if self.non_finite.last() != Some(&self.current) {
                self.non_finite.push(self.current.clone());
            }
            return literal(0.0);
        }
        if !self.generic {
            return literal(x);
        }
        let mag = x.abs();
        let name = self
            .consts
            .entry(mag.to_bits())
            .or_insert_with(|| {
                ident(&format!(
                    "k{}",
                    format!("{mag}")
                        .replace('.', "_")
                        .replace('-', "m")
                        .replace('+', "")
                ))
            })
            .clone();
        if x < 0.0 {
            quote!(-#name)
        } else {
            quote!(#name)
        }
    }

    /// The nodes below `root` not visited yet, children before parents, in operand order.
    fn post_order(&self, root: NodeId, visited: &mut [bool], order: &mut Vec<NodeId>) {
        // An explicit stack: derived functions nest deeply enough to strain a thread's stack.
        let mut stack = vec![(root, false)];
        while let Some((id, expanded)) = stack.pop() {
            if expanded {
                order.push(id);
                continue;
            }
            if std::mem::replace(&mut visited[id.0 as usize], true) {
                continue;
            }
            stack.push((id, true));
            for c in self.dag.node(id).children().rev() {
                if !visited[c.0 as usize] {
                    stack.push((c, false));
                }
            }
        }
    }

    /// Tokens for a node used as an operand: a temporary, a leaf, or the inlined expression.
    fn operand(&mut self, id: NodeId, ctx: Ctx) -> TokenStream {
        if let Some(name) = &self.temp_name[id.0 as usize] {
            return quote!(#name);
        }
        self.inline(id, ctx)
    }

    fn inline(&mut self, id: NodeId, ctx: Ctx) -> TokenStream {
        match self.dag.node(id).clone() {
            Node::Const(b) => {
                let x = f64::from_bits(b);
                let t = self.lit(x);
                if x < 0.0 && ctx == Ctx::Factor {
                    quote!((#t))
                } else {
                    t
                }
            }
            Node::Input(i) => self.input(i),
            Node::SinQ(i) => format_ident!("s{}", i).into_token_stream(),
            Node::CosQ(i) => format_ident!("c{}", i).into_token_stream(),
            Node::Sin(a) | Node::Cos(a) => {
                self.ops.trig += 1;
                let a = self.operand(a, Ctx::Factor);
                let f = if matches!(self.dag.node(id), Node::Sin(_)) {
                    ident("sin")
                } else {
                    ident("cos")
                };
                if self.generic {
                    quote!(T::#f(#a))
                } else {
                    quote!((#a).#f())
                }
            }
            Node::LaneOf(a, k) => {
                self.ops.lane += 1;
                let a = self.operand(a, Ctx::Top);
                // A method call binds tighter than any operator: bracket all but a name.
                let a = if a.clone().into_iter().count() == 1 {
                    a
                } else {
                    quote!((#a))
                };
                let k = Literal::usize_unsuffixed(usize::from(k));
                quote!(#a.broadcast(#k))
            }
            Node::Pow(b, n) => {
                self.ops.mul += u64::from(n - 1);
                let b = self.operand(b, Ctx::Factor);
                let factors: Vec<TokenStream> = (0..n).map(|_| b.clone()).collect();
                join_mul(&factors)
            }
            Node::Div(a, b) => {
                self.ops.div += 1;
                let a = self.operand(a, Ctx::Factor);
                let b = self.operand(b, Ctx::Factor);
                let t = quote!(#a / #b);
                if ctx == Ctx::Factor { quote!((#t)) } else { t }
            }
            Node::Mul(c, factors) => {
                let t = self.product(f64::from_bits(c), &factors);
                let negative = f64::from_bits(c) < 0.0;
                if negative && ctx == Ctx::Factor {
                    quote!((#t))
                } else {
                    t
                }
            }
            Node::Add(terms) if self.has_fma_candidate(&terms) => {
                let (out, call) = self.fused_sum(&terms);
                if ctx == Ctx::Factor && !call {
                    quote!((#out))
                } else {
                    out
                }
            }
            Node::Add(terms) => {
                self.ops.add += terms.len() as u64 - 1;
                let out = self.plain_sum(&terms).unwrap_or_else(|| self.lit(0.0));
                if ctx == Ctx::Factor {
                    quote!((#out))
                } else {
                    out
                }
            }
        }
    }

    /// The magnitude of a negative inlined term (a product with a negative coefficient, or
    /// a negative constant), so that it can be written as a subtraction.
    fn negated(&mut self, t: NodeId) -> Option<TokenStream> {
        match self.dag.node(t).clone() {
            Node::Mul(c, fs)
                if self.temp_name[t.0 as usize].is_none() && f64::from_bits(c) < 0.0 =>
            {
                Some(self.product(f64::from_bits(c).abs(), &fs))
            }
            Node::Const(b) if f64::from_bits(b) < 0.0 => Some(self.lit(f64::from_bits(b).abs())),
            _ => None,
        }
    }

    /// `a + b − c …` with negative terms written as subtractions; `None` for no terms.
    /// Operations are counted by the caller.
    fn plain_sum(&mut self, terms: &[NodeId]) -> Option<TokenStream> {
        let mut acc: Option<TokenStream> = None;
        for &t in terms {
            let neg = self.negated(t);
            acc = Some(match (acc, neg) {
                (None, Some(body)) => quote!(-#body),
                (None, None) => self.operand(t, Ctx::Top),
                (Some(a), Some(body)) => quote!(#a - #body),
                (Some(a), None) => {
                    let body = self.operand(t, Ctx::Top);
                    quote!(#a + #body)
                }
            });
        }
        acc
    }

    /// An inlined product term of a sum that a fused multiply-add can absorb:
    /// (coefficient, factors) with at least two multiplicands.
    fn fusable(&self, t: NodeId) -> Option<(f64, Vec<NodeId>)> {
        if self.temp_name[t.0 as usize].is_some() {
            return None;
        }
        match self.dag.node(t) {
            Node::Mul(c, fs) => {
                let c = f64::from_bits(*c);
                (fs.len() + usize::from(c.abs() != 1.0) >= 2).then(|| (c, fs.clone()))
            }
            _ => None,
        }
    }

    /// Whether tokens of an operand written in top context need brackets as a factor.
    fn needs_parens_as_factor(&self, t: &TokenStream) -> bool {
        t.clone().into_iter().any(|tt| matches!(&tt, proc_macro2::TokenTree::Punct(p) if p.as_char() == '+' || p.as_char() == '-'))
    }

    fn has_fma_candidate(&self, terms: &[NodeId]) -> bool {
        terms.iter().any(|&t| self.fusable(t).is_some())
    }

    /// A sum written as a chain of fused multiply-adds: the other terms first, then each
    /// product `a·b` folded in as `fma(a, b, acc)` (`crate::fma` is `f64::mul_add` where the
    /// target has FMA, `a * b + c` elsewhere). Operation counts are those of the unfused sum.
    fn fused_sum(&mut self, terms: &[NodeId]) -> (TokenStream, bool) {
        self.used_fma = !self.generic;
        self.ops.add += terms.len() as u64 - 1;
        let (products, others): (Vec<NodeId>, Vec<NodeId>) =
            terms.iter().partition(|&&t| self.fusable(t).is_some());
        let mut acc = self.plain_sum(&others);
        for &t in &products {
            let Some((c, fs)) = self.fusable(t) else {
                continue;
            };
            // a·b with b the last factor; the sign and the coefficient go to a.
            let (a_factors, b) = match fs.split_last() {
                Some((&b, rest)) => (rest.to_vec(), b),
                None => continue,
            };
            let b = self.operand(b, Ctx::Top);
            // The multiplication a·b; `product` counts those inside a.
            self.ops.mul += 1;
            let a = match a_factors.as_slice() {
                [] => self.lit(c),
                [f] if c.abs() == 1.0 => {
                    let t = self.operand(*f, Ctx::Top);
                    match (c < 0.0, self.needs_parens_as_factor(&t)) {
                        (false, _) => t,
                        (true, false) => quote!(-#t),
                        (true, true) => quote!(-(#t)),
                    }
                }
                _ => {
                    let t = self.product(c.abs(), &a_factors);
                    if c < 0.0 { quote!(-#t) } else { t }
                }
            };
            acc = Some(match acc {
                None => {
                    let wrap = |t: TokenStream, e: &Self| {
                        if e.needs_parens_as_factor(&t) {
                            quote!((#t))
                        } else {
                            t
                        }
                    };
                    let (a, b) = (wrap(a, self), wrap(b, self));
                    quote!(#a * #b)
                }
                Some(acc) => {
                    if self.generic {
                        quote!(T::fma(#a, #b, #acc))
                    } else {
                        quote!(fma(#a, #b, #acc))
                    }
                }
            });
        }
        let call = !products.is_empty() && (products.len() > 1 || !others.is_empty());
        (acc.unwrap_or_else(|| self.lit(0.0)), call)
    }

    /// `c * f1 * f2 …`; a coefficient of ±1 is not written (−1 as a leading minus).
    fn product(&mut self, c: f64, factors: &[NodeId]) -> TokenStream {
        let mut parts: Vec<TokenStream> = Vec::new();
        if c.abs() != 1.0 {
            let k = self.lit(c.abs());
            parts.push(k);
        }
        for &f in factors {
            parts.push(self.operand(f, Ctx::Factor));
        }
        self.ops.mul += parts.len().saturating_sub(1) as u64;
        let joined = join_mul(&parts);
        if c < 0.0 { quote!(-#joined) } else { joined }
    }
}

fn join_mul(parts: &[TokenStream]) -> TokenStream {
    let mut out = TokenStream::new();
    for (i, p) in parts.iter().enumerate() {
        if i > 0 {
            out.extend(quote!(*));
        }
        out.extend(p.clone());
    }
    out
}

/// `−x` (or `+x`): a product of one factor with coefficient ±1. It costs nothing to inline
/// (a sign flip, or a subtraction in a sum), so it never becomes a temporary.
pub(crate) fn is_negation(dag: &Dag, id: NodeId) -> bool {
    matches!(dag.node(id), Node::Mul(c, fs) if fs.len() == 1 && f64::from_bits(*c).abs() == 1.0)
}

/// Whether a node becomes a temporary (`let t_… = …`): it is used twice or more and is
/// neither a leaf nor a negation. [`crate::stats::emitted`] costs the DAG by this rule.
pub(crate) fn is_temporary(dag: &Dag, uses: &[u32], id: NodeId) -> bool {
    uses[id.0 as usize] >= 2
        && !matches!(
            dag.node(id),
            Node::Const(_) | Node::Input(_) | Node::SinQ(_) | Node::CosQ(_)
        )
        && !is_negation(dag, id)
}

/// Counts how often each reachable node is used, computing children before parents.
pub(crate) fn count_uses(dag: &Dag, roots: &[NodeId]) -> Vec<u32> {
    let mut uses = vec![0u32; dag.len()];
    let mut seen = vec![false; dag.len()];
    let mut stack: Vec<NodeId> = roots.to_vec();
    for r in roots {
        uses[r.0 as usize] += 1;
    }
    while let Some(id) = stack.pop() {
        if std::mem::replace(&mut seen[id.0 as usize], true) {
            continue;
        }
        // A power repeats its base: the base must be computed once, into a temporary.
        let k = if matches!(dag.node(id), Node::Pow(..)) {
            2
        } else {
            1
        };
        for c in dag.node(id).children() {
            uses[c.0 as usize] += k;
            stack.push(c);
        }
    }
    uses
}

/// Emits one function.
pub fn emit(dag: &Dag, plan: &FunctionPlan) -> Emitted {
    emit_with(dag, plan, &[])
}

/// Emits one function whose inputs may include the parameters a model declares itself,
/// named by `declared` (`Model::parameters`).
pub fn emit_with(dag: &Dag, plan: &FunctionPlan, declared: &[String]) -> Emitted {
    emit_named(
        dag,
        plan,
        &InputNames {
            declared,
            ..InputNames::default()
        },
    )
}

/// Emits one function whose inputs may include declared parameters and hoisted values,
/// named by `names`.
pub fn emit_named(dag: &Dag, plan: &FunctionPlan, names: &InputNames<'_>) -> Emitted {
    let roots = plan.roots();
    let default_leaves = hash::Leaves::default();
    let leaves = names.leaves.unwrap_or(&default_leaves);
    let uses = count_uses(dag, &roots);
    // A vectorised function computes in `crate::F64x4` throughout (its body written as a
    // generic one's, with `T` that type) behind a signature of `f64`s.
    let lanes = plan.lanes.as_ref();
    let vectorised = lanes.is_some();
    let generic = plan.params.contains(&Param::Q) || vectorised;
    // Whether the signature and the output struct are generic over `T` too.
    let generic_signature = generic && !vectorised;
    let mut e = Emitter {
        generic,
        splats: BTreeSet::new(),
        consts: std::collections::BTreeMap::new(),
        used_fma: false,
        current: String::new(),
        non_finite: Vec::new(),
        dag,
        names: *names,
        uses,
        temp_name: vec![None; dag.len()],
        ops: OpCount::default(),
    };

    // Joint angles whose sine or cosine is used, and which inputs appear as values.
    let mut sines = BTreeSet::new();
    let mut cosines = BTreeSet::new();
    let mut used_inputs = BTreeSet::new();
    for (i, &u) in e.uses.iter().enumerate() {
        if u == 0 {
            continue;
        }
        match dag.node(NodeId(i as u32)) {
            Node::SinQ(q) => {
                sines.insert(*q);
            }
            Node::CosQ(q) => {
                cosines.insert(*q);
            }
            Node::Input(id) => {
                used_inputs.insert(id.kind());
            }
            _ => {}
        }
    }

    let mut head = TokenStream::new();
    let mut body = TokenStream::new();
    // Destructure the joint arrays: no indexing in generated code.
    for (param, kind_of, prefix) in [
        (Param::Q, InputKind::Q as fn(u8) -> InputKind, "q"),
        (Param::Qd, InputKind::Qd as fn(u8) -> InputKind, "qd"),
        (Param::Qdd, InputKind::Qdd as fn(u8) -> InputKind, "qdd"),
        (Param::Tau, InputKind::Tau as fn(u8) -> InputKind, "tau"),
    ] {
        if !plan.params.contains(&param) {
            continue;
        }
        let names: Vec<Ident> = (1..=6u8)
            .map(|i| {
                let needed = used_inputs.contains(&kind_of(i));
                if needed {
                    format_ident!("{}{}", prefix, i)
                } else {
                    format_ident!("_{}{}", prefix, i)
                }
            })
            .collect();
        let arr = ident(prefix);
        if (1..=6u8).any(|i| used_inputs.contains(&kind_of(i))) {
            if vectorised {
                head.extend(quote!(let [#(#names),*] = #arr.map(T::splat);));
            } else {
                head.extend(quote!(let [#(#names),*] = *#arr;));
            }
        }
    }
    // All sines and cosines in one call: `crate::sin_cos6` reduces and evaluates the six
    // angles together (vectorised), far cheaper than six libm `sin_cos` calls.
    if !sines.is_empty() || !cosines.is_empty() {
        e.ops.trig += (sines.len() + cosines.len()) as u64;
        let name = |set: &BTreeSet<u8>, p: &str, i: u8| {
            if set.contains(&i) {
                format_ident!("{}{}", p, i)
            } else {
                format_ident!("_{}{}", p, i)
            }
        };
        let s: Vec<Ident> = (1..=6u8).map(|i| name(&sines, "s", i)).collect();
        let c: Vec<Ident> = (1..=6u8).map(|i| name(&cosines, "c", i)).collect();
        if vectorised {
            // One evaluation of the six angles, then each value in every lane.
            head.extend(quote!(
                let (s, c) = <f64 as crate::Real>::sin_cos6(q);
                let [#(#s),*] = s.map(T::splat);
                let [#(#c),*] = c.map(T::splat);
            ));
        } else {
            let call = if generic {
                quote!(T::sin_cos6(q))
            } else {
                quote!(crate::sin_cos6(q))
            };
            head.extend(quote!(let ([#(#s),*], [#(#c),*]) = #call;));
        }
    }

    // Shared nodes become temporaries named after what they compute, each written just
    // before the first statement that uses it (a post-order walk from the outputs in output
    // order), so that an edit renames and moves only the temporaries it really changes.
    let shared: Vec<NodeId> = (0..dag.len())
        .map(|i| NodeId(i as u32))
        .filter(|&id| is_temporary(dag, &e.uses, id))
        .collect();
    for (id, name) in temp_names(&hash::structural_with(dag, leaves), &shared) {
        e.temp_name[id.0 as usize] = Some(name);
    }
    let mut visited = vec![false; dag.len()];
    let mut temps_before = |e: &mut Emitter<'_>, root: NodeId, body: &mut TokenStream| {
        let mut order = Vec::new();
        e.post_order(root, &mut visited, &mut order);
        for id in order {
            if let Some(name) = e.temp_name[id.0 as usize].clone() {
                let value = e.inline(id, Ctx::Top);
                body.extend(quote!(let #name = #value;));
            }
        }
    };
    let fingerprints = match names.fingerprints {
        Some(given) => given.to_vec(),
        None => hash::plan_fingerprints(dag, &roots, leaves, lanes),
    };
    let mut root_index = 0usize;
    let mut fingerprint = fingerprints.iter();

    // The scalar of the signature and of the output struct's fields.
    let scalar = if generic_signature {
        quote!(T)
    } else {
        quote!(f64)
    };
    let mut comments = Vec::new();
    let mut values = Vec::new();
    let mut fields = Vec::new();
    let mut struct_fields = Vec::new();
    for out in &plan.outputs {
        let field = ident(&out.field);
        let mut vars = Vec::new();
        for (k, &node) in out.nodes.iter().enumerate() {
            let var = match out.nodes.len() {
                1 => out.field.clone(),
                3 => format!("{}_{}", out.field, ["x", "y", "z"][k]),
                _ => format!("{}_{}", out.field, k + 1),
            };
            let var_ident = ident(&var);
            e.current.clone_from(&var);
            temps_before(&mut e, node, &mut body);
            let value = e.operand(node, Ctx::Top);
            match lanes {
                // One lane of the vector value.
                Some(l) => {
                    let lane = Literal::usize_unsuffixed(l.of_root(root_index));
                    let single = value.clone().into_iter().count() == 1;
                    let value = if single { value } else { quote!((#value)) };
                    body.extend(quote!(let #var_ident = #value.lane(#lane);));
                }
                None => body.extend(quote!(let #var_ident = #value;)),
            }
            root_index += 1;
            let fp = fingerprint.next().cloned().unwrap_or_default();
            let comment = match out.comments.get(k).filter(|c| !c.is_empty()) {
                Some(c) => format!("{c}{VALUE_MARK}{fp}"),
                None => format!("{var}{VALUE_MARK}{fp}"),
            };
            values.push((var.clone(), fp));
            comments.push((var, comment));
            vars.push(var_ident);
        }
        let doc = &out.doc;
        if out.nodes.len() == 1 {
            let v = &vars[0];
            if *v == field {
                fields.push(quote!(#field))
            } else {
                fields.push(quote!(#field: #v))
            }
            struct_fields.push(quote!(#[doc = #doc] pub #field: #scalar));
        } else {
            let n = Literal::usize_unsuffixed(vars.len());
            fields.push(quote!(#field: [#(#vars),*]));
            struct_fields.push(quote!(#[doc = #doc] pub #field: [#scalar; #n]));
        }
    }

    // Generic functions convert their per-robot inputs and constants to `T` once.
    if generic {
        for &id in &e.splats {
            let name = splat_name(id, names);
            if let InputKind::Lane(k) = id.kind() {
                // Every lane constant has values (`finish_emitted` checks it first).
                let values = lanes
                    .and_then(|l| l.constants.get(usize::from(k)))
                    .map_or([0.0; 4], |c| c.map(f64::from))
                    .map(Literal::f64_unsuffixed);
                head.extend(quote!(let #name = T::from_array([#(#values),*]);));
                continue;
            }
            let value = input_tokens(id, names);
            head.extend(quote!(let #name = T::splat(#value);));
        }
        for (&bits, name) in &e.consts {
            let lit = Literal::f64_unsuffixed(f64::from_bits(bits));
            head.extend(quote!(let #name = T::splat(#lit);));
        }
    }

    let params = plan.params.iter().map(|p| match p {
        Param::Q => quote!(q: &[#scalar; 6]),
        Param::Qd => quote!(qd: &[#scalar; 6]),
        Param::Qdd => quote!(qdd: &[#scalar; 6]),
        Param::Tau => quote!(tau: &[#scalar; 6]),
        Param::Geometry => quote!(g: &Geometry),
        Param::Inertials => quote!(ip: &InertialParams),
        Param::BaseParams => quote!(p: &BaseParams),
        Param::GravityParams => quote!(pg: &GravityParams),
        Param::GravityMagnitude => quote!(g0: f64),
        Param::Declared => quote!(prm: &Parameters),
        Param::Prepared => quote!(pp: &PreparedPhysical),
    });
    let fname = ident(&plan.name);
    let sname = ident(&plan.output_struct);
    let fdoc = plan.doc.iter().map(|d| quote!(#[doc = #d]));
    let sdoc = plan.struct_doc.iter().map(|d| quote!(#[doc = #d]));
    // `Default` exists for arrays of up to 32 elements only.
    let default = if plan.outputs.iter().all(|o| o.nodes.len() <= 32) {
        quote!(Default,)
    } else {
        TokenStream::new()
    };
    let struct_generics = if generic_signature {
        quote!(<T = f64>)
    } else {
        TokenStream::new()
    };
    let (fn_generics, ret) = if generic_signature {
        (quote!(<T: crate::Real>), quote!(#sname<T>))
    } else {
        (TokenStream::new(), quote!(#sname))
    };
    let struct_def = if plan.define_struct {
        quote! {
            #(#sdoc)*
            #[derive(Clone, Copy, Debug, #default PartialEq)]
            pub struct #sname #struct_generics { #(#struct_fields),* }
        }
    } else {
        TokenStream::new()
    };
    let fma_import = if e.used_fma {
        quote!(
            use crate::fma;
        )
    } else {
        TokenStream::new()
    };
    let lane_type = if vectorised {
        quote!(
            use crate::Real;
            type T = crate::F64x4;
        )
    } else {
        TokenStream::new()
    };
    let tokens = quote! {
        #struct_def
        #(#fdoc)*
        #[must_use]
        pub fn #fname #fn_generics(#(#params),*) -> #ret {
            #fma_import
            #lane_type
            #head
            #body
            #sname { #(#fields),* }
        }
    };
    Emitted {
        tokens,
        comments,
        values,
        ops: e.ops,
        dag_ops: crate::stats::emitted(dag, &roots),
        non_finite: e.non_finite,
        form: None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn temporary_names_lengthen_only_where_hash_prefixes_clash() {
        let hashes = [
            0x3fa9_1c00_0000_0001,
            0x3fa9_1c00_0000_0002,
            0x1234_5678_9abc_def0,
            0x3fa9_1d00_0000_0000,
        ];
        let shared: Vec<NodeId> = (0..4).map(NodeId).collect();
        let mut names: Vec<(u32, String)> = temp_names(&hashes, &shared)
            .into_iter()
            .map(|(id, n)| (id.0, n.to_string()))
            .collect();
        names.sort();
        assert_eq!(
            names,
            [
                (0, "t_3fa91c0000000001".to_string()),
                (1, "t_3fa91c0000000002".to_string()),
                (2, "t_12345".to_string()),
                (3, "t_3fa91d".to_string()),
            ]
        );
        // A full 64-bit tie is told apart by rank in id order.
        let tied = temp_names(&[7, 7], &[NodeId(1), NodeId(0)]);
        let mut tied: Vec<(u32, String)> = tied
            .into_iter()
            .map(|(id, n)| (id.0, n.to_string()))
            .collect();
        tied.sort();
        assert_eq!(
            tied,
            [
                (0, "t_0000000000000007_0".to_string()),
                (1, "t_0000000000000007_1".to_string()),
            ]
        );
    }
}
