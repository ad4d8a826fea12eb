//! The generated code keeps no state: evaluated from six threads at once, the single-state
//! (`f64`) and the four-lane (`F64x4`) paths give bit for bit what a serial run gives.
//!
//! States are a pure function of their index (a generator seeded by it), so every thread
//! makes its own without sharing, and nothing is stored: each range of states is reduced to
//! an order-sensitive hash (FNV-1a) of the bits of every output of every state. The serial
//! and the threaded runs must give the same hash for every range: 10^7 states of inverse
//! dynamics per path, and 10^5 states through every joint-state function.

use dynamics_gen::{DynamicParams, F64x4, Geometry, raw};
use dynamics_tests::reference::{random_geometry, random_inertials};
use dynamics_tests::rng::Rng;
use std::ops::Range;

/// States per hashed range: a multiple of four, so that no lane group straddles two ranges.
const RANGE: usize = 1 << 12;
const THREADS: usize = 6;

/// The fixed robot of the run.
struct Robot {
    params: DynamicParams,
    g: Geometry,
}

fn robot() -> Robot {
    let mut rng = Rng::new(0x10AD);
    let (g, ip) = (random_geometry(&mut rng), random_inertials(&mut rng));
    Robot {
        params: DynamicParams::from_physical(&g, &ip),
        g,
    }
}

type Joints = [[f64; 6]; 3];

