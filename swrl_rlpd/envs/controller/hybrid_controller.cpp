// Hybrid force/motion controller for the FR3 at 1 kHz, on raw MuJoCo mjModel*/mjData*.
//
//   tau = J^T { Lambda S (Kp X_e + Kd V_e) + (I - S) F_d } + N^T tau_posture + qfrc_bias,
//   Lambda = (J M^-1 J^T)^-1 (damped near singularities), N^T = I - J^T Lambda J M^-1,
//
// with J the TCP Jacobian of the 7 arm dofs and everything task-side expressed in the object frame
// {O}. One tick = mj_step1 (kinematics, mass matrix, bias), the law, ctrl, mj_step2. The Python
// wrapper checks every input; this file trusts it and only guards the numerics. No allocation per
// tick: the nv-sized buffers are sized once.

#include <mujoco/mujoco.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <array>
#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

namespace py = pybind11;

namespace {

constexpr int kArm = 7;
constexpr int kStateSize = 2 * kArm + 3 + 9;  // ReadState: q, torque, TCP pos, TCP rot
constexpr int kTargetSize = 3 + 4 + 6 + 6;    // StepTo: pos, quat, vel, force
using Arm = std::array<double, kArm>;
using ArmIdx = std::array<int, kArm>;
using Vec6 = std::array<double, 6>;
using Mat6 = std::array<double, 36>;
using Quat = std::array<double, 4>;  // w x y z
using Array = py::array_t<double, py::array::c_style | py::array::forcecast>;

// Status codes returned by step() (mirrored in interface.py, which raises SimulationDiverged).
enum Status { kOk = 0, kBadState = 1, kWarning = 2, kBadTorque = 3 };

Quat QuatMul(const Quat& a, const Quat& b) {
  return {a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3],
          a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2],
          a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1],
          a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0]};
}

Quat QuatConj(const Quat& q) { return {q[0], -q[1], -q[2], -q[3]}; }

// Shortest-path slerp as q0 * exp(t * log(q0^-1 q1)); the numpy twin uses the same formula.
// The relative rotation is set up once per target (Set) and evaluated at each tick's t (At).
struct Slerp {
  void Set(const Quat& q0, const Quat& q1) {
    start = q0;
    dq = QuatMul(QuatConj(q0), q1);
    if (dq[0] < 0) {
      for (double& v : dq) v = -v;
    }
    s = std::sqrt(dq[1] * dq[1] + dq[2] * dq[2] + dq[3] * dq[3]);
    angle = std::atan2(s, dq[0]);
  }
  Quat At(double t) const {
    if (s < 1e-12) return start;
    const double half = t * angle;
    const double k = std::sin(half) / s;
    return QuatMul(start, {std::cos(half), dq[1] * k, dq[2] * k, dq[3] * k});
  }
  Quat start = {1, 0, 0, 0}, dq = {1, 0, 0, 0};
  double s = 0, angle = 0;
};

