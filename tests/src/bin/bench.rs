//! `cargo xtask bench`: nanoseconds per call (median of samples) of the generated
//! functions, the spec interpreter, the hand-written reference and the peers that
//! `cargo xtask bench` built (Pinocchio, Pinocchio on CasADi emitted as C, dynibo; see
//! tests/peers/README.md), all measured in the same run, with every ratio peer/ours.
//!
//! Each sample runs a function over a fixed set of varying random states and divides by
//! the number of calls; results go through `black_box` so that nothing is optimised away.
//! Every peer's values are checked against ours on all states before its timings are
//! shown ([`dynamics_tests::peers::check`]). Each peer runs four times: before ours, after
//! the one-state table, after the four-lane table and the slow rows (the reference's and
//! the interpreter's), and after the constants table; each ratio takes the peer's timing
//! at the moment our row was timed, interpolated geometrically between the two runs
//! around it ([`at_moment`]), so that a steady drift of the machine's speed cancels to
//! first order, up to where within its run a peer times each function. Not part of CI:
//! speed is measured here, never asserted.
//!
//! Arguments: `--write-input DIR` writes the peers' input (DIR/input.txt) and the serial
//! twin's URDF (DIR/arm.urdf) and exits; otherwise `--peer-dir DIR` (where those files are
//! written), `--peer LABEL=PATH` per peer binary (run as `PATH DIR/arm.urdf < input`), and
//! `--not-run LABEL=WHY` per peer that could not be built, to be named under the table.

use dynamics_gen::{DynamicParams, F64x4, Geometry, InertialParams, example_robot, raw};
use dynamics_spec::{Evaluator, Group};
use dynamics_tests::oracle::{set_base_params, set_geometry, set_inertials, set_joints};
use dynamics_tests::peers;
use dynamics_tests::reference::{self, random_geometry, random_inertials};
use dynamics_tests::rng::Rng;
use std::collections::BTreeMap;
use std::hint::black_box;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::LazyLock;
use std::time::Instant;

const STATES: usize = 256;
const SAMPLES: usize = 21;

use peers::State;

/// The bench's clock: moments are seconds since its first use.
static START: LazyLock<Instant> = LazyLock::new(Instant::now);

fn now() -> f64 {
    START.elapsed().as_secs_f64()
}

/// A timing of ours: ns per call and the moment it was taken (the midpoint of its samples,
/// seconds on the bench's clock), at which the peers' timings are read.
#[derive(Clone, Copy)]
struct Timing {
    ns: f64,
    at: f64,
}

/// Median ns per evaluated state of `f` over `items`, each item holding `per_item` states.
///
/// The whole result goes through `black_box`: the generated functions are generic and so
/// inlined here, and a benchmark that kept one output would let the compiler drop the work
/// of all the others.
fn time_over<S, R>(
    mut f: impl FnMut(&S) -> R,
    items: &[S],
    per_item: usize,
    min_calls: usize,
) -> Timing {
    let reps = (min_calls / items.len()).max(1);
    let begin = now();
    let mut samples = Vec::with_capacity(SAMPLES);
    for _ in 0..SAMPLES {
        let start = Instant::now();
        for _ in 0..reps {
            for s in items {
                black_box(f(black_box(s)));
            }
        }
        samples.push(start.elapsed().as_nanos() as f64 / (reps * items.len() * per_item) as f64);
    }
    samples.sort_by(f64::total_cmp);
    Timing {
        ns: samples[SAMPLES / 2],
        at: (begin + now()) / 2.0,
    }
}

/// Median ns per call of `f` over single states.
fn time<R>(f: impl FnMut(&State) -> R, states: &[State], min_calls: usize) -> Timing {
    time_over(f, states, 1, min_calls)
}

/// Median ns per state of `f` over groups of four states.
fn time4<R>(f: impl FnMut(&State4) -> R, groups: &[State4], min_calls: usize) -> Timing {
    time_over(f, groups, 4, min_calls)
}

struct State4 {
    q: [F64x4; 6],
    qd: [F64x4; 6],
    qdd: [F64x4; 6],
}

/// The command line: see the module documentation.
#[derive(Default)]
struct Args {
    write_input: Option<PathBuf>,
    peer_dir: Option<PathBuf>,
    peers: Vec<(String, PathBuf)>,
    not_run: Vec<(String, String)>,
}

fn parse_args() -> Result<Args, String> {
    let mut a = Args::default();
    let mut it = std::env::args().skip(1);
    while let Some(arg) = it.next() {
        let mut value = || it.next().ok_or(format!("`{arg}` needs a value"));
        let pair = |v: String| -> Result<(String, String), String> {
            v.split_once('=')
                .map(|(l, r)| (l.to_string(), r.to_string()))
                .ok_or(format!("`{arg} {v}`: expected LABEL=VALUE"))
        };
        match arg.as_str() {
            "--write-input" => a.write_input = Some(value()?.into()),
            "--peer-dir" => a.peer_dir = Some(value()?.into()),
            "--peer" => {
                let (l, p) = pair(value()?)?;
                a.peers.push((l, p.into()));
            }
            "--not-run" => a.not_run.push(pair(value()?)?),
            _ => return Err(format!("unknown argument `{arg}`")),
        }
    }
    if !a.peers.is_empty() && a.peer_dir.is_none() {
        return Err("`--peer` needs `--peer-dir DIR` (where the input and the URDF go)".into());
    }
    Ok(a)
}