/// State `i`: q, q̇ (up to 20 rad/s) and q̈, from a generator seeded by the index alone.
fn joint_state(i: usize) -> Joints {
    let mut rng = Rng::new((i as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ 0x5EED);
    [rng.angles(), rng.vec6(-20.0, 20.0), rng.vec6(-50.0, 50.0)]
}

/// FNV-1a over 64-bit words: order-sensitive, so a reordered or changed output shows.
#[derive(Clone, Copy)]
struct Fnv(u64);

impl Fnv {
    fn new() -> Self {
        Fnv(0xcbf2_9ce4_8422_2325)
    }
    fn add(&mut self, x: f64) {
        for b in x.to_bits().to_le_bytes() {
            self.0 = (self.0 ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3);
        }
    }
}

/// Which outputs a run hashes.
#[derive(Clone, Copy)]
enum Outputs {
    /// τ alone.
    InverseDynamics,
    /// Every joint-state function.
    All,
}

/// The outputs of one state (or of one lane of four), in a fixed order.
fn hash_outputs<T: dynamics_gen::Real>(
    r: &Robot,
    which: Outputs,
    [q, qd, qdd]: &[[T; 6]; 3],
    mut push: impl FnMut(&[T]),
) {
    let (p, pg, g0) = (&r.params.base, &r.params.gravity, r.params.g0);
    push(&raw::inverse_dynamics(q, qd, qdd, p, pg, g0).tau);
    if let Outputs::All = which {
        let m = raw::mass_matrix_upper(q, p);
        push(&[
            m.m11, m.m12, m.m13, m.m14, m.m15, m.m16, m.m22, m.m23, m.m24, m.m25,
        ]);
        push(&[
            m.m26, m.m33, m.m34, m.m35, m.m36, m.m44, m.m45, m.m46, m.m55, m.m56, m.m66,
        ]);
        let d = raw::mass_matrix_dot(q, qd, p);
        push(&[d.m11, d.m12, d.m16, d.m23, d.m35, d.m44, d.m56, d.m66]);
        let c = raw::coriolis_matrix(q, qd, p);
        push(&[
            c.c11, c.c12, c.c21, c.c34, c.c43, c.c55, c.c56, c.c65, c.c66,
        ]);
        let g = raw::gravity_torques(q, pg, g0);
        push(&[g.g1, g.g2, g.g3, g.g4, g.g5, g.g6]);
        push(&raw::bias_forces(q, qd, p, pg, g0).bias);
        let k = raw::link_kinematics(q, qd, qdd, &r.g);
        for v in [k.omega6, k.eps6, k.a_s3, k.a_s6, k.a_st] {
            push(&v);
        }
        let y = raw::regressor(q, qd, qdd, g0);
        for row in [y.y1, y.y2, y.y3, y.y4, y.y5, y.y6] {
            push(&row);
        }
    }
}

/// The hash of a range of states through the single-state path.
fn single(r: &Robot, which: Outputs, states: Range<usize>) -> u64 {
    let mut h = Fnv::new();
    for i in states {
        hash_outputs(r, which, &joint_state(i), |v: &[f64]| {
            v.iter().for_each(|x| h.add(*x));
        });
    }
    h.0
}

/// The hash of a range of states through the four-lane path, lane by lane in state order.
fn four_lanes(r: &Robot, which: Outputs, states: Range<usize>) -> u64 {
    let mut h = Fnv::new();
    for first in states.step_by(4) {
        let four: [Joints; 4] = std::array::from_fn(|l| joint_state(first + l));
        let lanes = std::array::from_fn(|k| F64x4::from_states(&four.map(|s| s[k])));
        let mut outputs: Vec<F64x4> = Vec::new();
        hash_outputs(r, which, &lanes, |v: &[F64x4]| outputs.extend_from_slice(v));
        for lane in 0..4 {
            outputs.iter().for_each(|x| h.add(x.to_array()[lane]));
        }
    }
    h.0
}

type Path = fn(&Robot, Outputs, Range<usize>) -> u64;

fn ranges(n: usize) -> impl Iterator<Item = Range<usize>> {
    (0..n.div_ceil(RANGE)).map(move |k| k * RANGE..((k + 1) * RANGE).min(n))
}

/// The hash of every range, one range after the other in this thread.
fn serial(r: &Robot, which: Outputs, n: usize, path: Path) -> Vec<u64> {
    ranges(n).map(|s| path(r, which, s)).collect()
}

/// The hash of every range, the ranges dealt round-robin to [`THREADS`] threads running at once.
fn threaded(r: &Robot, which: Outputs, n: usize, path: Path) -> Vec<u64> {
    let all: Vec<Range<usize>> = ranges(n).collect();
    let mut hashes = vec![0; all.len()];
    std::thread::scope(|scope| {
        let workers: Vec<_> = (0..THREADS)
            .map(|t| {
                let mine: Vec<(usize, Range<usize>)> = all
                    .iter()
                    .cloned()
                    .enumerate()
                    .skip(t)
                    .step_by(THREADS)
                    .collect();
                scope.spawn(move || {
                    mine.into_iter()
                        .map(|(k, s)| (k, path(r, which, s)))
                        .collect::<Vec<_>>()
                })
            })
            .collect();
        for w in workers {
            for (k, h) in w.join().expect("a worker thread") {
                hashes[k] = h;
            }
        }
    });
    hashes
}

/// Both paths, threaded against serial; a message naming the first range that differs.
fn check(which: Outputs, n: usize) -> Result<(), String> {
    let r = robot();
    for (name, path) in [("f64", single as Path), ("F64x4", four_lanes as Path)] {
        let (t, s) = (threaded(&r, which, n, path), serial(&r, which, n, path));
        if let Some(k) = (0..s.len()).find(|&k| t[k] != s[k]) {
            return Err(format!(
                "{name}: states {:?} hash {:016x} in {THREADS} threads, {:016x} serially",
                ranges(n).nth(k),
                t[k],
                s[k]
            ));
        }
    }
    Ok(())
}

#[test]
fn every_function_from_six_threads_equals_a_serial_run() {
    check(Outputs::All, 100_000).unwrap_or_else(|e| panic!("{e}"));
}

/// 10^7 states per path, threaded and serially: about 27 s at the test profile on two
/// busy cores (a tenth of that in release).
#[test]
fn inverse_dynamics_of_ten_million_states_from_six_threads_equals_a_serial_run() {
    check(Outputs::InverseDynamics, 10_000_000).unwrap_or_else(|e| panic!("{e}"));
}

/// The hash sees a single changed bit and a swap of two states.
#[test]
fn the_range_hash_sees_one_bit_and_the_order() {
    let r = robot();
    let base = single(&r, Outputs::InverseDynamics, 0..8);
    let mut h = Fnv::new();
    for i in [1, 0, 2, 3, 4, 5, 6, 7] {
        hash_outputs(
            &r,
            Outputs::InverseDynamics,
            &joint_state(i),
            |v: &[f64]| {
                v.iter().for_each(|x| h.add(*x));
            },
        );
    }
    assert_ne!(h.0, base, "two states swapped");
    let mut h = Fnv::new();
    for i in 0..8 {
        hash_outputs(
            &r,
            Outputs::InverseDynamics,
            &joint_state(i),
            |v: &[f64]| {
                for (k, x) in v.iter().enumerate() {
                    let flip = i == 5 && k == 2;
                    h.add(if flip {
                        f64::from_bits(x.to_bits() ^ 1)
                    } else {
                        *x
                    });
                }
            },
        );
    }
    assert_ne!(h.0, base, "one bit flipped");
}
