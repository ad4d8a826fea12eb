//! How accurate the generated f64 code is: every function of `dynamics_gen::raw` against
//! the spec evaluated in double-double arithmetic (`dynamics_tests::high_precision`), over
//! 10,000 states that include the hard ones — the wrist singularity (|q5| from 1e-8 to
//! 1e-3), the stretched and the folded arm (q3 − q2 = ∓90° to within 1e-6, where the
//! forearm lines up with the upper arm), large velocities (|q̇| up to 20 rad/s) — and
//! random ones. The error of each output is measured relative to the magnitude of its terms
//! (the value of its formula with every term made non-negative), which is what rounding
//! errors scale with; the table of the largest errors is printed
//! (`cargo test -p dynamics-tests --test accuracy -- --nocapture`) and the bound tested.

use dynamics_gen::raw::{self, CoriolisMatrix, MassMatrixUpper};
use dynamics_gen::{Geometry, InertialParams};
use dynamics_spec::{Spec, load_appendix};
use dynamics_tests::double_double::DoubleDouble as Dd;
use dynamics_tests::high_precision::{Exact, HighPrecision, KINEMATICS};
use dynamics_tests::reference::{random_geometry, random_inertials};
use dynamics_tests::rng::Rng;
use std::f64::consts::FRAC_PI_2;

const STATES: usize = 10_000;
/// The documented bound: every output within 2e-15 of the magnitude of its terms (about
/// nine ulps). Measured over these 10,000 states: at most 6.1e-16 (base parameters; the
/// other functions 4.1e-16).
const BOUND: f64 = 2e-15;
/// The bound of `link_kinematics`, which is emitted from the model's forward recursion, not
/// from the transcribed formulas whose terms define the magnitude: the recursion rounds
/// its own intermediate sums (ω, ε and the accelerations of each origin), so it is judged
/// against a magnitude it does not compute. Measured: at most 3.0e-15 (folded arm).
const RECURSION_BOUND: f64 = 1e-14;

/// The tested bound of one generated function.
fn bound(name: &str) -> f64 {
    if name == "link_kinematics" {
        RECURSION_BOUND
    } else {
        BOUND
    }
}
const G0: f64 = 9.80665;

const CLASSES: [&str; 5] = ["random", "wrist", "stretched", "folded", "fast"];

struct State {
    class: usize,
    q: [f64; 6],
    qd: [f64; 6],
    qdd: [f64; 6],
    g: Geometry,
    ip: InertialParams,
}

fn state(rng: &mut Rng, class: usize) -> State {
    let (g, ip) = (random_geometry(rng), random_inertials(rng));
    let mut q = rng.angles();
    let (mut qd, mut qdd) = (rng.vec6(-3.0, 3.0), rng.vec6(-10.0, 10.0));
    let sign = |rng: &mut Rng| {
        if rng.uniform(0.0, 1.0) < 0.5 {
            -1.0
        } else {
            1.0
        }
    };
    match CLASSES[class] {
        "wrist" => q[4] = sign(rng) * 10f64.powf(rng.uniform(-8.0, -3.0)),
        // Link 3 turns relative to link 2 by q3 − q2; at ∓90° its forearm axis (y3) lies
        // along the upper arm (x2), pointing away from the shoulder or back along it.
        "stretched" | "folded" => {
            let offset = if CLASSES[class] == "stretched" {
                -FRAC_PI_2
            } else {
                FRAC_PI_2
            };
            q[2] = q[1] + offset + rng.uniform(-1e-6, 1e-6);
        }
        "fast" => {
            qd = std::array::from_fn(|_| sign(rng) * rng.uniform(10.0, 20.0));
            qdd = rng.vec6(-50.0, 50.0);
            if rng.uniform(0.0, 1.0) < 0.5 {
                q[4] = sign(rng) * 10f64.powf(rng.uniform(-8.0, -3.0));
            }
        }
        _ => {}
    }
    State {
        class,
        q,
        qd,
        qdd,
        g,
        ip,
    }
}

fn states() -> Vec<State> {
    let mut rng = Rng::new(0xACC);
    (0..STATES)
        .map(|i| state(&mut rng, i % CLASSES.len()))
        .collect()
}

fn upper(u: &MassMatrixUpper) -> [f64; 21] {
    [
        u.m11, u.m12, u.m13, u.m14, u.m15, u.m16, u.m22, u.m23, u.m24, u.m25, u.m26, u.m33, u.m34,
        u.m35, u.m36, u.m44, u.m45, u.m46, u.m55, u.m56, u.m66,
    ]
}

fn full(c: &CoriolisMatrix) -> [f64; 36] {
    [
        c.c11, c.c12, c.c13, c.c14, c.c15, c.c16, c.c21, c.c22, c.c23, c.c24, c.c25, c.c26, c.c31,
        c.c32, c.c33, c.c34, c.c35, c.c36, c.c41, c.c42, c.c43, c.c44, c.c45, c.c46, c.c51, c.c52,
        c.c53, c.c54, c.c55, c.c56, c.c61, c.c62, c.c63, c.c64, c.c65, c.c66,
    ]
}