/// Writes the peers' input and the serial twin's URDF into `dir`.
fn write_peer_files(dir: &Path, input: &str, urdf: &str) -> Result<(), String> {
    std::fs::create_dir_all(dir).map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
    for (name, text) in [("input.txt", input), ("arm.urdf", urdf)] {
        let path = dir.join(name);
        std::fs::write(&path, text).map_err(|e| format!("cannot write {}: {e}", path.display()))?;
    }
    Ok(())
}

/// One run of a peer: its timings (`time KEY ns`) and the moment of the run (its midpoint,
/// seconds on the bench's clock).
struct Run {
    at: f64,
    timings: BTreeMap<String, f64>,
}

/// Runs every peer that agreed once more (its run number `run`, the first being 1), adding
/// the run to its list; a peer that fails now is named in `failed` and keeps its earlier
/// runs.
fn run_peers_again(
    run: usize,
    args: &Args,
    agreed: &mut [(String, Vec<Run>)],
    failed: &mut Vec<(String, String)>,
    input: &str,
    states: &[State],
    params: &DynamicParams,
) {
    let Some(dir) = &args.peer_dir else {
        return;
    };
    for (label, runs) in agreed {
        let Some((_, bin)) = args.peers.iter().find(|(l, _)| l == label) else {
            continue;
        };
        eprintln!("running {label} again ({})…", bin.display());
        match run_peer(bin, &dir.join("arm.urdf"), input, states, params) {
            Ok((again, _)) => runs.push(again),
            Err(e) => {
                eprintln!("{label}, run {run}: {e}");
                failed.push((format!("{label} (run {run})"), e));
            }
        }
    }
}

/// Runs one peer binary on the input, checks all it prints against ours, and returns the
/// run (its moment: the midpoint from its start to its exit) with the worst relative
/// difference per quantity.
fn run_peer(
    bin: &Path,
    urdf: &Path,
    input: &str,
    states: &[State],
    params: &DynamicParams,
) -> Result<(Run, BTreeMap<&'static str, f64>), String> {
    let begin = now();
    let mut child = Command::new(bin)
        .arg(urdf)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .map_err(|e| format!("cannot run {}: {e}", bin.display()))?;
    child
        .stdin
        .take()
        .ok_or("no stdin")?
        .write_all(input.as_bytes())
        .map_err(|e| format!("writing to {}: {e}", bin.display()))?;
    let out = child.wait_with_output().map_err(|e| e.to_string())?;
    let at = (begin + now()) / 2.0;
    if !out.status.success() {
        return Err(format!(
            "{} failed ({}): {}",
            bin.display(),
            out.status,
            String::from_utf8_lossy(&out.stderr).trim()
        ));
    }
    let checked = peers::check(&String::from_utf8_lossy(&out.stdout), states, params)?;
    let run = Run {
        at,
        timings: checked.timings,
    };
    Ok((run, checked.agreement))
}

/// One row of the table: a function of ours, its timings, and the key under which the
/// peers print the timing of their counterpart.
struct Row {
    name: &'static str,
    /// Ours: ns per call (NaN: not generated yet) and when it was timed.
    ours: Timing,
    interpreter: f64,
    reference: f64,
    /// The peers' `time KEY` of the counterpart.
    peer: Option<&'static str>,
}

fn row(name: &'static str, ours: Timing, peer: Option<&'static str>) -> Row {
    Row {
        name,
        ours,
        interpreter: f64::NAN,
        reference: f64::NAN,
        peer,
    }
}

