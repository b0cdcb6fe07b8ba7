// Pinocchio side of the robodyn/Pinocchio comparison (benches/pinocchio/README.md).
//
// Loads one Pinocchio model (a text archive that harness.py wrote with the wheel's Python bindings
// from the URDF: buildModelFromUrdf, then buildReducedModel for a chain's locked joints; a tree
// is the whole URDF; a floating base has a JointModelFreeFlyer root joint), reads the states file
// written by harness.py, times the algorithms below over the states, and writes one JSON file
// with the timings and the values at every state.
//
// Every robot: crba, rnea, computeGeneralizedGravity, computeFrameJacobian of one body frame
// (LOCAL_WORLD_ALIGNED), that frame's classical drift (forwardKinematics at a = 0 +
// getFrameClassicalAcceleration, LOCAL_WORLD_ALIGNED), computeJointTorqueRegressor, aba, the
// RNEA, gravity and ABA derivatives and computeMinverse. A floating base also:
// computeCentroidalMap and computeCoriolisMatrix. The frame is a chain's tip link (robodyn's `tool` frame), a tree's
// fingertip link or a foot / sole link.
//
// Timing: one sample is one sweep over all states (one call per state) between two
// steady_clock readings; ns/call = sweep time / number of states. The minimum and the median over
// the samples are reported. Inputs and outputs go through `escape` (an empty asm statement that
// makes the compiler assume the memory is read and written), so no call can be elided or hoisted.
//
// Usage:
//   driver --model FILE --base LINK --frame LINK --states FILE --out FILE [--samples N] [--warmup N]
//
// Pinocchio is used header-only: the algorithms are instantiated in this translation unit
// (PINOCCHIO_ENABLE_TEMPLATE_INSTANTIATION is not defined), so they are compiled with this file's
// flags (-O3 -march=native). The only library linked is the wheel's libboost_serialization (no
// Eigen inside). Linking the wheel's URDF parser instead is not safe: the wheel is an SSE2 build,
// and with -march=native Eigen's aligned allocator changes (EIGEN_DEFAULT_ALIGN_BYTES 16 -> 64
// with AVX-512), so a Model built inside the library and freed here crashes in free().

#include <pinocchio/multibody.hpp>
#include <pinocchio/serialization.hpp>

#include <pinocchio/algorithm/aba-derivatives.hpp>
#include <pinocchio/algorithm/aba.hpp>
#include <pinocchio/algorithm/centroidal.hpp>
#include <pinocchio/algorithm/crba.hpp>
#include <pinocchio/algorithm/frames.hpp>
#include <pinocchio/algorithm/joint-configuration.hpp>
#include <pinocchio/algorithm/kinematics.hpp>
#include <pinocchio/algorithm/model.hpp>
#include <pinocchio/algorithm/regressor.hpp>
#include <pinocchio/algorithm/rnea-derivatives.hpp>
#include <pinocchio/algorithm/rnea.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace {

using Clock = std::chrono::steady_clock;
using pinocchio::Data;
using pinocchio::Model;

// Tells the compiler that the memory at `p` is read and may have been written.
inline void escape(const void* p) { asm volatile("" : : "g"(p) : "memory"); }

struct Options {
  std::string model, base, frame, states, out;
  int samples = 2000;
  int warmup = 200;
};

[[noreturn]] void fail(const std::string& message) {
  std::cerr << "driver: " << message << "\n";
  std::exit(2);
}

Options parse_args(int argc, char** argv) {
  Options o;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (i + 1 >= argc) fail("missing value after " + a);
    const std::string v = argv[++i];
    if (a == "--model") o.model = v;
    else if (a == "--base") o.base = v;
    else if (a == "--frame") o.frame = v;
    else if (a == "--states") o.states = v;
    else if (a == "--out") o.out = v;
    else if (a == "--samples") o.samples = std::stoi(v);
    else if (a == "--warmup") o.warmup = std::stoi(v);
    else fail("unknown argument " + a);
  }
  if (o.model.empty() || o.base.empty() || o.frame.empty() || o.states.empty() || o.out.empty())
    fail("--model, --base, --frame, --states and --out are required");
  if (o.samples < 1 || o.warmup < 0) fail("--samples must be >= 1 and --warmup >= 0");
  return o;
}

