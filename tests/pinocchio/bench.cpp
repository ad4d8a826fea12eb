// Pinocchio side of the dynamics benchmark for the 6-DOF parallelogram arm.
//
// Builds the arm of MODEL.md as a pinocchio::Model (the same model as
// tests/src/reference.rs), prints M(q), c(q, q̇) and τ(q, q̇, q̈) for the states read from
// stdin in the project's coordinates q1…q6, then times Pinocchio's crba,
// computeCoriolisMatrix and rnea. Header-only build (see build.sh); C++17.
//
// Input (stdin, whitespace-separated):
//   a1 a2 a3 d4 d7 xS2 yS2 xS3 yS3 zS4 zS6 xcT ycT zcT           (14 numbers)
//   7 bodies (links 1..6, tool T): mass xx yy zz xy xz yz          (inertia about the COM,
//                                                                   body frame, tensor entries)
//   g0                                                            (gravity along base −z)
//   N, then N states: q(6) qd(6) qdd(6)                           (q3 = absolute forearm angle)
//
// Output (stdout), per state k:
//   state k
//   M <36 numbers, row-major>      M in q coordinates (M = Tᵀ M_θ T, symmetric)
//   c <6 numbers>                  velocity-product forces, gravity OFF
//   tau <6 numbers>                inverse dynamics WITH gravity g0
// then
//   time crba_ns <median ns/call>
//   time coriolis_ns <…>
//   time crba_coriolis_ns <…>
//   time rnea_ns <…>
//
// Coordinates. Pinocchio's joint vector is θ' = T q: θ'3 = q3 − q2, all other rows equal.
// The constant joint offsets (θ2 = θ'2 − 90°, θ5 = θ'5 + 180°) and the fixed Rx twists of the
// frame table are folded into the joint placements, so the placement of joint i is
// SE3(Rx(α_i)·Rz(offset_i), origin_i) and Pinocchio's liMi = placement · Rz(θ'_i) equals the
// table's Rx(α_i)·Rz(θ_i). With θ̇' = T q̇, virtual work gives τ_q = Tᵀ τ_θ', M_q = Tᵀ M_θ' T.

#include <pinocchio/multibody.hpp>
#include <pinocchio/algorithm/crba.hpp>
#include <pinocchio/algorithm/rnea.hpp>

#include <Eigen/Core>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <string>
#include <vector>

namespace pin = pinocchio;
using Eigen::Matrix3d;
using Eigen::MatrixXd;
using Eigen::Vector3d;
using Eigen::VectorXd;

namespace {

[[noreturn]] void die(const std::string& msg) {
  std::fprintf(stderr, "pinocchio-bench: error: %s\n", msg.c_str());
  std::exit(2);
}

double read_num(const char* what) {
  double x;
  if (!(std::cin >> x)) die(std::string("could not read ") + what + " from stdin");
  return x;
}

// Exact rotation matrices for the constant parts (entries 0, ±1).
Matrix3d rx_quarter(int sign) {  // Rx(sign · 90°)
  Matrix3d r;
  r << 1, 0, 0,
       0, 0, -sign,
       0, sign, 0;
  return r;
}
Matrix3d rz_quarter(int sign) {  // Rz(sign · 90°)
  Matrix3d r;
  r << 0, -sign, 0,
       sign, 0, 0,
       0, 0, 1;
  return r;
}
Matrix3d rz_half() {  // Rz(180°)
  Matrix3d r;
  r << -1, 0, 0,
       0, -1, 0,
       0, 0, 1;
  return r;
}

struct Body {
  double m;
  Matrix3d I;  // about the COM, body frame
};

// Optimisation barrier: forces all pending stores (into data) to be materialised.
inline void clobber_memory() { asm volatile("" : : : "memory"); }
volatile double g_sink = 0.0;

// Median over `samples` samples of ns per call of f(i), i cycling through n_inputs.
template <class F>
double time_median_ns(F&& f, std::size_t n_inputs, int samples = 21) {
  using clk = std::chrono::steady_clock;
  std::size_t idx = 0;
  auto run = [&](long calls) {
    for (long k = 0; k < calls; ++k) {
      f(idx);
      clobber_memory();
      if (++idx == n_inputs) idx = 0;
    }
  };
  // Warm up and calibrate: ~20 ms per sample.
  long calls = 1000;
  for (;;) {
    auto t0 = clk::now();
    run(calls);
    double dt = std::chrono::duration<double>(clk::now() - t0).count();
    if (dt > 0.02 || calls > (1L << 30)) break;
    calls = (dt < 1e-4) ? calls * 10 : static_cast<long>(calls * 0.025 / dt) + 1;
  }
  std::vector<double> ns;
  ns.reserve(samples);
  for (int s = 0; s < samples; ++s) {
    auto t0 = clk::now();
    run(calls);
    double dt = std::chrono::duration<double, std::nano>(clk::now() - t0).count();
    ns.push_back(dt / static_cast<double>(calls));
  }
  std::nth_element(ns.begin(), ns.begin() + samples / 2, ns.end());
  return ns[samples / 2];
}

void print_row(const char* tag, const double* v, int n) {
  std::printf("%s", tag);
  for (int i = 0; i < n; ++i) std::printf(" %.17g", v[i]);
  std::printf("\n");
}

}  // namespace