fn main() {
    let args = parse_args().unwrap_or_else(|e| {
        eprintln!("bench: {e}");
        std::process::exit(2);
    });
    let mut rng = Rng::new(2024);
    let (g, ip) = (random_geometry(&mut rng), random_inertials(&mut rng));
    let params = DynamicParams::from_physical(&g, &ip);
    let p = params.base;
    let states = peers::random_states(&mut rng, STATES, &params);
    let input = peers::input(&g, &ip, params.g0, &states);
    let urdf = dynamics_tests::urdf::serial_twin(&g, &ip);
    if let Some(dir) = &args.write_input {
        if let Err(e) = write_peer_files(dir, &input, &urdf) {
            eprintln!("bench: {e}");
            std::process::exit(1);
        }
        return;
    }
    // Peers first: a peer that disagrees is named before minutes of timing.
    // Each peer that agreed with ours, with its runs.
    let mut agreed: Vec<(String, Vec<Run>)> = Vec::new();
    let mut failed: Vec<(String, String)> = Vec::new();
    if let Some(dir) = &args.peer_dir {
        if let Err(e) = write_peer_files(dir, &input, &urdf) {
            eprintln!("bench: {e}");
            std::process::exit(1);
        }
        for (label, bin) in &args.peers {
            eprintln!("running {label} ({})…", bin.display());
            match run_peer(bin, &dir.join("arm.urdf"), &input, &states, &params) {
                Ok((run, agreement)) => {
                    let worst: Vec<String> = agreement
                        .iter()
                        .map(|(k, d)| format!("{k} {d:.0e}"))
                        .collect();
                    eprintln!(
                        "{label} agrees with ours (worst relative difference): {}",
                        worst.join(", ")
                    );
                    agreed.push((label.clone(), vec![run]));
                }
                Err(e) => {
                    eprintln!("{label}: {e}");
                    failed.push((label.clone(), e));
                }
            }
        }
    }
    let spec = dynamics_spec::load_appendix().unwrap_or_else(|d| panic!("{d}"));
    let calls = 200_000;

    let (gv, g0) = (&params.gravity, params.g0);
    let gen_m = time(|s| raw::mass_matrix_upper(&s.q, &p), &states, calls);
    let gen_m_cb = time(|s| raw::mass_matrix_physical(&s.q, &g, &ip), &states, calls);
    // The physical parameters prepared once (outside the timing), as a controller would.
    let pp = raw::prepare_physical(&g, &ip);
    let gen_prepare = time(
        |_| raw::prepare_physical(black_box(&g), black_box(&ip)),
        &states,
        calls,
    );
    let gen_m_pp = time(
        |s| raw::mass_matrix_physical_prepared(&s.q, &pp),
        &states,
        calls,
    );
    let gen_tau_pp = time(
        |s| raw::inverse_dynamics_physical_prepared(&s.q, &s.qd, &s.qdd, &pp, params.g0),
        &states,
        calls,
    );
    let gen_fd_pp = time(
        |s| raw::forward_dynamics_physical_prepared(&s.q, &s.qd, &s.tau, &pp, params.g0),
        &states,
        calls,
    );
    let gen_c = time(|s| raw::coriolis_matrix(&s.q, &s.qd, &p), &states, calls);
    let gen_mc = time(
        |s| {
            (
                raw::mass_matrix_upper(&s.q, &p),
                raw::coriolis_matrix(&s.q, &s.qd, &p),
            )
        },
        &states,
        calls,
    );
    let gen_k = time(
        |s| raw::link_kinematics(&s.q, &s.qd, &s.qdd, &g),
        &states,
        calls,
    );
    let gen_p = time(
        |_| raw::base_parameters(black_box(&g), black_box(&ip)),
        &states,
        calls,
    );
    let gen_tau = time(
        |s| raw::inverse_dynamics(&s.q, &s.qd, &s.qdd, &p, gv, g0),
        &states,
        calls,
    );
    let gen_tau_ne = time(
        |s| raw::inverse_dynamics_physical(&s.q, &s.qd, &s.qdd, &g, &ip, g0),
        &states,
        calls,
    );
    let gen_dtau = time(
        |s| raw::inverse_dynamics_derivatives(&s.q, &s.qd, &s.qdd, &p, gv, g0),
        &states,
        calls / 4,
    );
    // The forward-dynamics derivatives at the states' τ (the torques of their q̈).
    let gen_fwd_d = time(
        |s| {
            dynamics_gen::forward_dynamics_derivatives(
                &s.q.into(),
                &s.qd.into(),
                &s.tau.into(),
                &params,
            )
        },
        &states,
        calls / 4,
    );
    let gen_dtau_ne = time(
        |s| raw::inverse_dynamics_derivatives_physical(&s.q, &s.qd, &s.qdd, &g, &ip, g0),
        &states,
        calls / 4,
    );
    let gen_dtau_vec = time(
        |s| raw::inverse_dynamics_derivatives_physical_vectorised(&s.q, &s.qd, &s.qdd, &g, &ip, g0),
        &states,
        calls / 4,
    );
    // The same through the facade of the physical parameters: one generated function.
    let gen_fwd_d_ne = time(
        |s| {
            dynamics_gen::forward_dynamics_derivatives_physical(
                &s.q.into(),
                &s.qd.into(),
                &s.tau.into(),
                &g,
                &ip,
                g0,
            )
        },
        &states,
        calls / 4,
    );
    // The generated function itself, as the other rows time theirs: no checks of the
    // inputs or the pivots and no conversion to nalgebra (Pinocchio's
    // computeABADerivatives checks neither and writes into its Data).
    let gen_fwd_d_raw = time(
        |s| raw::forward_dynamics_derivatives_physical_vectorised(&s.q, &s.qd, &s.tau, &g, &ip, g0),
        &states,
        calls / 4,
    );
    let gen_bias = time(
        |s| raw::bias_forces(&s.q, &s.qd, &p, gv, g0),
        &states,
        calls,
    );
    let gen_y = time(
        |s| raw::regressor(&s.q, &s.qd, &s.qdd, g0),
        &states,
        calls / 4,
    );
    let gen_fd = time(
        |s| raw::forward_dynamics(&s.q, &s.qd, &s.tau, &p, gv, g0),
        &states,
        calls,
    );
    let gen_minv = time(|s| raw::mass_matrix_inverse(&s.q, &p), &states, calls);
    let gen_fd_phys = time(
        |s| raw::forward_dynamics_physical(&s.q, &s.qd, &s.tau, &g, &ip, g0),
        &states,
        calls,
    );
    // What forward dynamics and M⁻¹ were before they were generated: the facade's M and
    // bias forces, factorised and solved (or inverted) by nalgebra's Cholesky.
    let old_fd = time(
        |s| {
            let m = dynamics_gen::mass_matrix(&s.q.into(), &params);
            let b = dynamics_gen::bias_forces(&s.q.into(), &s.qd.into(), &params);
            nalgebra::Cholesky::new(m).map(|c| c.solve(&(nalgebra::Vector6::from(s.tau) - b)))
        },
        &states,
        calls,
    );
    let old_minv = time(
        |s| {
            nalgebra::Cholesky::new(dynamics_gen::mass_matrix(&s.q.into(), &params))
                .map(|c| c.inverse())
        },
        &states,
        calls,
    );

    let gen_g = time(|s| raw::gravity_torques(&s.q, gv, g0), &states, calls);
    run_peers_again(2, &args, &mut agreed, &mut failed, &input, &states, &params);

    // Four states per call in SIMD lanes (`F64x4`); reported per state.
    let groups: Vec<State4> = states
        .chunks_exact(4)
        .map(|c| State4 {
            q: F64x4::from_states(&[c[0].q, c[1].q, c[2].q, c[3].q]),
            qd: F64x4::from_states(&[c[0].qd, c[1].qd, c[2].qd, c[3].qd]),
            qdd: F64x4::from_states(&[c[0].qdd, c[1].qdd, c[2].qdd, c[3].qdd]),
        })
        .collect();
    let x4_m = time4(|s| raw::mass_matrix_upper(&s.q, &p), &groups, calls / 4);
    let x4_m_cb = time4(
        |s| raw::mass_matrix_physical(&s.q, &g, &ip),
        &groups,
        calls / 4,
    );
    let x4_c = time4(
        |s| raw::coriolis_matrix(&s.q, &s.qd, &p),
        &groups,
        calls / 4,
    );
    let x4_mc = time4(
        |s| {
            (
                raw::mass_matrix_upper(&s.q, &p),
                raw::coriolis_matrix(&s.q, &s.qd, &p),
            )
        },
        &groups,
        calls / 4,
    );
    let x4_tau = time4(
        |s| raw::inverse_dynamics(&s.q, &s.qd, &s.qdd, &p, gv, g0),
        &groups,
        calls / 4,
    );
    let x4_tau_ne = time4(
        |s| raw::inverse_dynamics_physical(&s.q, &s.qd, &s.qdd, &g, &ip, g0),
        &groups,
        calls / 4,
    );
    let x4_dtau = time4(
        |s| raw::inverse_dynamics_derivatives(&s.q, &s.qd, &s.qdd, &p, gv, g0),
        &groups,
        calls / 16,
    );
    let x4_dtau_ne = time4(
        |s| raw::inverse_dynamics_derivatives_physical(&s.q, &s.qd, &s.qdd, &g, &ip, g0),
        &groups,
        calls / 16,
    );
    // q̈'s values serve as the torques.
    let x4_fwd_d_ne = time4(
        |s| raw::forward_dynamics_derivatives_physical(&s.q, &s.qd, &s.qdd, &g, &ip, g0),
        &groups,
        calls / 16,
    );
    let x4_k = time4(
        |s| raw::link_kinematics(&s.q, &s.qd, &s.qdd, &g),
        &groups,
        calls / 4,
    );
    let x4_fd = time4(
        |s| raw::forward_dynamics(&s.q, &s.qd, &s.qdd, &p, gv, g0),
        &groups,
        calls / 4,
    );
    let x4_minv = time4(|s| raw::mass_matrix_inverse(&s.q, &p), &groups, calls / 4);
    let x4_fd_phys = time4(
        |s| raw::forward_dynamics_physical(&s.q, &s.qd, &s.qdd, &g, &ip, g0),
        &groups,
        calls / 4,
    );

    let ref_m = time(
        |s| reference::mass_matrix(&s.q, &g, &ip),
        &states,
        calls / 10,
    );
    let ref_k = time(
        |s| reference::kinematics(&s.q, &s.qd, &s.qdd, &g),
        &states,
        calls / 10,
    );
    let ref_bias = time(
        |s| reference::bias(&s.q, &s.qd, &g, &ip),
        &states,
        calls / 10,
    );
    let ref_tau = time(
        |s| reference::rnea(&s.q, &s.qd, &s.qdd, &g, &ip, g0),
        &states,
        calls / 10,
    );
    let ref_p = f64::NAN;

    // The interpreter: one evaluator per call, as a user of the spec would have it.
    let interp = |group: Group, s: &State| -> f64 {
        let mut ev = Evaluator::new(&spec);
        set_joints(&mut ev, &s.q, &s.qd, &s.qdd);
        set_geometry(&mut ev, &g);
        set_inertials(&mut ev, &ip);
        set_base_params(&mut ev, &p);
        let idx: Vec<usize> = spec.group(group).map(|(i, _)| i).collect();
        idx.iter().map(|&i| ev.eval_def(i)[0]).sum()
    };
    let int_m = time(|s| interp(Group::MassMatrix, s), &states, 2000);
    let int_k = time(|s| interp(Group::Kinematics, s), &states, 2000);
    let int_p = time(|s| interp(Group::BaseParams, s), &states, 2000);

    run_peers_again(3, &args, &mut agreed, &mut failed, &input, &states, &params);

    let mut rows = vec![
        Row {
            interpreter: int_m.ns,
            reference: ref_m.ns,
            ..row("mass_matrix (crba)", gen_m, Some("crba"))
        },
        row(
            "mass_matrix_physical (composite body)",
            gen_m_cb,
            Some("crba"),
        ),
        row("  prepared", gen_m_pp, Some("crba")),
        row("coriolis_matrix", gen_c, Some("coriolis")),
        row("M + C (crba + coriolis)", gen_mc, Some("crba_coriolis")),
        Row {
            reference: ref_tau.ns,
            ..row("inverse_dynamics (rnea)", gen_tau, Some("rnea"))
        },
        Row {
            reference: ref_tau.ns,
            ..row("inverse_dynamics_physical (NE)", gen_tau_ne, Some("rnea"))
        },
        row("  prepared", gen_tau_pp, Some("rnea")),
        row("gravity_torques", gen_g, Some("gravity")),
        row("forward_dynamics (LDLᵀ; aba)", gen_fd, Some("aba")),
        row(
            "forward_dynamics_physical (CRBA+NE+LDLᵀ)",
            gen_fd_phys,
            Some("aba"),
        ),
        row("  prepared", gen_fd_pp, Some("aba")),
        row("  M + bias + nalgebra Cholesky", old_fd, Some("aba")),
        row(
            "mass_matrix_inverse (LDLᵀ; computeMinverse)",
            gen_minv,
            Some("minv"),
        ),
        row("  M + nalgebra Cholesky inverse", old_minv, Some("minv")),
        row(
            "∂τ/∂q, ∂τ/∂q̇ (rnea derivatives)",
            gen_dtau,
            Some("rnea_derivatives"),
        ),
        row(
            "∂q̈/∂q, ∂q̈/∂q̇, ∂q̈/∂τ (aba derivatives)",
            gen_fwd_d,
            Some("aba_derivatives"),
        ),
        row(
            "∂τ/∂q, ∂τ/∂q̇ physical (NE, rnea der.)",
            gen_dtau_ne,
            Some("rnea_derivatives"),
        ),
        row(
            "  vectorised (4 joint forces per register)",
            gen_dtau_vec,
            Some("rnea_derivatives"),
        ),
        row(
            "∂q̈ physical (one LDLᵀ, aba der.)",
            gen_fwd_d_ne,
            Some("aba_derivatives"),
        ),
        row(
            "  raw vectorised (no checks, no nalgebra)",
            gen_fwd_d_raw,
            Some("aba_derivatives"),
        ),
        row("prepare_physical (once per robot)", gen_prepare, None),
        Row {
            reference: ref_bias.ns,
            ..row("bias_forces", gen_bias, None)
        },
        Row {
            interpreter: int_k.ns,
            reference: ref_k.ns,
            ..row("link_kinematics", gen_k, None)
        },
        Row {
            interpreter: int_p.ns,
            reference: ref_p,
            ..row("base_parameters", gen_p, None)
        },
        row(
            "regressor (computeJointTorqueRegressor)",
            gen_y,
            Some("regressor"),
        ),
    ];
    rows.retain(|r| {
        !r.ours.ns.is_nan()
            || agreed
                .iter()
                .any(|(_, runs)| r.peer.is_some_and(|k| at_moment(runs, k, 0.0).is_some()))
    });
    let x4_rows = [
        row("mass_matrix, 4 lanes", x4_m, Some("crba")),
        row("coriolis_matrix, 4 lanes", x4_c, Some("coriolis")),
        row("M + C, 4 lanes", x4_mc, Some("crba_coriolis")),
        row("inverse_dynamics, 4 lanes", x4_tau, Some("rnea")),
        row(
            "inverse_dynamics_physical, 4 lanes",
            x4_tau_ne,
            Some("rnea"),
        ),
        row("link_kinematics, 4 lanes", x4_k, None),
        row("mass_matrix_physical, 4 lanes", x4_m_cb, Some("crba")),
        row(
            "inverse_dynamics_derivatives, 4 lanes",
            x4_dtau,
            Some("rnea_derivatives"),
        ),
        row(
            "∂τ physical (NE), 4 lanes",
            x4_dtau_ne,
            Some("rnea_derivatives"),
        ),
        row(
            "∂q̈ physical (raw), 4 lanes",
            x4_fwd_d_ne,
            Some("aba_derivatives"),
        ),
        row("forward_dynamics, 4 lanes", x4_fd, Some("aba")),
        row(
            "forward_dynamics_physical, 4 lanes",
            x4_fd_phys,
            Some("aba"),
        ),
        row("mass_matrix_inverse, 4 lanes", x4_minv, Some("minv")),
    ];

    let constants_rows = time_specialised(&states, calls);
    // The peers once more, now that all of ours are timed: every row of ours lies between
    // two runs of each peer.
    run_peers_again(4, &args, &mut agreed, &mut failed, &input, &states, &params);
    let na = |x: f64| {
        if x.is_nan() {
            "—".to_string()
        } else {
            format!("{x:.0}")
        }
    };
    let cell = |r: &Row, runs: &[Run]| peer_cell(r.peer, runs, r.ours);
    println!(
        "ns per call, median of {SAMPLES} samples over {STATES} varying states (this machine, this run);\npeers: ns (peer / ours)\n"
    );
    let mut header = format!(
        "{:<40} {:>9} {:>11} {:>9}",
        "function", "ours", "interpreter", "reference"
    );
    for (label, _) in &agreed {
        header.push_str(&format!(" {label:>17}"));
    }
    println!("{header}");
    for r in &rows {
        let mut line = format!(
            "{:<40} {:>9} {:>11} {:>9}",
            r.name,
            na_1(r.ours.ns),
            na(r.interpreter),
            na(r.reference)
        );
        for (_, c) in &agreed {
            line.push_str(&format!(" {:>17}", cell(r, c)));
        }
        println!("{line}");
    }
    println!(
        "\nfour states per call in SIMD lanes (F64x4), ns per state; peers: one state per call\n"
    );
    for r in &x4_rows {
        let mut line = format!(
            "{:<40} {:>9} {:>11} {:>9}",
            r.name,
            na_1(r.ours.ns),
            "—",
            "—"
        );
        for (_, c) in &agreed {
            line.push_str(&format!(" {:>17}", cell(r, c)));
        }
        println!("{line}");
    }
    print_specialised(&constants_rows, &agreed);
    if !agreed.is_empty() {
        let drifts: Vec<String> = agreed
            .iter()
            .map(|(label, runs)| format!("{label} ({} runs) {}", runs.len(), drift(runs)))
            .collect();
        println!(
            "\neach peer ran before, between and after the tables of ours; a ratio takes the peer's timing interpolated to the moment our row was timed; one run / the run before, over each peer's timings (min–max, upper median): {}",
            drifts.join("; ")
        );
    }
    for (label, why) in &args.not_run {
        println!("not run: {label}: {why}");
    }
    for (label, why) in &failed {
        println!("FAILED: {label}: {why}");
    }
    if !failed.is_empty() {
        std::process::exit(1);
    }
}