// One state: q (nq entries: a floating base's position and quaternion x y z w, then one
// position per one-dof joint), v and a (nv entries).
struct State {
  Eigen::VectorXd q, qd, qdd;
};

struct StatesFile {
  std::string robot;
  bool floating = false;
  std::vector<std::string> joints;  // the one-dof joints (a floating base's root joint excluded)
  std::size_t nq = 0, nv = 0;
  std::vector<State> states;
};

void expect(std::istream& in, const std::string& path, const std::string& want) {
  std::string key;
  in >> key;
  if (key != want) fail(path + ": expected '" + want + "', found '" + key + "'");
}

// Format (written by harness.py): lines "robot NAME", "base fixed|floating", "joints N NAME...",
// "states K NQ NV", then K lines of NQ + 2 NV numbers (q, v, a). Fixed: NQ = NV = N; floating:
// NQ = N + 7, NV = N + 6.
StatesFile read_states(const std::string& path) {
  std::ifstream in(path);
  if (!in) fail("cannot open states file " + path);
  StatesFile f;
  std::string base;
  std::size_t n = 0, k = 0;
  expect(in, path, "robot");
  in >> f.robot;
  expect(in, path, "base");
  in >> base;
  if (base != "fixed" && base != "floating") fail(path + ": base is '" + base + "'");
  f.floating = base == "floating";
  expect(in, path, "joints");
  in >> n;
  f.joints.resize(n);
  for (auto& j : f.joints) in >> j;
  expect(in, path, "states");
  in >> k >> f.nq >> f.nv;
  if (!in) fail(path + ": bad header");
  if (f.nq != n + (f.floating ? 7 : 0) || f.nv != n + (f.floating ? 6 : 0))
    fail(path + ": nq = " + std::to_string(f.nq) + ", nv = " + std::to_string(f.nv) + " for " +
         std::to_string(n) + " joints on a " + base + " base");
  for (std::size_t s = 0; s < k; ++s) {
    const auto nq = static_cast<Eigen::Index>(f.nq), nv = static_cast<Eigen::Index>(f.nv);
    State st{Eigen::VectorXd(nq), Eigen::VectorXd(nv), Eigen::VectorXd(nv)};
    for (auto* v : {&st.q, &st.qd, &st.qdd})
      for (Eigen::Index i = 0; i < v->size(); ++i) in >> (*v)[i];
    if (!in) fail(path + ": truncated at state " + std::to_string(s));
    f.states.push_back(std::move(st));
  }
  if (f.states.empty()) fail(path + ": no states");
  return f;
}

bool is_free_flyer(const Model& model, pinocchio::JointIndex j) {
  return model.joints[j].shortname() == "JointModelFreeFlyer";
}

// The model's coordinates must be the states file's: a floating base's free flyer first (joint 1,
// q[0..7], v[0..6]), then one one-dof joint per name, in the file's order (for a tree too:
// Pinocchio numbers the joints depth first, and idx_q, idx_v follow the joint order).
void check_coordinates(const Model& model, const StatesFile& sf) {
  const bool floating = model.njoints > 1 && is_free_flyer(model, 1);
  if (floating != sf.floating)
    fail(std::string("the model's root joint is ") + (floating ? "" : "not ") +
         "a free flyer, the states file says base " + (sf.floating ? "floating" : "fixed"));
  if (static_cast<std::size_t>(model.nq) != sf.nq || static_cast<std::size_t>(model.nv) != sf.nv)
    fail("model has nq = " + std::to_string(model.nq) + ", nv = " + std::to_string(model.nv) +
         "; the states file " + std::to_string(sf.nq) + ", " + std::to_string(sf.nv));
  const std::size_t first = floating ? 2 : 1;  // index of the first one-dof joint
  if (static_cast<std::size_t>(model.njoints) != first + sf.joints.size())
    fail("model has " + std::to_string(model.njoints - 1) + " joints, the states file " +
         std::to_string(sf.joints.size()) + (floating ? " and the root joint" : ""));
  if (floating && (model.joints[1].idx_q() != 0 || model.joints[1].idx_v() != 0))
    fail("the free flyer is not the first coordinate");
  const int q0 = floating ? 7 : 0, v0 = floating ? 6 : 0;
  for (std::size_t i = 0; i < sf.joints.size(); ++i) {
    const auto j = static_cast<pinocchio::JointIndex>(first + i);
    const auto& jm = model.joints[j];
    const int k = static_cast<int>(i);
    if (jm.nq() != 1 || jm.nv() != 1 || jm.idx_q() != q0 + k || jm.idx_v() != v0 + k)
      fail("joint " + model.names[j] + " is not one-dof in coordinate order");
    if (model.names[j] != sf.joints[i])
      fail("joint " + std::to_string(i) + " is " + model.names[j] + ", states file says " +
           sf.joints[i]);
  }
}

