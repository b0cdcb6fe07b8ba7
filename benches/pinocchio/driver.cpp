// Pinocchio side of the robodyn/Pinocchio comparison (benches/pinocchio/README.md).
//
// Loads one Pinocchio model (a text archive that harness.py wrote with the wheel's Python bindings
// from the URDF: buildModelFromUrdf, then buildReducedModel for a chain's locked joints; a tree
// is the whole URDF), reads the states file written by harness.py, times crba, rnea,
// computeGeneralizedGravity, computeFrameJacobian of one body frame (LOCAL_WORLD_ALIGNED), that
// frame's classical drift (forwardKinematics at qdd = 0 + getFrameClassicalAcceleration,
// LOCAL_WORLD_ALIGNED), computeJointTorqueRegressor, the RNEA, gravity and ABA derivatives,
// computeMinverse and aba over the states, and writes one JSON file with the timings and the
// values at every state. The frame is a chain's tip link (robodyn's `tool` frame) or a tree's
// fingertip link.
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

// One state: one position per dof (every joint here is a one-dof revolute or prismatic joint
// with nq = 1).
struct State {
  Eigen::VectorXd q, qd, qdd;
};

struct StatesFile {
  std::string robot;
  std::vector<std::string> joints;
  std::vector<State> states;
};

// Format (written by harness.py): lines "robot NAME", "joints N NAME...", "states K", then K
// lines of 3N numbers (q, qd, qdd).
StatesFile read_states(const std::string& path) {
  std::ifstream in(path);
  if (!in) fail("cannot open states file " + path);
  StatesFile f;
  std::string key;
  std::size_t n = 0, k = 0;
  in >> key;
  if (key != "robot") fail(path + ": expected 'robot'");
  in >> f.robot >> key;
  if (key != "joints") fail(path + ": expected 'joints'");
  in >> n;
  f.joints.resize(n);
  for (auto& j : f.joints) in >> j;
  in >> key;
  if (key != "states") fail(path + ": expected 'states'");
  in >> k;
  for (std::size_t s = 0; s < k; ++s) {
    State st{Eigen::VectorXd(n), Eigen::VectorXd(n), Eigen::VectorXd(n)};
    for (auto* v : {&st.q, &st.qd, &st.qdd})
      for (std::size_t i = 0; i < n; ++i) in >> (*v)[static_cast<Eigen::Index>(i)];
    if (!in) fail(path + ": truncated at state " + std::to_string(s));
    f.states.push_back(std::move(st));
  }
  return f;
}

struct Timing {
  double min_ns, median_ns;
};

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

}  // namespace