/// A peer's timing under `key` at the moment `at`: interpolated geometrically between the
/// two runs around that moment (the first run's before it, the last run's after it), so
/// that a steady drift of the machine's speed, exponential or linear, cancels to first
/// order in a ratio with ours timed at `at`. `None` unless every run timed `key` (a key
/// that a run lacks means the peer's output changed between runs).
fn at_moment(runs: &[Run], key: &str, at: f64) -> Option<f64> {
    let points: Vec<(f64, f64)> = runs
        .iter()
        .map(|r| r.timings.get(key).map(|&ns| (r.at, ns)))
        .collect::<Option<_>>()?;
    let (&first, &last) = (points.first()?, points.last()?);
    if at.is_nan() || at <= first.0 {
        return Some(first.1);
    }
    if at >= last.0 {
        return Some(last.1);
    }
    let i = points.windows(2).position(|w| at <= w[1].0)?;
    let ((ta, a), (tb, b)) = (points[i], points[i + 1]);
    let w = (at - ta) / (tb - ta);
    Some(a.powf(1.0 - w) * b.powf(w))
}

/// How far a peer's timings moved from each run to the next, as text: the ratios (a run
/// over the one before, key by key) from the smallest to the largest, and the upper median
/// in parentheses.
fn drift(runs: &[Run]) -> String {
    let mut ratios: Vec<f64> = runs
        .windows(2)
        .flat_map(|w| {
            w[0].timings
                .iter()
                .filter_map(|(key, &a)| w[1].timings.get(key).map(|&b| b / a))
        })
        .collect();
    ratios.sort_by(f64::total_cmp);
    match (ratios.first(), ratios.last()) {
        (Some(lo), Some(hi)) => format!("{lo:.2}–{hi:.2} ({:.2})", ratios[ratios.len() / 2]),
        _ => "one run".to_string(),
    }
}