struct Timing {
  double min_ns, median_ns;
};

using Timings = std::vector<std::pair<std::string, Timing>>;

// Times `call(k)` for k = 0..count-1 per sample (one sweep), as described at the top.
template <typename F>
Timing time_sweeps(std::size_t count, const Options& o, F&& call) {
  for (int w = 0; w < o.warmup; ++w)
    for (std::size_t k = 0; k < count; ++k) call(k);
  std::vector<double> per_call(static_cast<std::size_t>(o.samples));
  for (auto& t : per_call) {
    const auto t0 = Clock::now();
    for (std::size_t k = 0; k < count; ++k) call(k);
    const auto t1 = Clock::now();
    t = std::chrono::duration<double, std::nano>(t1 - t0).count() / static_cast<double>(count);
  }
  std::sort(per_call.begin(), per_call.end());
  return {per_call.front(), per_call[per_call.size() / 2]};
}

// JSON helpers (numbers with 17 significant digits, matrices as arrays of rows).
std::string num(double x) {
  if (!std::isfinite(x)) fail("non-finite value in output");
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.17g", x);
  return buf;
}

template <typename M>
std::string mat(const Eigen::MatrixBase<M>& m) {
  std::ostringstream s;
  s << "[";
  for (Eigen::Index i = 0; i < m.rows(); ++i) {
    s << (i ? "," : "") << "[";
    for (Eigen::Index j = 0; j < m.cols(); ++j) s << (j ? "," : "") << num(m(i, j));
    s << "]";
  }
  s << "]";
  return s.str();
}

template <typename V>
std::string vec(const Eigen::MatrixBase<V>& v) {
  std::ostringstream s;
  s << "[";
  for (Eigen::Index i = 0; i < v.size(); ++i) s << (i ? "," : "") << num(v[i]);
  s << "]";
  return s.str();
}

std::string quoted(const std::string& x) { return "\"" + x + "\""; }

Model load_model(const std::string& path) {
  Model model;
  try {
    model.loadFromText(path);
  } catch (const std::exception& e) {
    fail("cannot load the Pinocchio model " + path + ": " + e.what());
  }
  return model;
}

// What the timed and checked functions share: the model, its data, the states, the compared
// frame and the rotation of its Jacobian and drift into robodyn's axes.
struct Bench {
  const Model& model;
  Data& data;
  const std::vector<State>& states;
  const Options& o;
  pinocchio::FrameIndex frame;
  // World to robodyn's axes: a fixed base expresses frames in the base frame (the base link's
  // rotation at the neutral configuration, identity for every robot here), a floating base in
  // world axes (identity), as Pinocchio's LOCAL_WORLD_ALIGNED.
  Eigen::Matrix3d r_base;
  Eigen::VectorXd zero;  // a = 0 for the drift
  Data::Matrix6x jac;

  std::size_t count() const { return states.size(); }
  template <typename F>
  Timing time(F&& call) {
    return time_sweeps(count(), o, std::forward<F>(call));
  }
};