int main() {
  std::ios::sync_with_stdio(false);

  // ---- geometry -------------------------------------------------------------------------
  const double a1 = read_num("a1"), a2 = read_num("a2"), a3 = read_num("a3"),
               d4 = read_num("d4"), d7 = read_num("d7");
  const double xS2 = read_num("xS2"), yS2 = read_num("yS2"), xS3 = read_num("xS3"),
               yS3 = read_num("yS3"), zS4 = read_num("zS4"), zS6 = read_num("zS6");
  const double xcT = read_num("xcT"), ycT = read_num("ycT"), zcT = read_num("zcT");

  // ---- bodies ---------------------------------------------------------------------------
  Body bodies[7];
  for (int b = 0; b < 7; ++b) {
    const double m = read_num("mass");
    const double xx = read_num("Ixx"), yy = read_num("Iyy"), zz = read_num("Izz");
    const double xy = read_num("Ixy"), xz = read_num("Ixz"), yz = read_num("Iyz");
    // Off-diagonals are the tensor entries themselves (I_xy = −∫xy dm).
    bodies[b].m = m;
    bodies[b].I << xx, xy, xz,
                   xy, yy, yz,
                   xz, yz, zz;
  }
  const double g0 = read_num("g0");

  // ---- states ---------------------------------------------------------------------------
  long n_states_l;
  if (!(std::cin >> n_states_l) || n_states_l < 1) die("expected a state count N >= 1");
  const std::size_t n_states = static_cast<std::size_t>(n_states_l);

  // T: θ' = T q (θ'3 = q3 − q2).
  Eigen::Matrix<double, 6, 6> T = Eigen::Matrix<double, 6, 6>::Identity();
  T(2, 1) = -1.0;

  std::vector<VectorXd> th(n_states), thd(n_states), thdd(n_states);
  for (std::size_t k = 0; k < n_states; ++k) {
    Eigen::Matrix<double, 6, 1> q, qd, qdd;
    for (int i = 0; i < 6; ++i) q[i] = read_num("q");
    for (int i = 0; i < 6; ++i) qd[i] = read_num("qd");
    for (int i = 0; i < 6; ++i) qdd[i] = read_num("qdd");
    th[k] = T * q;  // offsets live in the joint placements
    thd[k] = T * qd;
    thdd[k] = T * qdd;
  }

  // ---- model ----------------------------------------------------------------------------
  pin::Model model;
  model.name = "parallelogram-arm";
  const Matrix3d I3 = Matrix3d::Identity();
  // Frame table: rotation parent → frame = Rx(α)·Rz(offset)·Rz(θ'), origin in parent.
  const pin::SE3 placements[6] = {
      pin::SE3(I3, Vector3d::Zero()),                                  // 1: Rz(q1)
      pin::SE3(rx_quarter(-1) * rz_quarter(-1), Vector3d(a1, 0, 0)),   // 2: Rx(−90°)Rz(q2−90°)
      pin::SE3(I3, Vector3d(a2, 0, 0)),                                // 3: Rz(q3−q2)
      pin::SE3(rx_quarter(-1), Vector3d(a3, d4, 0)),                   // 4: Rx(−90°)Rz(q4)
      pin::SE3(rx_quarter(+1) * rz_half(), Vector3d::Zero()),          // 5: Rx(+90°)Rz(q5+180°)
      pin::SE3(rx_quarter(+1), Vector3d::Zero()),                      // 6: Rx(+90°)Rz(q6)
  };
  // COMs in the link frames (S1 on axis 1, S5 at the wrist centre).
  const Vector3d coms[6] = {
      Vector3d::Zero(),          Vector3d(xS2, yS2, 0), Vector3d(xS3, yS3, 0),
      Vector3d(0, 0, zS4),       Vector3d::Zero(),      Vector3d(0, 0, zS6),
  };
  pin::JointIndex parent = 0;
  for (int i = 0; i < 6; ++i) {
    parent = model.addJoint(parent, pin::JointModelRZ(), placements[i],
                            "joint" + std::to_string(i + 1));
    model.appendBodyToJoint(parent, pin::Inertia(bodies[i].m, coms[i], bodies[i].I),
                            pin::SE3::Identity());
  }
  // Tool: rigid on link 6, frame T = SE3(identity, (0,0,d7)), COM (xcT, ycT, zcT) in frame T.
  model.appendBodyToJoint(parent,
                          pin::Inertia(bodies[6].m, Vector3d(xcT, ycT, zcT), bodies[6].I),
                          pin::SE3(I3, Vector3d(0, 0, d7)));
  if (model.nq != 6 || model.nv != 6) die("unexpected model dimension");

  const pin::Motion gravity_on(Vector3d(0, 0, -g0), Vector3d::Zero());
  const pin::Motion gravity_off = pin::Motion::Zero();
  pin::Data data(model);

  // ---- values ---------------------------------------------------------------------------
  const VectorXd zero = VectorXd::Zero(6);
  for (std::size_t k = 0; k < n_states; ++k) {
    pin::crba(model, data, th[k]);
    MatrixXd Mth = data.M;
    Mth.triangularView<Eigen::StrictlyLower>() = Mth.transpose().triangularView<Eigen::StrictlyLower>();
    Eigen::Matrix<double, 6, 6, Eigen::RowMajor> Mq = T.transpose() * Mth * T;
    Mq = (0.5 * (Mq + Mq.transpose())).eval();  // exact symmetry after the mapping

    model.gravity = gravity_off;
    Eigen::Matrix<double, 6, 1> c = T.transpose() * pin::rnea(model, data, th[k], thd[k], zero);
    model.gravity = gravity_on;
    Eigen::Matrix<double, 6, 1> tau =
        T.transpose() * pin::rnea(model, data, th[k], thd[k], thdd[k]);

    std::printf("state %zu\n", k);
    print_row("M", Mq.data(), 36);
    print_row("c", c.data(), 6);
    print_row("tau", tau.data(), 6);
  }
  std::fflush(stdout);

  // ---- timing ---------------------------------------------------------------------------
  // Only the Pinocchio algorithm calls in θ' coordinates are timed. The q ↔ θ' mapping
  // (θ' = T q, M = Tᵀ M_θ T, τ = Tᵀ τ_θ) is O(36) flops with a constant sparse T and is not
  // part of the algorithm, so it is left out. Inputs cycle through the N states; each call's
  // result feeds a volatile sink and a memory clobber keeps all stores alive.
  model.gravity = gravity_on;
  const double t_crba = time_median_ns(
      [&](std::size_t i) { g_sink = g_sink + pin::crba(model, data, th[i])(0, 5); }, n_states);
  const double t_cor = time_median_ns(
      [&](std::size_t i) {
        g_sink = g_sink + pin::computeCoriolisMatrix(model, data, th[i], thd[i])(1, 4);
      },
      n_states);
  const double t_both = time_median_ns(
      [&](std::size_t i) {
        const double a = pin::crba(model, data, th[i])(0, 5);
        g_sink = g_sink + a + pin::computeCoriolisMatrix(model, data, th[i], thd[i])(1, 4);
      },
      n_states);
  const double t_rnea = time_median_ns(
      [&](std::size_t i) { g_sink = g_sink + pin::rnea(model, data, th[i], thd[i], thdd[i])(2); },
      n_states);

  std::printf("time crba_ns %.6g\n", t_crba);
  std::printf("time coriolis_ns %.6g\n", t_cor);
  std::printf("time crba_coriolis_ns %.6g\n", t_both);
  std::printf("time rnea_ns %.6g\n", t_rnea);
  return 0;
}