/// Ours' cell: one decimal, or — where there is no function of ours yet.
fn na_1(x: f64) -> String {
    if x.is_nan() {
        "—".to_string()
    } else {
        format!("{x:.1}")
    }
}

/// A peer's cell: its ns per call under `key` at the moment `ours` was timed and how many
/// times `ours` that is ("—" when the peer has no such timing, the ns alone when ours is
/// not timed).
fn peer_cell(key: Option<&str>, runs: &[Run], ours: Timing) -> String {
    match key.and_then(|k| at_moment(runs, k, ours.at)) {
        None => "—".to_string(),
        Some(ns) if ours.ns.is_nan() => format!("{ns:.0}"),
        Some(ns) => format!("{ns:.0} ({:.1}×)", ns / ours.ns),
    }
}

/// One row of the constants table: name, ns with run-time parameters, ns with constants,
/// the peers' `time KEY` of the counterpart.
type ConstantsRow = (&'static str, Timing, Timing, Option<&'static str>);

/// The timings of the constants table ([`print_specialised`] prints them).
fn time_specialised(states: &[State], calls: usize) -> [ConstantsRow; 11] {
    let params = DynamicParams::example();
    let (p, gv, g0) = (&params.base, &params.gravity, params.g0);
    let (geo, ip) = (Geometry::example(), InertialParams::example());
    [
        (
            "mass_matrix",
            time(|s| raw::mass_matrix_upper(&s.q, p), states, calls),
            time(
                |s| example_robot::mass_matrix::mass_matrix_upper(&s.q),
                states,
                calls,
            ),
            Some("crba"),
        ),
        (
            "coriolis_matrix",
            time(|s| raw::coriolis_matrix(&s.q, &s.qd, p), states, calls),
            time(
                |s| example_robot::coriolis::coriolis_matrix(&s.q, &s.qd),
                states,
                calls,
            ),
            Some("coriolis"),
        ),
        (
            "inverse_dynamics",
            time(
                |s| raw::inverse_dynamics(&s.q, &s.qd, &s.qdd, p, gv, g0),
                states,
                calls,
            ),
            time(
                |s| example_robot::inverse_dynamics::inverse_dynamics(&s.q, &s.qd, &s.qdd),
                states,
                calls,
            ),
            Some("rnea"),
        ),
        (
            "inverse_dynamics_physical",
            time(
                |s| raw::inverse_dynamics_physical(&s.q, &s.qd, &s.qdd, &geo, &ip, g0),
                states,
                calls,
            ),
            time(
                |s| {
                    example_robot::inverse_dynamics_physical::inverse_dynamics_physical(
                        &s.q, &s.qd, &s.qdd,
                    )
                },
                states,
                calls,
            ),
            Some("rnea"),
        ),
        (
            "forward_dynamics_physical",
            time(
                |s| raw::forward_dynamics_physical(&s.q, &s.qd, &s.tau, &geo, &ip, g0),
                states,
                calls,
            ),
            time(
                |s| {
                    example_robot::forward_dynamics_physical::forward_dynamics_physical(
                        &s.q, &s.qd, &s.tau,
                    )
                },
                states,
                calls,
            ),
            Some("aba"),
        ),
        (
            "mass_matrix_physical",
            time(
                |s| raw::mass_matrix_physical(&s.q, &geo, &ip),
                states,
                calls,
            ),
            time(
                |s| example_robot::mass_matrix_physical::mass_matrix_physical(&s.q),
                states,
                calls,
            ),
            Some("crba"),
        ),
        (
            "mass_matrix_inverse",
            time(|s| raw::mass_matrix_inverse(&s.q, p), states, calls),
            time(
                |s| example_robot::mass_matrix_inverse::mass_matrix_inverse(&s.q),
                states,
                calls,
            ),
            Some("minv"),
        ),
        (
            "inverse_dynamics_derivatives_physical",
            time(
                |s| raw::inverse_dynamics_derivatives_physical(&s.q, &s.qd, &s.qdd, &geo, &ip, g0),
                states,
                calls / 4,
            ),
            time(
                |s| {
                    example_robot::inverse_dynamics_derivatives_physical::inverse_dynamics_derivatives_physical(
                        &s.q, &s.qd, &s.qdd,
                    )
                },
                states,
                calls / 4,
            ),
            Some("rnea_derivatives"),
        ),
        (
            "inverse_dynamics_derivatives_physical_vectorised",
            time(
                |s| {
                    raw::inverse_dynamics_derivatives_physical_vectorised(
                        &s.q, &s.qd, &s.qdd, &geo, &ip, g0,
                    )
                },
                states,
                calls / 4,
            ),
            time(
                |s| {
                    example_robot::inverse_dynamics_derivatives_physical_vectorised::inverse_dynamics_derivatives_physical_vectorised(
                        &s.q, &s.qd, &s.qdd,
                    )
                },
                states,
                calls / 4,
            ),
            Some("rnea_derivatives"),
        ),
        (
            "forward_dynamics_derivatives_physical",
            time(
                |s| raw::forward_dynamics_derivatives_physical(&s.q, &s.qd, &s.tau, &geo, &ip, g0),
                states,
                calls / 4,
            ),
            time(
                |s| {
                    example_robot::forward_dynamics_derivatives_physical::forward_dynamics_derivatives_physical(
                        &s.q, &s.qd, &s.tau,
                    )
                },
                states,
                calls / 4,
            ),
            Some("aba_derivatives"),
        ),
        (
            "forward_dynamics_derivatives_physical_vectorised",
            time(
                |s| {
                    raw::forward_dynamics_derivatives_physical_vectorised(
                        &s.q, &s.qd, &s.tau, &geo, &ip, g0,
                    )
                },
                states,
                calls / 4,
            ),
            time(
                |s| {
                    example_robot::forward_dynamics_derivatives_physical_vectorised::forward_dynamics_derivatives_physical_vectorised(
                        &s.q, &s.qd, &s.tau,
                    )
                },
                states,
                calls / 4,
            ),
            Some("aba_derivatives"),
        ),
    ]
}