// Rotation vector of q (angle * axis), with q and -q giving the same (shortest) rotation.
void QuatLog(const Quat& q_in, double out[3]) {
  Quat q = q_in;
  if (q[0] < 0) {
    for (double& v : q) v = -v;
  }
  const double s = std::sqrt(q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
  const double k = s < 1e-12 ? 2.0 : 2.0 * std::atan2(s, q[0]) / s;
  for (int i = 0; i < 3; ++i) out[i] = k * q[i + 1];
}

// In-place Cholesky of a symmetric 6x6 (lower triangle); false when not positive definite.
bool Cholesky6(Mat6& a) {
  for (int j = 0; j < 6; ++j) {
    double d = a[6 * j + j];
    for (int k = 0; k < j; ++k) d -= a[6 * j + k] * a[6 * j + k];
    if (!(d > 1e-300)) return false;
    d = std::sqrt(d);
    a[6 * j + j] = d;
    for (int i = j + 1; i < 6; ++i) {
      double v = a[6 * i + j];
      for (int k = 0; k < j; ++k) v -= a[6 * i + k] * a[6 * j + k];
      a[6 * i + j] = v / d;
    }
  }
  return true;
}

// x = A^-1 b from the Cholesky factor L of A (forward then backward substitution).
void CholeskySolve(const Mat6& l, const double b[6], double x[6]) {
  double y[6];
  for (int i = 0; i < 6; ++i) {
    double v = b[i];
    for (int k = 0; k < i; ++k) v -= l[6 * i + k] * y[k];
    y[i] = v / l[7 * i];
  }
  for (int i = 5; i >= 0; --i) {
    double v = y[i];
    for (int k = i + 1; k < 6; ++k) v -= l[6 * k + i] * x[k];
    x[i] = v / l[7 * i];
  }
}

struct Reference {
  double pos[3] = {0, 0, 0};
  Quat quat = {1, 0, 0, 0};
  Vec6 vel{};
  Vec6 force{};
};

class HybridCore {
 public:
  HybridCore(std::uintptr_t model_address, std::uintptr_t data_address, ArmIdx arm_qpos,
             ArmIdx arm_dof, ArmIdx arm_actuators, int gripper_actuator, int tcp_site, Arm tau_min,
             Arm tau_max, Arm q_min, Arm q_max)
      : m_(reinterpret_cast<const mjModel*>(model_address)),
        d_(reinterpret_cast<mjData*>(data_address)),
        arm_qpos_(arm_qpos),
        arm_dof_(arm_dof),
        arm_act_(arm_actuators),
        gripper_act_(gripper_actuator),
        site_(tcp_site),
        tau_min_(tau_min),
        tau_max_(tau_max),
        q_min_(q_min),
        q_max_(q_max),
        nv_(static_cast<int>(m_->nv)),
        jac_(6 * nv_),
        rhs_(7 * nv_, 0.0),
        half_(7 * nv_),
        sqrt_inv_d_(nv_) {
    for (int i = 0; i < 9; ++i) rot_o_[i] = (i % 4 == 0) ? 1.0 : 0.0;
    selection_.fill(1.0);
    kp_.fill(0.0);
    kd_.fill(0.0);
    posture_.fill(0.0);
    tau_.fill(0.0);
  }

  void SetObjectFrame(const std::array<double, 3>& pos, const std::array<double, 9>& rot) {
    for (int i = 0; i < 3; ++i) pos_o_[i] = pos[i];
    for (int i = 0; i < 9; ++i) rot_o_[i] = rot[i];
  }
  void SetSelection(const Vec6& s) { selection_ = s; }
  void SetGains(const Vec6& kp, const Vec6& kd) {
    kp_ = kp;
    kd_ = kd;
  }
  void SetNullspace(double kp, double kd, const Arm& posture) {
    null_kp_ = kp;
    null_kd_ = kd;
    posture_ = posture;
  }
  void SetSingularity(double manipulability_threshold, double max_damping) {
    w_threshold_ = manipulability_threshold;
    max_damping_ = max_damping;
  }
  void SetGripper(double width) { gripper_ = width; }

  // New target reached after n_ticks, starting from the reference in force right now. This runs
  // every policy step, so it checks its own arrays (a ValueError naming the argument, nothing
  // changed) instead of paying for the checks in Python; n_ticks is checked by the wrapper.
  void SetTarget(const Array& pos, const Array& quat, const Array& vel, const Array& force,
                 int n_ticks) {
    CheckVector("pos", pos, 3);
    CheckVector("quat", quat, 4);
    CheckVector("vel", vel, 6);
    CheckVector("force", force, 6);
    const double norm = CheckUnitQuat("quat", quat.data());
    Retarget(pos.data(), quat.data(), norm, vel.data(), force.data(), n_ticks);
  }

  // SetTarget from one packed array (pos 3, quat 4, vel 6, force 6), then Step: the per-step call
  // of the env, one crossing from Python instead of two and one array instead of four.
  std::pair<int, int> StepTo(const Array& target, int n_ticks) {
    CheckVector("target", target, kTargetSize);
    const double* t = target.data();
    const double norm = CheckUnitQuat("target[3:7] (quat)", t + 3);
    Retarget(t, t + 3, norm, t + 7, t + 13, n_ticks);
    return Step(n_ticks);
  }

  // Reference := the current TCP pose in {O}, zero twist and wrench.
  void ResetReference() {
    mj_kinematics(m_, d_);
    double p[3], r[9];
    TcpInObject(p, r);
    Reference ref;
    for (int i = 0; i < 3; ++i) ref.pos[i] = p[i];
    mju_mat2Quat(ref.quat.data(), r);
    start_ = target_ = current_ = ref;
    slerp_.Set(start_.quat, target_.quat);
    n_ticks_ = 1;
    tick_ = 1;
    reached_ = true;
  }

  // n physics ticks with the law applied at each; returns (status, ticks done).
  std::pair<int, int> Step(int n_ticks) {
    py::gil_scoped_release release;
    const int w_qpos = d_->warning[mjWARN_BADQPOS].number;
    const int w_qvel = d_->warning[mjWARN_BADQVEL].number;
    const int w_qacc = d_->warning[mjWARN_BADQACC].number;
    auto warned = [&]() {
      return d_->warning[mjWARN_BADQPOS].number != w_qpos ||
             d_->warning[mjWARN_BADQVEL].number != w_qvel ||
             d_->warning[mjWARN_BADQACC].number != w_qacc;
    };
    for (int t = 0; t < n_ticks; ++t) {
      mj_step1(m_, d_);
      if (warned()) return Fail(kWarning, t);  // mj_step1 checked qpos and qvel
      AdvanceReference();
      Arm tau;
      if (!Law(tau)) return Fail(kBadTorque, t);
      tau_ = tau;
      for (int j = 0; j < kArm; ++j) d_->ctrl[arm_act_[j]] = tau_[j];
      d_->ctrl[gripper_act_] = gripper_;
      mj_step2(m_, d_);
      if (warned()) return Fail(kWarning, t);
      if (!StateFinite()) return Fail(kBadState, t);
    }
    return {kOk, n_ticks};
  }

  // The law on the current state without stepping (recomputes the position/velocity stages).
  py::array_t<double> ComputeTorque() {
    mj_fwdPosition(m_, d_);
    mj_fwdVelocity(m_, d_);
    Arm tau;
    if (!Law(tau)) tau.fill(0.0);
    return ToArray(tau);
  }

  py::array_t<double> Torque() const { return ToArray(tau_); }
  double Manipulability() const { return manipulability_; }

  py::array_t<double> JointLimitMargins() const {
    Arm margin;
    for (int j = 0; j < kArm; ++j) {
      const double q = d_->qpos[arm_qpos_[j]];
      margin[j] = std::fmin(q - q_min_[j], q_max_[j] - q);
    }
    return ToArray(margin);
  }

  std::pair<py::array_t<double>, py::array_t<double>> TcpPose() {
    mj_kinematics(m_, d_);
    py::array_t<double> pos(3), rot({3, 3});
    TcpInObject(pos.mutable_data(), rot.mutable_data());
    return {pos, rot};
  }

  // Per-step readout without allocations: out (26 float64) <- arm q (7), last torque (7), TCP
  // position (3) and row-major rotation (9) in {O}, after refreshing the kinematics. It checks
  // its buffer itself (a copy would silently drop the writes), like SetTarget.
  void ReadState(const py::object& buffer) {
    const bool ok = py::isinstance<py::array>(buffer);
    py::array out = ok ? py::reinterpret_borrow<py::array>(buffer) : py::array();
    if (!ok || !out.dtype().is(py::dtype::of<double>()) || out.ndim() != 1 ||
        out.shape(0) != kStateSize || !(out.flags() & py::array::c_style) || !out.writeable())
      throw py::value_error("out must be a writeable, contiguous float64 array of shape (" +
                            std::to_string(kStateSize) + ",)");
    double* o = static_cast<double*>(out.mutable_data());
    mj_kinematics(m_, d_);
    for (int j = 0; j < kArm; ++j) {
      o[j] = d_->qpos[arm_qpos_[j]];
      o[kArm + j] = tau_[j];
    }
    TcpInObject(o + 2 * kArm, o + 2 * kArm + 3);
  }

  // classes[g1 * ngeom + g2]: 0 ignore the pair, 1 count its contacts, 2 report their normal forces.
  void SetContactClasses(const py::array_t<std::int8_t, py::array::c_style | py::array::forcecast>& c) {
    contact_classes_.assign(c.data(), c.data() + c.size());
  }

  // (contacts of class-1 pairs, normal forces of the class-2 contacts that have constraint rows)
  // over data.contact, i.e. the contacts of the last tick's collision stage.
  py::tuple ContactReport() const {
    if (contact_classes_.empty())
      throw std::runtime_error("contact_report needs set_contact_classes(...) first");
    const int ngeom = static_cast<int>(m_->ngeom);
    int counted = 0;
    py::list forces;
    for (int i = 0; i < d_->ncon; ++i) {
      const mjContact& c = d_->contact[i];
      if (c.geom[0] < 0 || c.geom[1] < 0) continue;  // flex contacts carry no geom pair
      const int kind = contact_classes_[c.geom[0] * ngeom + c.geom[1]];
      if (kind == 1) {
        ++counted;
      } else if (kind == 2 && c.efc_address >= 0) {
        forces.append(d_->efc_force[c.efc_address]);
      }
    }
    return py::make_tuple(counted, forces);
  }

 private:
  template <size_t N>
  static py::array_t<double> ToArray(const std::array<double, N>& a) {
    py::array_t<double> out(N);
    for (size_t i = 0; i < N; ++i) out.mutable_data()[i] = a[i];
    return out;
  }

  static double CheckUnitQuat(const char* name, const double* q) {
    const double norm = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
    if (std::fabs(norm - 1.0) > 1e-6)
      throw py::value_error(std::string(name) + " must be a unit quaternion (w, x, y, z), got norm " +
                            std::to_string(norm));
    return norm;
  }

  void Retarget(const double* pos, const double* quat, double norm, const double* vel,
                const double* force, int n_ticks) {
    start_ = current_;
    for (int i = 0; i < 3; ++i) target_.pos[i] = pos[i];
    for (int i = 0; i < 4; ++i) target_.quat[i] = quat[i] / norm;
    for (int i = 0; i < 6; ++i) {
      target_.vel[i] = vel[i];
      target_.force[i] = force[i];
    }
    slerp_.Set(start_.quat, target_.quat);
    n_ticks_ = n_ticks;
    tick_ = 0;
    reached_ = false;
  }

  // Same wording as interface.py's checks, e.g. "pos must have shape (3,), got shape (2,)".
  static void CheckVector(const char* name, const Array& a, int size) {
    if (a.ndim() != 1 || a.shape(0) != size) {
      std::string shape;
      for (int i = 0; i < a.ndim(); ++i) shape += (i ? ", " : "") + std::to_string(a.shape(i));
      if (a.ndim() == 1) shape += ",";
      throw py::value_error(std::string(name) + " must have shape (" + std::to_string(size) +
                            ",), got shape (" + shape + ")");
    }
    for (int i = 0; i < size; ++i)
      if (!std::isfinite(a.data()[i]))
        throw py::value_error(std::string(name) + " must be finite, got a non-finite value at index " +
                              std::to_string(i));
  }

  std::pair<int, int> Fail(int status, int tick) {
    tau_.fill(0.0);
    for (int j = 0; j < kArm; ++j) d_->ctrl[arm_act_[j]] = 0.0;
    return {status, tick};
  }

  bool StateFinite() const {
    for (int i = 0; i < m_->nq; ++i)
      if (!std::isfinite(d_->qpos[i])) return false;
    for (int i = 0; i < nv_; ++i)
      if (!std::isfinite(d_->qvel[i]) || !std::isfinite(d_->qacc[i])) return false;
    return true;
  }

  void TcpInObject(double p[3], double r[9]) const {
    const mjtNum* pw = d_->site_xpos + 3 * site_;
    const mjtNum* rw = d_->site_xmat + 9 * site_;
    double dp[3] = {pw[0] - pos_o_[0], pw[1] - pos_o_[1], pw[2] - pos_o_[2]};
    mju_mulMatTVec3(p, rot_o_, dp);
    mju_mulMatTMat(r, rot_o_, rw, 3, 3, 3);
  }

  void AdvanceReference() {
    if (tick_ == n_ticks_ && reached_) return;  // holding the target: current_ is already it
    if (tick_ < n_ticks_) ++tick_;
    reached_ = tick_ == n_ticks_;
    const double a = static_cast<double>(tick_) / n_ticks_;
    for (int i = 0; i < 3; ++i) current_.pos[i] = start_.pos[i] + a * (target_.pos[i] - start_.pos[i]);
    current_.quat = slerp_.At(a);
    for (int i = 0; i < 6; ++i) {
      current_.vel[i] = start_.vel[i] + a * (target_.vel[i] - start_.vel[i]);
      current_.force[i] = start_.force[i] + a * (target_.force[i] - start_.force[i]);
    }
  }

  // The control law on the stage data of mj_step1; false if the result is not finite.
  bool Law(Arm& tau) {
    const int nv = nv_;
    // TCP pose and Jacobian in {O}: rows 0-5 of rhs_; row 6 is the posture torque tau0.
    double p[3], r[9];
    TcpInObject(p, r);
    mj_jacSite(m_, d_, jac_.data(), jac_.data() + 3 * nv, site_);
    for (int blk = 0; blk < 2; ++blk) {
      const double* src = jac_.data() + 3 * nv * blk;
      double* dst = rhs_.data() + 3 * nv * blk;
      for (int i = 0; i < 3; ++i)
        for (int c = 0; c < nv; ++c)
          dst[nv * i + c] = rot_o_[i] * src[c] + rot_o_[3 + i] * src[nv + c] +
                            rot_o_[6 + i] * src[2 * nv + c];
    }
    Arm tau0;
    double* tau0_full = rhs_.data() + 6 * nv;  // zero outside the arm dofs
    for (int j = 0; j < kArm; ++j) {
      tau0[j] = null_kp_ * (posture_[j] - d_->qpos[arm_qpos_[j]]) - null_kd_ * d_->qvel[arm_dof_[j]];
      tau0_full[arm_dof_[j]] = tau0[j];
    }
    // Half solves h = D^-1/2 L^-T y (M = L^T D L), so that J M^-1 J^T = H H^T and
    // J M^-1 tau0 = H h0: one call for all seven rows, cheaper than six full solves.
    for (int c = 0; c < nv; ++c) sqrt_inv_d_[c] = std::sqrt(d_->qLDiagInv[c]);
    mj_solveM2(m_, d_, half_.data(), rhs_.data(), sqrt_inv_d_.data(), 7);
    // h is zero outside the arm dofs (L^-T only mixes a dof with its descendants, the fingers,
    // whose rows are zero), so all products run over the 7 arm columns.
    double jarm[6][kArm], harm[7][kArm];
    for (int j = 0; j < kArm; ++j) {
      const int c = arm_dof_[j];
      for (int i = 0; i < 6; ++i) jarm[i][j] = rhs_[nv * i + c];
      for (int i = 0; i < 7; ++i) harm[i][j] = half_[nv * i + c];
    }
    Mat6 a, jjt;
    double y[6];
    for (int i = 0; i < 6; ++i) {
      for (int k = 0; k <= i; ++k) {
        double s_a = 0, s_j = 0;
        for (int j = 0; j < kArm; ++j) {
          s_a += harm[i][j] * harm[k][j];
          s_j += jarm[i][j] * jarm[k][j];
        }
        a[6 * i + k] = a[6 * k + i] = s_a;
        jjt[6 * i + k] = jjt[6 * k + i] = s_j;
      }
      double s_y = 0;
      for (int j = 0; j < kArm; ++j) s_y += harm[i][j] * harm[6][j];
      y[i] = s_y;
    }
    // Yoshikawa manipulability from the Cholesky factor of J J^T (det = prod(diag)^2).
    manipulability_ = 0.0;
    if (Cholesky6(jjt)) {
      manipulability_ = 1.0;
      for (int i = 0; i < 6; ++i) manipulability_ *= jjt[7 * i];
    }
    // Damping grows smoothly as the manipulability falls below its threshold.
    double damping = 0.0;
    if (manipulability_ < w_threshold_) {
      const double x = 1.0 - manipulability_ / w_threshold_;
      damping = max_damping_ * x * x;
    }
    Mat6 chol = a;
    for (int i = 0; i < 6; ++i) chol[7 * i] += damping;
    if (!Cholesky6(chol)) {
      chol = a;
      for (int i = 0; i < 6; ++i) chol[7 * i] += max_damping_;
      if (!Cholesky6(chol)) return false;
    }

    // Pose and twist errors in {O}; orientation error on SO(3) as a rotation vector.
    Quat q_cur;
    mju_mat2Quat(q_cur.data(), r);
    double e[6], v[6];
    for (int i = 0; i < 3; ++i) e[i] = current_.pos[i] - p[i];
    QuatLog(QuatMul(current_.quat, QuatConj(q_cur)), e + 3);
    for (int i = 0; i < 6; ++i) {
      double twist = 0;
      for (int j = 0; j < kArm; ++j) twist += jarm[i][j] * d_->qvel[arm_dof_[j]];
      v[i] = current_.vel[i] - twist;
    }

    // The posture torque tau0 projected into the dynamically consistent null space adds
    // -J^T Lambda (J M^-1 tau0) to J^T Lambda u: one solve with Lambda^-1 covers both.
    double w[6], f[6];
    for (int i = 0; i < 6; ++i) w[i] = selection_[i] * (kp_[i] * e[i] + kd_[i] * v[i]) - y[i];
    CholeskySolve(chol, w, f);
    for (int i = 0; i < 6; ++i) f[i] += (1.0 - selection_[i]) * current_.force[i];
    for (int j = 0; j < kArm; ++j) {
      double t = tau0[j] + d_->qfrc_bias[arm_dof_[j]];
      for (int i = 0; i < 6; ++i) t += jarm[i][j] * f[i];
      if (!std::isfinite(t)) return false;
      tau[j] = std::fmin(tau_max_[j], std::fmax(tau_min_[j], t));
    }
    return true;
  }

  const mjModel* m_;
  mjData* d_;
  const ArmIdx arm_qpos_, arm_dof_, arm_act_;
  const int gripper_act_, site_;
  const Arm tau_min_, tau_max_, q_min_, q_max_;
  const int nv_;
  std::vector<double> jac_, rhs_, half_, sqrt_inv_d_;  // row-major: 6, 7, 7 and 1 x nv

  double pos_o_[3] = {0, 0, 0};
  double rot_o_[9];
  Vec6 selection_, kp_, kd_;
  double null_kp_ = 0, null_kd_ = 0;
  Arm posture_;
  double w_threshold_ = 0, max_damping_ = 0;
  double gripper_ = 0.04;
  Reference start_, target_, current_;
  Slerp slerp_;  // start_.quat -> target_.quat
  int n_ticks_ = 1, tick_ = 1;
  bool reached_ = false;  // current_ equals target_ (set once the last tick interpolated)
  Arm tau_;
  double manipulability_ = 0;
  std::vector<std::int8_t> contact_classes_;  // ngeom x ngeom, empty until set
};

}  // namespace