// The functions timed on every robot.
void time_common(Bench& b, Timings& timings) {
  const Model& model = b.model;
  Data& data = b.data;
  const auto& states = b.states;
  pinocchio::Motion drift = pinocchio::Motion::Zero();
  timings.emplace_back("crba", b.time([&](std::size_t k) {
                         escape(states[k].q.data());
                         pinocchio::crba(model, data, states[k].q);
                         escape(data.M.data());
                       }));
  timings.emplace_back("crba_world", b.time([&](std::size_t k) {
                         escape(states[k].q.data());
                         pinocchio::crba(model, data, states[k].q, pinocchio::Convention::WORLD);
                         escape(data.M.data());
                       }));
  timings.emplace_back("rnea", b.time([&](std::size_t k) {
                         const State& s = states[k];
                         escape(s.q.data());
                         escape(s.qd.data());
                         escape(s.qdd.data());
                         pinocchio::rnea(model, data, s.q, s.qd, s.qdd);
                         escape(data.tau.data());
                       }));
  timings.emplace_back("gravity", b.time([&](std::size_t k) {
                         escape(states[k].q.data());
                         pinocchio::computeGeneralizedGravity(model, data, states[k].q);
                         escape(data.g.data());
                       }));
  timings.emplace_back("jacobian", b.time([&](std::size_t k) {
                         escape(states[k].q.data());
                         pinocchio::computeFrameJacobian(model, data, states[k].q, b.frame,
                                                         pinocchio::LOCAL_WORLD_ALIGNED, b.jac);
                         escape(b.jac.data());
                       }));
  timings.emplace_back("drift", b.time([&](std::size_t k) {
                         const State& s = states[k];
                         escape(s.q.data());
                         escape(s.qd.data());
                         pinocchio::forwardKinematics(model, data, s.q, s.qd, b.zero);
                         drift = pinocchio::getFrameClassicalAcceleration(
                           model, data, b.frame, pinocchio::LOCAL_WORLD_ALIGNED);
                         escape(&drift);
                       }));
  timings.emplace_back("regressor", b.time([&](std::size_t k) {
                         const State& s = states[k];
                         escape(s.q.data());
                         escape(s.qd.data());
                         escape(s.qdd.data());
                         pinocchio::computeJointTorqueRegressor(model, data, s.q, s.qd, s.qdd);
                         escape(data.jointTorqueRegressor.data());
                       }));
  // The forward dynamics' torque is the state's a vector read as torques (the Rust side uses
  // the same).
  timings.emplace_back("aba", b.time([&](std::size_t k) {
                         const State& s = states[k];
                         escape(s.q.data());
                         escape(s.qd.data());
                         escape(s.qdd.data());
                         pinocchio::aba(model, data, s.q, s.qd, s.qdd);
                         escape(data.ddq.data());
                       }));
}

// Every base: the derivatives and M^-1.
void time_derivatives(Bench& b, Timings& timings) {
  const Model& model = b.model;
  Data& data = b.data;
  const auto& states = b.states;
  Eigen::MatrixXd dg_dq = Eigen::MatrixXd::Zero(model.nv, model.nv);
  timings.emplace_back("rnea_derivatives", b.time([&](std::size_t k) {
                         const State& s = states[k];
                         escape(s.q.data());
                         escape(s.qd.data());
                         escape(s.qdd.data());
                         pinocchio::computeRNEADerivatives(model, data, s.q, s.qd, s.qdd);
                         escape(data.dtau_dq.data());
                         escape(data.dtau_dv.data());
                       }));
  timings.emplace_back("gravity_derivatives", b.time([&](std::size_t k) {
                         escape(states[k].q.data());
                         pinocchio::computeGeneralizedGravityDerivatives(model, data, states[k].q,
                                                                         dg_dq);
                         escape(dg_dq.data());
                       }));
  timings.emplace_back("minverse", b.time([&](std::size_t k) {
                         escape(states[k].q.data());
                         pinocchio::computeMinverse(model, data, states[k].q);
                         escape(data.Minv.data());
                       }));
  timings.emplace_back("aba_derivatives", b.time([&](std::size_t k) {
                         const State& s = states[k];
                         escape(s.q.data());
                         escape(s.qd.data());
                         escape(s.qdd.data());
                         pinocchio::computeABADerivatives(model, data, s.q, s.qd, s.qdd);
                         escape(data.ddq_dq.data());
                         escape(data.ddq_dv.data());
                         escape(data.Minv.data());
                       }));
}

