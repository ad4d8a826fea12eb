//! The input symbols of the model: one table, in a fixed order, shared by the checker,
//! the interpreter and the code generator.

/// What an input symbol stands for.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum InputKind {
    /// Joint position q_i (i = 1…6).
    Q(u8),
    /// Joint velocity q̇_i.
    Qd(u8),
    /// Joint acceleration q̈_i.
    Qdd(u8),
    /// A length or COM coordinate of the kinematic model (MODEL.md); the index is into [`GEOMETRY`].
    Geometry(u8),
    /// The mass of link 1…6, or 7 for the tool.
    Mass(u8),
    /// Inertia-tensor entry: body 1…6 or 7 for the tool, entry index into [`TENSOR_ENTRIES`].
    Inertia(u8, u8),
    /// Base parameter p_k.
    BaseParam(u8),
    /// Gravity parameter pg_k (derived here, not in the paper).
    GravityParam(u8),
    /// The magnitude g0 of gravity, along base −z.
    GravityMagnitude,
    /// The k-th parameter (0-based) a model declares itself (`parameters = (…)` in its
    /// base body): the model's own symbols, named by the model rather than by this table.
    Declared(u8),
    /// Joint torque τ_i (i = 1…6): an input of the generated forward dynamics only, allowed
    /// in no group of the spec.
    Tau(u8),
    /// The k-th value (0-based) of a prepared parameter set: a parameter-only
    /// subexpression of an optimised function, computed once per parameter set instead of
    /// on every call (codegen's `hoist`). Made by codegen alone, named by no spec: its
    /// name starts with `@`, which no identifier of the language does.
    Hoisted(u16),
    /// The k-th lane constant of a function that computes several directions of a
    /// derivative at once, one per SIMD lane (codegen's vectorised derivatives): a whole
    /// number in each lane, the seed of that lane's direction. Made by codegen alone, named
    /// by no spec: its name starts with `%`, which no identifier of the language does.
    Lane(u8),
}

/// How many parameters a model may declare itself.
pub const MAX_DECLARED: u8 = 128;

/// How many values a prepared parameter set may hold ([`InputKind::Hoisted`]).
pub const MAX_HOISTED: u16 = 1024;

/// How many lane constants one vectorised function may use ([`InputKind::Lane`]).
pub const MAX_LANE_CONSTANTS: u8 = 64;

/// How many gravity parameters `pg1`, `pg2`, … the language knows.
pub const MAX_GRAVITY_PARAMS: u8 = 16;

/// Names of the geometric constants, as written in the spec.
pub const GEOMETRY: [&str; 14] = [
    "a1", "a2", "a3", "d4", "d7", "xS2", "yS2", "xS3", "yS3", "zS4", "zS6", "xcT", "ycT", "zcT",
];

/// Names of the six entries of an inertia tensor, as they follow `I2` in `I2xx`.
pub const TENSOR_ENTRIES: [&str; 6] = ["xx", "yy", "zz", "xy", "xz", "yz"];

/// The index of an input in [`INPUTS`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct InputId(pub u16);

/// One input symbol: its spec name and meaning.
#[derive(Clone, Debug)]
pub struct InputDef {
    /// The name in the spec (`qd3`, `xcT`, `I6yz`, `p13`).
    pub name: String,
    /// What it stands for.
    pub kind: InputKind,
}

fn body_suffix(body: u8) -> String {
    if body == 7 {
        "T".to_string()
    } else {
        body.to_string()
    }
}