fn upper_names(prefix: &str) -> Vec<String> {
    (1..=6)
        .flat_map(|i| (i..=6).map(move |j| format!("{prefix}{i}{j}")))
        .collect()
}

/// The largest relative error of one function in one class of states, and where.
#[derive(Clone, Default)]
struct Worst {
    error: f64,
    output: String,
    state: usize,
}

/// Whether error `new` is worse than `old`: a NaN (from a NaN output) is the worst of all.
fn is_worse(new: f64, old: f64) -> bool {
    new.is_nan() || new > old
}

/// Per function (in the order of [`FUNCTIONS`]), per class; and the largest inconsistency
/// of the truth itself (see [`Table::check_truth`]).
struct Table(Vec<[Worst; 5]>, f64);

/// How far two exact paths to τ may differ, relative to τ's magnitude: double-double
/// rounding (~1e-31) with a wide margin, and far below the ~1e-16 of an f64 truth.
const TRUTH_CONSISTENCY: f64 = 1e-24;

const FUNCTIONS: [&str; 10] = [
    "base_parameters",
    "gravity_parameters",
    "mass_matrix_upper",
    "mass_matrix_dot",
    "coriolis_matrix",
    "gravity_torques",
    "bias_forces",
    "inverse_dynamics",
    "link_kinematics",
    "regressor",
];

impl Table {
    fn record(
        &mut self,
        function: usize,
        s: (usize, usize),
        names: &[String],
        got: &[f64],
        want: &[Exact],
    ) {
        assert_eq!(
            got.len(),
            want.len(),
            "{}: output count",
            FUNCTIONS[function]
        );
        assert_eq!(
            got.len(),
            names.len(),
            "{}: name count",
            FUNCTIONS[function]
        );
        let worst = &mut self.0[function][s.1];
        for ((g, w), name) in got.iter().zip(want).zip(names) {
            let e = w.relative_error(*g);
            if is_worse(e, worst.error) {
                *worst = Worst {
                    error: e,
                    output: name.clone(),
                    state: s.0,
                };
            }
        }
    }

    /// The truth must be more precise than what it measures: the regressor's exact columns
    /// times the parameters give the exact τ (τ is linear in π), to double-double rounding.
    /// A truth that lost its low parts would agree only to ~1e-16 and fail here, where the
    /// bound on the generated code could not tell.
    fn check_truth(&mut self, y: &[Exact], pi: &[f64], tau: &[Exact]) {
        for (i, t) in tau.iter().enumerate() {
            let sum = y[i * pi.len()..(i + 1) * pi.len()]
                .iter()
                .zip(pi)
                .fold(Dd::from_f64(0.0), |acc, (e, p)| {
                    acc + e.value * Dd::from_f64(*p)
                });
            let off = (sum - t.value).abs().to_f64() / t.magnitude.max(f64::MIN_POSITIVE);
            if is_worse(off, self.1) {
                self.1 = off;
            }
        }
    }

    fn max(&self, function: usize) -> &Worst {
        self.0[function]
            .iter()
            .max_by(|a, b| a.error.total_cmp(&b.error))
            .expect("five classes")
    }

    fn render(&self) -> String {
        let mut out = format!("{:<20}", "max |err|/magnitude");
        for c in CLASSES {
            out += &format!(" {c:>10}");
        }
        out += "   worst output (state)\n";
        for (f, row) in self.0.iter().enumerate() {
            out += &format!("{:<20}", FUNCTIONS[f]);
            for w in row {
                out += &format!(" {:>10.2e}", w.error);
            }
            let m = self.max(f);
            out += &format!("   {} (#{})\n", m.output, m.state);
        }
        out += &format!("truth: Y·π − τ within {:.2e} of τ's magnitude\n", self.1);
        out
    }
}

/// Every generated function at every state against its exact value, in two threads (the
/// double-double truth takes some 7 ms per state at the test profile's opt-level).
fn measure(spec: &Spec, states: &[State]) -> Table {
    let (a, b) = states.split_at(states.len() / 2);
    let (ta, tb) = std::thread::scope(|s| {
        let ta = s.spawn(|| measure_serial(spec, a, 0));
        let tb = measure_serial(spec, b, a.len());
        (ta.join().expect("the measuring thread"), tb)
    });
    let mut table = ta;
    for (row, other) in table.0.iter_mut().zip(tb.0) {
        for (w, o) in row.iter_mut().zip(other) {
            if is_worse(o.error, w.error) {
                *w = o;
            }
        }
    }
    if is_worse(tb.1, table.1) {
        table.1 = tb.1;
    }
    table
}