// A floating base only: the centroidal map and the Coriolis matrix.
void time_floating(Bench& b, Timings& timings) {
  const auto& states = b.states;
  timings.emplace_back("centroidal_map", b.time([&](std::size_t k) {
                         escape(states[k].q.data());
                         pinocchio::computeCentroidalMap(b.model, b.data, states[k].q);
                         escape(b.data.Ag.data());
                       }));
  timings.emplace_back("coriolis_matrix", b.time([&](std::size_t k) {
                         escape(states[k].q.data());
                         escape(states[k].qd.data());
                         pinocchio::computeCoriolisMatrix(b.model, b.data, states[k].q,
                                                          states[k].qd);
                         escape(b.data.C.data());
                       }));
}

// The JSON members of one state's values shared by every robot: M (Pinocchio's upper triangle
// mirrored), tau, g, the frame's J and classical drift in robodyn's axes, Y_std pi and aba.
std::string common_values(Bench& b, const State& s, const Eigen::VectorXd& pi) {
  const Model& model = b.model;
  Data& data = b.data;
  pinocchio::crba(model, data, s.q);
  Eigen::MatrixXd m = data.M;
  m.triangularView<Eigen::StrictlyLower>() = m.transpose().triangularView<Eigen::StrictlyLower>();
  const Eigen::VectorXd tau = pinocchio::rnea(model, data, s.q, s.qd, s.qdd);
  const Eigen::VectorXd g = pinocchio::computeGeneralizedGravity(model, data, s.q);
  b.jac.setZero();
  pinocchio::computeFrameJacobian(model, data, s.q, b.frame, pinocchio::LOCAL_WORLD_ALIGNED, b.jac);
  Eigen::Matrix<double, 6, Eigen::Dynamic> j_rd(6, model.nv);
  j_rd.topRows<3>() = b.r_base.transpose() * b.jac.topRows<3>();
  j_rd.bottomRows<3>() = b.r_base.transpose() * b.jac.bottomRows<3>();
  pinocchio::forwardKinematics(model, data, s.q, s.qd, b.zero);
  const auto acc =
    pinocchio::getFrameClassicalAcceleration(model, data, b.frame, pinocchio::LOCAL_WORLD_ALIGNED);
  Eigen::Matrix<double, 6, 1> jd;
  jd.head<3>() = b.r_base.transpose() * acc.linear();
  jd.tail<3>() = b.r_base.transpose() * acc.angular();
  pinocchio::computeJointTorqueRegressor(model, data, s.q, s.qd, s.qdd);
  const Eigen::VectorXd y_pi = data.jointTorqueRegressor * pi;
  const Eigen::VectorXd ddq = pinocchio::aba(model, data, s.q, s.qd, s.qdd);
  std::ostringstream out;
  out << "\"M\":" << mat(m) << ",\"tau\":" << vec(tau) << ",\"g\":" << vec(g)
      << ",\"J\":" << mat(j_rd) << ",\"Jdot_qd\":" << vec(jd) << ",\"regressor_tau\":" << vec(y_pi)
      << ",\"qdd_forward\":" << vec(ddq);
  return out.str();
}

// Every base: dtau/dq and dqdd/dq (a floating base's q columns on the tangent space).
std::string derivative_values(Bench& b, const State& s) {
  pinocchio::computeRNEADerivatives(b.model, b.data, s.q, s.qd, s.qdd);
  const Eigen::MatrixXd dtau_dq = b.data.dtau_dq;
  pinocchio::computeABADerivatives(b.model, b.data, s.q, s.qd, s.qdd);
  const Eigen::MatrixXd ddq_dq = b.data.ddq_dq;
  return ",\"dtau_dq\":" + mat(dtau_dq) + ",\"dqdd_dq\":" + mat(ddq_dq);
}