fn build_inputs() -> Vec<InputDef> {
    let mut v = Vec::new();
    let mut push = |name: String, kind| v.push(InputDef { name, kind });
    for i in 1..=6u8 {
        push(format!("q{i}"), InputKind::Q(i));
    }
    for i in 1..=6u8 {
        push(format!("qd{i}"), InputKind::Qd(i));
    }
    for i in 1..=6u8 {
        push(format!("qdd{i}"), InputKind::Qdd(i));
    }
    for (k, g) in GEOMETRY.iter().enumerate() {
        push((*g).to_string(), InputKind::Geometry(k as u8));
    }
    for b in 1..=7u8 {
        push(format!("m{}", body_suffix(b)), InputKind::Mass(b));
    }
    for b in 1..=7u8 {
        for (e, entry) in TENSOR_ENTRIES.iter().enumerate() {
            push(
                format!("I{}{entry}", body_suffix(b)),
                InputKind::Inertia(b, e as u8),
            );
        }
    }
    for k in 1..=51u8 {
        // The paper has no p8.
        if k != 8 {
            push(format!("p{k}"), InputKind::BaseParam(k));
        }
    }
    for k in 1..=MAX_GRAVITY_PARAMS {
        push(format!("pg{k}"), InputKind::GravityParam(k));
    }
    push("g0".to_string(), InputKind::GravityMagnitude);
    // A declared parameter's name belongs to its model (`Model::parameters`); the slot's
    // own name starts with `$`, which no identifier of the language does, so that no spec
    // can name a slot except by declaring it.
    for k in 0..MAX_DECLARED {
        push(format!("${k}"), InputKind::Declared(k));
    }
    // Last, so that adding them moved no other input's index.
    for i in 1..=6u8 {
        push(format!("tau{i}"), InputKind::Tau(i));
    }
    for k in 0..MAX_HOISTED {
        push(format!("@{k}"), InputKind::Hoisted(k));
    }
    for k in 0..MAX_LANE_CONSTANTS {
        push(format!("%{k}"), InputKind::Lane(k));
    }
    v
}

/// All input symbols, in a fixed order.
pub static INPUTS: std::sync::LazyLock<Vec<InputDef>> = std::sync::LazyLock::new(build_inputs);

/// Looks up an input symbol by its spec name.
pub fn input_by_name(name: &str) -> Option<InputId> {
    INPUTS
        .iter()
        .position(|d| d.name == name)
        .map(|i| InputId(i as u16))
}

impl InputId {
    /// The input's definition.
    pub fn def(self) -> &'static InputDef {
        &INPUTS[usize::from(self.0)]
    }
    /// The input's spec name.
    pub fn name(self) -> &'static str {
        &self.def().name
    }
    /// What the input stands for.
    pub fn kind(self) -> InputKind {
        self.def().kind
    }
    /// The id of the k-th hoisted value ([`InputKind::Hoisted`]); `None` from
    /// [`MAX_HOISTED`] on.
    pub fn hoisted(k: u16) -> Option<InputId> {
        // The hoisted values come just before the lane constants, in order.
        let first = INPUTS.len() - usize::from(MAX_LANE_CONSTANTS) - usize::from(MAX_HOISTED);
        (k < MAX_HOISTED).then(|| InputId(first as u16 + k))
    }
    /// The id of the k-th lane constant ([`InputKind::Lane`]); `None` from
    /// [`MAX_LANE_CONSTANTS`] on.
    pub fn lane(k: u8) -> Option<InputId> {
        // The lane constants are the table's last entries, in order.
        let first = INPUTS.len() - usize::from(MAX_LANE_CONSTANTS);
        (k < MAX_LANE_CONSTANTS).then(|| InputId((first + usize::from(k)) as u16))
    }
    /// The id of the input of the given kind, if there is one (there is no `p8`).
    pub fn of(kind: InputKind) -> Option<InputId> {
        INPUTS
            .iter()
            .position(|d| d.kind == kind)
            .map(|p| InputId(p as u16))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The index helpers find the slots by position in the table; they must name the slot
    /// of the kind they promise, first to last, and nothing beyond.
    #[test]
    fn hoisted_and_lane_ids_are_their_kinds() {
        for k in [0, 1, MAX_HOISTED - 1] {
            let id = InputId::hoisted(k).expect("a hoisted slot");
            assert_eq!(id.kind(), InputKind::Hoisted(k));
            assert_eq!(id.name(), format!("@{k}"));
        }
        assert_eq!(InputId::hoisted(MAX_HOISTED), None);
        for k in [0, 1, MAX_LANE_CONSTANTS - 1] {
            let id = InputId::lane(k).expect("a lane constant");
            assert_eq!(id.kind(), InputKind::Lane(k));
            assert_eq!(id.name(), format!("%{k}"));
        }
        assert_eq!(InputId::lane(MAX_LANE_CONSTANTS), None);
    }
}
