// Pinocchio C++ timings matching crates/ambidex/benches/dynamics.rs, for tools/speed/run.sh.
//
//   pinocchio_bench TWO_GRIPPER_URDF DUAL_ARM_HAND_URDF
//
// Prints one line per bench: `bench NAME MEDIAN_NS MIN_NS MAX_NS` (ns per call, over the
// batches), plus `check ...` lines from the correctness checks run before timing.
//
// Each bench: a warm-up of ~0.2 s, then the number of calls per batch is chosen so a batch lasts
// ~20 ms, then BATCHES batches; the figure is the median over the batches of (batch time / calls).
// q, v, a are the same seeded values as the ambidex bench (its `seeded(n, 1|2|3)`).

#include <pinocchio/algorithm/aba.hpp>
#include <pinocchio/algorithm/crba.hpp>
#include <pinocchio/algorithm/frames.hpp>
#include <pinocchio/algorithm/jacobian.hpp>
#include <pinocchio/algorithm/kinematics.hpp>
#include <pinocchio/algorithm/rnea.hpp>
#include <pinocchio/multibody.hpp>
#include <pinocchio/parsers/urdf.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <exception>
#include <string>
#include <vector>

namespace pin = pinocchio;

namespace {

constexpr int BATCHES = 31;
constexpr double BATCH_SECONDS = 0.02;
constexpr double WARMUP_SECONDS = 0.2;

// The ambidex bench's `seeded(n, seed)`: values in [-1, 1).
Eigen::VectorXd seeded(Eigen::Index n, std::uint64_t seed) {
  std::uint64_t s = seed * 6364136223846793005ULL + 1ULL;
  Eigen::VectorXd out(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    s = s * 6364136223846793005ULL + 1442695040888963407ULL;
    out[i] = (static_cast<double>(s >> 11) / static_cast<double>(1ULL << 53)) * 2.0 - 1.0;
  }
  return out;
}

template <typename T>
inline void keep(T &value) {
  asm volatile("" : "+m"(value) : : "memory");
}

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

template <typename F>
double bench(const std::string &name, F &&f) {
  using clock = std::chrono::steady_clock;
  // Warm-up, and the calls per batch from its rate.
  std::uint64_t calls = 0;
  auto t0 = clock::now();
  while (seconds_since(t0) < WARMUP_SECONDS) {
    for (int i = 0; i < 100; ++i) f();
    calls += 100;
  }
  double per_call = seconds_since(t0) / static_cast<double>(calls);
  std::uint64_t iters = std::max<std::uint64_t>(1, static_cast<std::uint64_t>(BATCH_SECONDS / per_call));
  std::vector<double> ns;
  ns.reserve(BATCHES);
  for (int b = 0; b < BATCHES; ++b) {
    auto start = clock::now();
    for (std::uint64_t i = 0; i < iters; ++i) f();
    ns.push_back(seconds_since(start) * 1e9 / static_cast<double>(iters));
  }
  std::sort(ns.begin(), ns.end());
  std::printf("bench %s %.2f %.2f %.2f\n", name.c_str(), ns[ns.size() / 2], ns.front(), ns.back());
  std::fflush(stdout);
  return ns[ns.size() / 2];
}

pin::FrameIndex frame(const pin::Model &model, const std::string &name) {
  if (!model.existFrame(name)) throw std::runtime_error("no frame " + name);
  return model.getFrameId(name);
}

struct Bodies {
  pin::Model model;
  Eigen::VectorXd q, v, a, tau;
};

Bodies load(const std::string &path) {
  Bodies b;
  pin::urdf::buildModel(path, b.model);  // fixed base, as ambidex
  if (b.model.nq != b.model.nv) throw std::runtime_error(path + ": nq != nv (continuous joints?)");
  b.q = seeded(b.model.nq, 1);
  b.v = seeded(b.model.nv, 2);
  b.a = seeded(b.model.nv, 3);
  b.tau = seeded(b.model.nv, 4);
  std::printf("model %s nq %d njoints %d nframes %d gravity %g %g %g\n", path.c_str(), b.model.nq,
              b.model.njoints, b.model.nframes, b.model.gravity.linear()[0],
              b.model.gravity.linear()[1], b.model.gravity.linear()[2]);
  return b;
}

void dynamics(const Bodies &b, const std::string &suffix) {
  const pin::Model &model = b.model;
  pin::Data data(model);
  Eigen::VectorXd q = b.q, v = b.v, a = b.a;

  // CRBA: Pinocchio fills the upper triangle of data.M only (ambidex fills both).
  // The two conventions give the same matrix; both are timed, the faster is the figure.
  pin::crba(model, data, q, pin::Convention::WORLD);
  Eigen::MatrixXd m_world = data.M.triangularView<Eigen::Upper>();
  pin::crba(model, data, q, pin::Convention::LOCAL);
  Eigen::MatrixXd m_local = data.M.triangularView<Eigen::Upper>();
  std::printf("check crba%s world_vs_local_max_abs %.3e\n", suffix.c_str(),
              (m_world - m_local).cwiseAbs().maxCoeff());

  const double world = bench("dynamics/crba" + suffix + "@world", [&] {
    keep(q);
    pin::crba(model, data, q, pin::Convention::WORLD);
    keep(data.M);
  });
  const double local = bench("dynamics/crba" + suffix + "@local", [&] {
    keep(q);
    pin::crba(model, data, q, pin::Convention::LOCAL);
    keep(data.M);
  });
  // The faster convention plus copying the upper triangle to the lower, for the full matrix
  // ambidex gives.
  const pin::Convention fastest = world <= local ? pin::Convention::WORLD : pin::Convention::LOCAL;
  bench("dynamics/crba" + suffix + (world <= local ? "@world" : "@local") + "+symmetrize", [&] {
    keep(q);
    pin::crba(model, data, q, fastest);
    data.M.triangularView<Eigen::StrictlyLower>() = data.M.transpose();
    keep(data.M);
  });
  bench("dynamics/rnea" + suffix, [&] {
    keep(q);
    pin::rnea(model, data, q, v, a);
    keep(data.tau);
  });
  // Forward dynamics: ambidex's CRBA + bias + sparse LTDL solve against Pinocchio's ABA, in
  // both conventions (checked equal; the faster is the figure).
  Eigen::VectorXd tau = b.tau;
  pin::aba(model, data, q, v, tau, pin::Convention::WORLD);
  Eigen::VectorXd ddq_world = data.ddq;
  pin::aba(model, data, q, v, tau, pin::Convention::LOCAL);
  std::printf("check aba%s world_vs_local_max_abs %.3e\n", suffix.c_str(),
              (ddq_world - data.ddq).cwiseAbs().maxCoeff());
  for (const auto convention : {pin::Convention::WORLD, pin::Convention::LOCAL}) {
    const char *name = convention == pin::Convention::WORLD ? "@world" : "@local";
    bench("dynamics/forward_dynamics" + suffix + name, [&] {
      keep(q);
      pin::aba(model, data, q, v, tau, convention);
      keep(data.ddq);
    });
  }
}

void fk_4_tip_jacobians(const Bodies &b) {
  const pin::Model &model = b.model;
  pin::Data data(model);
  Eigen::VectorXd q = b.q;
  std::vector<pin::FrameIndex> tips;
  for (const char *name : {"L_tipA", "L_tipB", "R_tipA", "R_tipB"}) tips.push_back(frame(model, name));
  std::vector<pin::Data::Matrix6x> jac(4, pin::Data::Matrix6x::Zero(6, model.nv));
  std::vector<pin::Data::Matrix6x> ref(4, pin::Data::Matrix6x::Zero(6, model.nv));

  // Both variants compute every joint's and every frame's world placement and the 4 tips'
  // Jacobians at the tip origin with world-aligned axes (LOCAL_WORLD_ALIGNED), as ambidex's
  // forward_kinematics + frame_jacobian do.
  //  A: computeJointJacobians (FK + every joint's world Jacobian column in data.J),
  //     updateFramePlacements, then getFrameJacobian per tip (a change of point of data.J's
  //     support columns).
  //  B: forwardKinematics, updateFramePlacements, then computeFrameJacobian(q, ...) per tip
  //     (recomputes the tip's support chain and its columns).
  auto variant_a = [&] {
    pin::computeJointJacobians(model, data, q);
    pin::updateFramePlacements(model, data);
    for (int k = 0; k < 4; ++k) pin::getFrameJacobian(model, data, tips[k], pin::LOCAL_WORLD_ALIGNED, jac[k]);
  };
  auto variant_b = [&] {
    pin::forwardKinematics(model, data, q);
    pin::updateFramePlacements(model, data);
    for (int k = 0; k < 4; ++k) pin::computeFrameJacobian(model, data, q, tips[k], pin::LOCAL_WORLD_ALIGNED, jac[k]);
  };
  variant_a();
  for (int k = 0; k < 4; ++k) ref[k] = jac[k];
  for (int k = 0; k < 4; ++k) jac[k].setZero();
  variant_b();
  double diff = 0.0;
  for (int k = 0; k < 4; ++k) diff = std::max(diff, (jac[k] - ref[k]).cwiseAbs().maxCoeff());
  std::printf("check fk_4_tip_jacobians A_vs_B_max_abs %.3e\n", diff);
  // The tips' world positions, for comparing with ambidex by hand if wanted.
  for (int k = 0; k < 4; ++k) {
    const auto &p = data.oMf[tips[k]].translation();
    std::printf("check tip %s %.9f %.9f %.9f\n", model.frames[tips[k]].name.c_str(), p[0], p[1], p[2]);
  }

  bench("kinematics/fk_4_tip_jacobians@A", [&] {
    keep(q);
    variant_a();
    keep(jac);
  });
  bench("kinematics/fk_4_tip_jacobians@B", [&] {
    keep(q);
    variant_b();
    keep(jac);
  });
  // For reference only (less work than ambidex's: no placements of the other frames):
  // A without updateFramePlacements (getFrameJacobian places its tip itself).
  bench("kinematics/fk_4_tip_jacobians~A_without_updateFramePlacements", [&] {
    keep(q);
    pin::computeJointJacobians(model, data, q);
    for (int k = 0; k < 4; ++k) pin::getFrameJacobian(model, data, tips[k], pin::LOCAL_WORLD_ALIGNED, jac[k]);
    keep(jac);
  });
}

}  // namespace

int main(int argc, char **argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: %s TWO_GRIPPER_URDF DUAL_ARM_HAND_URDF\n", argv[0]);
    return 2;
  }
  try {
#ifdef PINOCCHIO_ENABLE_TEMPLATE_INSTANTIATION
    std::printf("build algorithms from libpinocchio_default.so (explicit instantiations)\n");
#else
    std::printf("build algorithms inlined from the headers\n");
#endif
    Bodies two = load(argv[1]);
    dynamics(two, "");
    fk_4_tip_jacobians(two);
    Bodies dual = load(argv[2]);
    dynamics(dual, "_dual_arm_hand");
  } catch (const std::exception &e) {
    std::fprintf(stderr, "pinocchio_bench: %s\n", e.what());
    return 1;
  }
  return 0;
}