fn measure_serial(spec: &Spec, states: &[State], first: usize) -> Table {
    let mut hp = HighPrecision::new(spec);
    let mut table = Table(vec![Default::default(); FUNCTIONS.len()], 0.0);
    let p_names: Vec<String> = raw::BaseParams::NAMES
        .iter()
        .map(|s| s.to_string())
        .collect();
    let pg_names: Vec<String> = raw::GravityParams::NAMES
        .iter()
        .map(|s| s.to_string())
        .collect();
    let m_names = upper_names("M");
    let dm_names = upper_names("dM");
    let c_names: Vec<String> = (11..=66)
        .filter(|n| (1..=6).contains(&(n / 10)) && (1..=6).contains(&(n % 10)))
        .map(|n| format!("C{n}"))
        .collect();
    let vec_names = |p: &str| (1..=6).map(|i| format!("{p}{i}")).collect::<Vec<_>>();
    let (g_names, bias_names, tau_names) = (vec_names("G"), vec_names("bias"), vec_names("tau"));
    let k_names: Vec<String> = KINEMATICS
        .iter()
        .flat_map(|n| ["x", "y", "z"].map(|c| format!("{n}.{c}")))
        .collect();
    let y_names: Vec<String> = (1..=6)
        .flat_map(|i| raw::REGRESSOR_PARAMS.map(|p| format!("Y{i}[{p}]")))
        .collect();
    for (n, st) in states.iter().enumerate() {
        let s = (first + n, st.class);
        let (q, qd, qdd) = (&st.q, &st.qd, &st.qdd);
        let p = raw::base_parameters(&st.g, &st.ip);
        let pg = raw::gravity_parameters(&st.g, &st.ip);
        table.record(
            0,
            s,
            &p_names,
            &p.to_array(),
            &hp.base_parameters(&st.g, &st.ip),
        );
        table.record(
            1,
            s,
            &pg_names,
            &pg.to_array(),
            &hp.gravity_parameters(&st.g, &st.ip),
        );
        let d = hp.derived((q, qd, qdd), &p, &pg, G0);
        table.record(2, s, &m_names, &upper(&raw::mass_matrix_upper(q, &p)), &d.m);
        table.record(
            3,
            s,
            &dm_names,
            &upper(&raw::mass_matrix_dot(q, qd, &p)),
            &d.m_dot,
        );
        table.record(
            4,
            s,
            &c_names,
            &full(&raw::coriolis_matrix(q, qd, &p)),
            &d.c,
        );
        let g = raw::gravity_torques(q, &pg, G0);
        table.record(5, s, &g_names, &[g.g1, g.g2, g.g3, g.g4, g.g5, g.g6], &d.g);
        table.record(
            6,
            s,
            &bias_names,
            &raw::bias_forces(q, qd, &p, &pg, G0).bias,
            &d.bias,
        );
        let tau = raw::inverse_dynamics(q, qd, qdd, &p, &pg, G0).tau;
        table.record(7, s, &tau_names, &tau, &d.tau);
        let k = raw::link_kinematics(q, qd, qdd, &st.g);
        let got: Vec<f64> = [
            k.omega1, k.omega2, k.omega3, k.omega4, k.omega5, k.omega6, k.eps1, k.eps2, k.eps3,
            k.eps4, k.eps5, k.eps6, k.a_s1, k.a_s2, k.a_s3, k.a_s4, k.a_s5, k.a_s6, k.a_st,
        ]
        .concat();
        table.record(8, s, &k_names, &got, &hp.link_kinematics(q, qd, qdd, &st.g));
        let y = raw::regressor(q, qd, qdd, G0);
        let got = [y.y1, y.y2, y.y3, y.y4, y.y5, y.y6].concat();
        let exact_y = hp.regressor(q, qd, qdd, G0);
        table.record(9, s, &y_names, &got, &exact_y);
        let (pa, pga) = (p.to_array(), pg.to_array());
        let pi: Vec<f64> = raw::REGRESSOR_PARAMS
            .iter()
            .map(|n| {
                let base = raw::BaseParams::NAMES
                    .iter()
                    .position(|m| m == n)
                    .map(|k| pa[k]);
                let grav = raw::GravityParams::NAMES
                    .iter()
                    .position(|m| m == n)
                    .map(|k| pga[k]);
                base.or(grav).expect("a parameter of the regressor")
            })
            .collect();
        table.check_truth(&exact_y, &pi, &d.tau);
    }
    table
}

fn spec() -> Spec {
    load_appendix().unwrap_or_else(|d| panic!("{d}"))
}

#[test]
fn every_generated_function_is_within_the_bound_of_the_exact_value() {
    let spec = spec();
    let table = measure(&spec, &states());
    let text = table.render();
    println!("{text}");
    assert!(
        table.1 <= TRUTH_CONSISTENCY,
        "the exact truth is inconsistent by {:e}: it has lost precision\n{text}",
        table.1
    );
    for (f, name) in FUNCTIONS.iter().enumerate() {
        let w = table.max(f);
        let bound = bound(name);
        assert!(
            w.error <= bound,
            "{name}: {} is off by {:e} of its magnitude at state #{} (bound {bound:e})\n{text}",
            w.output,
            w.error,
            w.state
        );
    }
}