PYBIND11_MODULE(_hybrid_controller, mod) {
  mod.doc() = "C++ core of the 1 kHz hybrid force/motion controller (use swrl_rlpd.envs.controller)";
  py::class_<HybridCore>(mod, "HybridCore")
      .def(py::init<std::uintptr_t, std::uintptr_t, ArmIdx, ArmIdx, ArmIdx, int, int, Arm, Arm, Arm,
                    Arm>(),
           py::arg("model_address"), py::arg("data_address"), py::arg("arm_qpos"),
           py::arg("arm_dof"), py::arg("arm_actuators"), py::arg("gripper_actuator"),
           py::arg("tcp_site"), py::arg("tau_min"), py::arg("tau_max"), py::arg("q_min"),
           py::arg("q_max"))
      .def("set_object_frame", &HybridCore::SetObjectFrame)
      .def("set_selection", &HybridCore::SetSelection)
      .def("set_gains", &HybridCore::SetGains)
      .def("set_nullspace", &HybridCore::SetNullspace)
      .def("set_singularity", &HybridCore::SetSingularity)
      .def("set_gripper", &HybridCore::SetGripper)
      .def("set_target", &HybridCore::SetTarget)
      .def("reset_reference", &HybridCore::ResetReference)
      .def("step", &HybridCore::Step)
      .def("step_to", &HybridCore::StepTo)
      .def("compute_torque", &HybridCore::ComputeTorque)
      .def("torque", &HybridCore::Torque)
      .def("manipulability", &HybridCore::Manipulability)
      .def("joint_limit_margins", &HybridCore::JointLimitMargins)
      .def("tcp_pose", &HybridCore::TcpPose)
      .def("read_state", &HybridCore::ReadState)
      .def("set_contact_classes", &HybridCore::SetContactClasses)
      .def("contact_report", &HybridCore::ContactReport);
}