int main(int argc, char** argv) {
  const Options o = parse_args(argc, argv);
  const Model model = load_model(o.model);
  Data data(model);
  const StatesFile sf = read_states(o.states);
  const auto nv = static_cast<std::size_t>(model.nv);

  // Coordinates: one per dof, in the states file's order (for a tree too: Pinocchio numbers the
  // joints depth first, and idx_v follows the joint order).
  if (model.nq != model.nv) fail("model has joints with nq != nv (continuous joints?)");
  if (sf.joints.size() != nv) fail("states file has a different number of joints");
  if (static_cast<std::size_t>(model.njoints) != nv + 1)
    fail("model has " + std::to_string(model.njoints - 1) + " joints for " + std::to_string(nv) +
         " dofs");
  for (std::size_t i = 0; i < nv; ++i) {
    const auto& jm = model.joints[i + 1];
    if (jm.nv() != 1 || static_cast<std::size_t>(jm.idx_v()) != i)
      fail("joint " + model.names[i + 1] + " is not one-dof in coordinate order");
    if (model.names[i + 1] != sf.joints[i])
      fail("joint " + std::to_string(i) + " is " + model.names[i + 1] + ", states file says " +
           sf.joints[i]);
  }
  if (!model.existBodyName(o.base)) fail("base link " + o.base + " unknown");
  if (!model.existBodyName(o.frame)) fail("frame link " + o.frame + " unknown");
  const auto base_id = model.getFrameId(o.base, pinocchio::BODY);
  const auto tip_id = model.getFrameId(o.frame, pinocchio::BODY);
  if (model.frames[base_id].parentJoint != 0) fail("base link is not fixed to the world");
  // The world-to-base rotation (robodyn expresses everything in the base frame).
  pinocchio::framesForwardKinematics(model, data, pinocchio::neutral(model));
  const Eigen::Matrix3d r_base = data.oMf[base_id].rotation();
  const auto to_base = [&](const Eigen::Matrix<double, 6, Eigen::Dynamic>& m) {
    Eigen::Matrix<double, 6, Eigen::Dynamic> out(6, m.cols());
    out.topRows<3>() = r_base.transpose() * m.topRows<3>();
    out.bottomRows<3>() = r_base.transpose() * m.bottomRows<3>();
    return out;
  };

  const auto& states = sf.states;
  const std::size_t count = states.size();
  if (count == 0) fail("no states");
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(model.nv);
  Data::Matrix6x jac = Data::Matrix6x::Zero(6, model.nv);
  pinocchio::Motion drift = pinocchio::Motion::Zero();

  // --- timings ---
  std::vector<std::pair<std::string, Timing>> timings;
  timings.emplace_back("crba", time_sweeps(count, o, [&](std::size_t k) {
                         escape(states[k].q.data());
                         pinocchio::crba(model, data, states[k].q);
                         escape(data.M.data());
                       }));
  timings.emplace_back("crba_world", time_sweeps(count, o, [&](std::size_t k) {
                         escape(states[k].q.data());
                         pinocchio::crba(model, data, states[k].q, pinocchio::Convention::WORLD);
                         escape(data.M.data());
                       }));
  timings.emplace_back("rnea", time_sweeps(count, o, [&](std::size_t k) {
                         const State& s = states[k];
                         escape(s.q.data());
                         escape(s.qd.data());
                         escape(s.qdd.data());
                         pinocchio::rnea(model, data, s.q, s.qd, s.qdd);
                         escape(data.tau.data());
                       }));
  timings.emplace_back("gravity", time_sweeps(count, o, [&](std::size_t k) {
                         escape(states[k].q.data());
                         pinocchio::computeGeneralizedGravity(model, data, states[k].q);
                         escape(data.g.data());
                       }));
  timings.emplace_back("jacobian", time_sweeps(count, o, [&](std::size_t k) {
                         escape(states[k].q.data());
                         pinocchio::computeFrameJacobian(model, data, states[k].q, tip_id,
                                                         pinocchio::LOCAL_WORLD_ALIGNED, jac);
                         escape(jac.data());
                       }));
  timings.emplace_back("drift", time_sweeps(count, o, [&](std::size_t k) {
                         const State& s = states[k];
                         escape(s.q.data());
                         escape(s.qd.data());
                         pinocchio::forwardKinematics(model, data, s.q, s.qd, zero);
                         drift = pinocchio::getFrameClassicalAcceleration(
                           model, data, tip_id, pinocchio::LOCAL_WORLD_ALIGNED);
                         escape(&drift);
                       }));
  timings.emplace_back("regressor", time_sweeps(count, o, [&](std::size_t k) {
                         const State& s = states[k];
                         escape(s.q.data());
                         escape(s.qd.data());
                         escape(s.qdd.data());
                         pinocchio::computeJointTorqueRegressor(model, data, s.q, s.qd, s.qdd);
                         escape(data.jointTorqueRegressor.data());
                       }));

  // Derivatives and forward dynamics. The forward dynamics' torque is the state's qdd vector
  // read as torques (the Rust side uses the same).
  Eigen::MatrixXd dg_dq = Eigen::MatrixXd::Zero(model.nv, model.nv);
  timings.emplace_back("rnea_derivatives", time_sweeps(count, o, [&](std::size_t k) {
                         const State& s = states[k];
                         escape(s.q.data());
                         escape(s.qd.data());
                         escape(s.qdd.data());
                         pinocchio::computeRNEADerivatives(model, data, s.q, s.qd, s.qdd);
                         escape(data.dtau_dq.data());
                         escape(data.dtau_dv.data());
                       }));
  timings.emplace_back("gravity_derivatives", time_sweeps(count, o, [&](std::size_t k) {
                         escape(states[k].q.data());
                         pinocchio::computeGeneralizedGravityDerivatives(model, data, states[k].q,
                                                                         dg_dq);
                         escape(dg_dq.data());
                       }));
  timings.emplace_back("minverse", time_sweeps(count, o, [&](std::size_t k) {
                         escape(states[k].q.data());
                         pinocchio::computeMinverse(model, data, states[k].q);
                         escape(data.Minv.data());
                       }));
  timings.emplace_back("aba", time_sweeps(count, o, [&](std::size_t k) {
                         const State& s = states[k];
                         escape(s.q.data());
                         escape(s.qd.data());
                         escape(s.qdd.data());
                         pinocchio::aba(model, data, s.q, s.qd, s.qdd);
                         escape(data.ddq.data());
                       }));
  timings.emplace_back("aba_derivatives", time_sweeps(count, o, [&](std::size_t k) {
                         const State& s = states[k];
                         escape(s.q.data());
                         escape(s.qd.data());
                         escape(s.qdd.data());
                         pinocchio::computeABADerivatives(model, data, s.q, s.qd, s.qdd);
                         escape(data.ddq_dq.data());
                         escape(data.ddq_dv.data());
                         escape(data.Minv.data());
                       }));

  // --- values at every state (untimed) ---
  // Standard parameters pi (10 per body, Pinocchio's order) for the check Y_std pi = tau.
  Eigen::VectorXd pi(10 * model.nv);
  for (pinocchio::JointIndex j = 1; j < static_cast<pinocchio::JointIndex>(model.njoints); ++j)
    pi.segment<10>(10 * static_cast<Eigen::Index>(j - 1)) =
      model.inertias[j].toDynamicParameters();

  std::ostringstream values;
  for (std::size_t k = 0; k < count; ++k) {
    const State& s = states[k];
    pinocchio::crba(model, data, s.q);
    Eigen::MatrixXd m = data.M;
    m.triangularView<Eigen::StrictlyLower>() = m.transpose().triangularView<Eigen::StrictlyLower>();
    const Eigen::VectorXd tau = pinocchio::rnea(model, data, s.q, s.qd, s.qdd);
    const Eigen::VectorXd g = pinocchio::computeGeneralizedGravity(model, data, s.q);
    jac.setZero();
    pinocchio::computeFrameJacobian(model, data, s.q, tip_id, pinocchio::LOCAL_WORLD_ALIGNED, jac);
    const Eigen::Matrix<double, 6, Eigen::Dynamic> j_base = to_base(jac);
    pinocchio::forwardKinematics(model, data, s.q, s.qd, zero);
    const auto acc =
      pinocchio::getFrameClassicalAcceleration(model, data, tip_id, pinocchio::LOCAL_WORLD_ALIGNED);
    Eigen::Matrix<double, 6, 1> jd;
    jd.head<3>() = r_base.transpose() * acc.linear();
    jd.tail<3>() = r_base.transpose() * acc.angular();
    pinocchio::computeJointTorqueRegressor(model, data, s.q, s.qd, s.qdd);
    const Eigen::VectorXd y_pi = data.jointTorqueRegressor * pi;
    pinocchio::computeRNEADerivatives(model, data, s.q, s.qd, s.qdd);
    const Eigen::MatrixXd dtau_dq = data.dtau_dq;
    const Eigen::VectorXd ddq = pinocchio::aba(model, data, s.q, s.qd, s.qdd);
    pinocchio::computeABADerivatives(model, data, s.q, s.qd, s.qdd);
    const Eigen::MatrixXd ddq_dq = data.ddq_dq;
    values << (k ? ",\n" : "\n") << "{\"M\":" << mat(m) << ",\"tau\":" << vec(tau)
           << ",\"g\":" << vec(g) << ",\"J\":" << mat(j_base) << ",\"Jdot_qd\":" << vec(jd)
           << ",\"regressor_tau\":" << vec(y_pi) << ",\"dtau_dq\":" << mat(dtau_dq)
           << ",\"qdd_forward\":" << vec(ddq) << ",\"dqdd_dq\":" << mat(ddq_dq) << "}";
  }

  std::ofstream out(o.out);
  if (!out) fail("cannot write " + o.out);
  out << "{\"side\":\"pinocchio\",\"pinocchio_version\":\"" << PINOCCHIO_VERSION << "\",";
  out << "\"eigen_version\":\"" << EIGEN_WORLD_VERSION << "." << EIGEN_MAJOR_VERSION << "."
      << EIGEN_MINOR_VERSION << "\",";
  out << "\"robot\":" << quoted(sf.robot) << ",\"nv\":" << nv << ",\"states\":" << count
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