// A floating base: A_g (linear, then angular momentum about the centre of mass, world axes) and
// the Coriolis matrix C(q, v).
std::string floating_values(Bench& b, const State& s) {
  const Eigen::MatrixXd ag = pinocchio::computeCentroidalMap(b.model, b.data, s.q);
  const Eigen::MatrixXd cm = pinocchio::computeCoriolisMatrix(b.model, b.data, s.q, s.qd);
  return ",\"Ag\":" + mat(ag) + ",\"C\":" + mat(cm);
}

}  // namespace

int main(int argc, char** argv) {
  const Options o = parse_args(argc, argv);
  const Model model = load_model(o.model);
  Data data(model);
  const StatesFile sf = read_states(o.states);
  check_coordinates(model, sf);
  const bool floating = sf.floating;

  if (!model.existBodyName(o.base)) fail("base link " + o.base + " unknown");
  if (!model.existBodyName(o.frame)) fail("frame link " + o.frame + " unknown");
  const auto base_id = model.getFrameId(o.base, pinocchio::BODY);
  const auto tip_id = model.getFrameId(o.frame, pinocchio::BODY);
  // A fixed base link hangs on the world, a floating one on the free flyer.
  if (model.frames[base_id].parentJoint != (floating ? 1u : 0u))
    fail(floating ? "base link is not the free flyer's body"
                  : "base link is not fixed to the world");
  Eigen::Matrix3d r_base = Eigen::Matrix3d::Identity();
  if (!floating) {
    pinocchio::framesForwardKinematics(model, data, pinocchio::neutral(model));
    r_base = data.oMf[base_id].rotation();
  }
  Bench b{model, data, sf.states, o, tip_id, r_base, Eigen::VectorXd::Zero(model.nv),
          Data::Matrix6x::Zero(6, model.nv)};

  // --- timings ---
  Timings timings;
  time_common(b, timings);
  time_derivatives(b, timings);
  if (floating) time_floating(b, timings);

  // --- values at every state (untimed) ---
  // Standard parameters pi (10 per body, Pinocchio's order; a floating base's body first) for
  // the check Y_std pi = tau.
  Eigen::VectorXd pi(10 * (model.njoints - 1));
  for (pinocchio::JointIndex j = 1; j < static_cast<pinocchio::JointIndex>(model.njoints); ++j)
    pi.segment<10>(10 * static_cast<Eigen::Index>(j - 1)) =
      model.inertias[j].toDynamicParameters();
  std::ostringstream values;
  for (std::size_t k = 0; k < b.count(); ++k) {
    const State& s = sf.states[k];
    values << (k ? ",\n" : "\n") << "{" << common_values(b, s, pi)
           << derivative_values(b, s) << (floating ? floating_values(b, s) : "") << "}";
  }

  std::ofstream out(o.out);
  if (!out) fail("cannot write " + o.out);
  out << "{\"side\":\"pinocchio\",\"pinocchio_version\":\"" << PINOCCHIO_VERSION << "\",";
  out << "\"eigen_version\":\"" << EIGEN_WORLD_VERSION << "." << EIGEN_MAJOR_VERSION << "."
      << EIGEN_MINOR_VERSION << "\",";
  out << "\"robot\":" << quoted(sf.robot) << ",\"floating\":" << (floating ? "true" : "false")
      << ",\"nq\":" << model.nq << ",\"nv\":" << model.nv << ",\"states\":" << b.count()
      << ",\"samples\":" << o.samples << ",\"warmup\":" << o.warmup << ",";
  out << "\"regressor_columns\":" << data.jointTorqueRegressor.cols() << ",";
  out << "\"timings\":{";
  for (std::size_t i = 0; i < timings.size(); ++i)
    out << (i ? "," : "") << quoted(timings[i].first) << ":{\"min_ns\":"
        << num(timings[i].second.min_ns) << ",\"median_ns\":" << num(timings[i].second.median_ns)
        << "}";
  out << "},\"values\":[" << values.str() << "\n]}\n";
  if (!out) fail("write to " + o.out + " failed");
  return 0;
}