/// The functions specialised to the example robot's parameters (`example_robot`, the
/// parameters folded in as constants) against the run-time functions with the same
/// parameters, in this run, and against the peers that fold their parameters in too (the
/// CasADi builds `…-baked`): like with like, peer / ours with constants.
fn print_specialised(rows: &[ConstantsRow], agreed: &[(String, Vec<Run>)]) {
    // The peers with their parameters folded in, as ours with constants.
    let baked: Vec<&(String, Vec<Run>)> = agreed
        .iter()
        .filter(|(label, _)| label.ends_with("-baked"))
        .collect();
    println!("\nparameters as constants (example_robot, DynamicParams::example()), ns per call;");
    println!(
        "peers with their parameters folded in (the bench's robot): ns (peer / ours with constants)\n"
    );
    let mut header = format!(
        "{:<48} {:>10} {:>12} {:>16}",
        "function", "run time", "constants", "run time/const."
    );
    for (label, _) in &baked {
        header.push_str(&format!(" {label:>18}"));
    }
    println!("{header}");
    for &(name, run_time, constants, key) in rows {
        let mut line = format!(
            "{name:<48} {:>10.1} {:>12.1} {:>15.2}×",
            run_time.ns,
            constants.ns,
            run_time.ns / constants.ns
        );
        for (_, runs) in &baked {
            let cell = peer_cell(key, runs, constants);
            line.push_str(&format!(" {cell:>18}"));
        }
        println!("{line}");
    }
}

#[cfg(test)]
mod tests {
    use super::{Run, at_moment, drift};

    fn run(at: f64, timings: &[(&str, f64)]) -> Run {
        Run {
            at,
            timings: timings.iter().map(|&(k, ns)| (k.to_string(), ns)).collect(),
        }
    }

    #[test]
    fn a_steady_drift_cancels_in_the_interpolated_timing() {
        // A peer slowing by 5 % a second, run at 0, 10 and 30 s: between two runs its
        // timing at any moment is read exactly (geometric interpolation), whichever runs
        // are around that moment; before the first and after the last, the nearest run.
        let speed = |t: f64| 100.0 * 1.05f64.powf(t);
        let runs = [
            run(0.0, &[("aba", speed(0.0)), ("rnea", 7.0)]),
            run(10.0, &[("aba", speed(10.0)), ("rnea", 7.0)]),
            run(30.0, &[("aba", speed(30.0)), ("rnea", 7.0)]),
        ];
        for t in [0.0, 2.5, 5.0, 10.0, 12.0, 29.0, 30.0] {
            let read = at_moment(&runs, "aba", t).unwrap_or(f64::NAN);
            assert!((read / speed(t) - 1.0).abs() < 1e-12, "at {t}: {read}");
        }
        assert_eq!(at_moment(&runs, "aba", -1.0), Some(speed(0.0)));
        assert_eq!(at_moment(&runs, "aba", f64::NEG_INFINITY), Some(speed(0.0)));
        assert_eq!(at_moment(&runs, "aba", 40.0), Some(speed(30.0)));
        assert_eq!(at_moment(&runs, "rnea", 17.0), Some(7.0));
        // A drift that turns back: only the two runs around a moment give its timing
        // (from the first two, 20 s would read 400).
        let back = [
            run(0.0, &[("aba", 100.0)]),
            run(10.0, &[("aba", 200.0)]),
            run(30.0, &[("aba", 100.0)]),
        ];
        let read = |t: f64| at_moment(&back, "aba", t).unwrap_or(f64::NAN);
        assert!(
            (read(20.0) - 20000f64.sqrt()).abs() < 1e-9,
            "{}",
            read(20.0)
        );
        assert!((read(5.0) - 20000f64.sqrt()).abs() < 1e-9, "{}", read(5.0));
        assert_eq!(read(10.0), 200.0);
        assert_eq!(read(f64::NAN), 100.0);
        // A key that one run lacks, or no key at all, gives no timing.
        let gap = [run(0.0, &[("aba", 1.0)]), run(1.0, &[("crba", 2.0)])];
        assert_eq!(at_moment(&gap, "aba", 0.5), None);
        assert_eq!(at_moment(&runs, "crba", 5.0), None);
        assert_eq!(at_moment(&[], "aba", 5.0), None);
    }

    #[test]
    fn the_drift_is_each_run_over_the_one_before() {
        let runs = [
            run(0.0, &[("aba", 100.0), ("rnea", 50.0)]),
            run(1.0, &[("aba", 90.0), ("rnea", 60.0), ("crba", 7.0)]),
            run(2.0, &[("aba", 99.0), ("crba", 7.35)]),
        ];
        // 0.9 and 1.2 from the first two runs, 1.1 and 1.05 from the last two (rnea and
        // crba in only one of each pair): the upper of the two middle ones is 1.1.
        assert_eq!(drift(&runs), "0.90–1.20 (1.10)");
        let two = [
            run(0.0, &[("aba", 100.0), ("rnea", 50.0)]),
            run(1.0, &[("aba", 90.0), ("rnea", 60.0)]),
        ];
        assert_eq!(drift(&two), "0.90–1.20 (1.20)");
        assert_eq!(drift(&runs[..1]), "one run");
    }
}
