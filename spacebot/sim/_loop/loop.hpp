// The 500 Hz loop of spacebot.sim.loop, compiled: plant, sensors, estimator or observer, controllers, log.
//
// This header is the whole compiled engine. It is included by exactly one translation unit per
// target (the Python extension core.cpp, the standalone benchmark bench_main.cpp), so Pinocchio's
// header-only algorithms are instantiated once per target, with hidden visibility.
//
// Every function mirrors a Python function of the reference engine, named in its comment; the
// Python code is the readable reference and tests/test_compiled.py holds the two to 1e-9.
//
// Inputs come as a Spec: a map from names to flat vectors of doubles, built by
// spacebot.sim.engine.loop_spec() (the model's joints, inertias and frames, the gains, the filter
// coefficients, the sensor noise table drawn up front from the seed, the trajectory table).
#pragma once

#include <chrono>
#include <cmath>
#include <cstdint>
#include <limits>
#include <map>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <Eigen/LU>
#include <unsupported/Eigen/MatrixFunctions>

#include <pinocchio/multibody.hpp>
#include <pinocchio/algorithm/centroidal.hpp>
#include <pinocchio/algorithm/crba.hpp>
#include <pinocchio/algorithm/frames.hpp>
#include <pinocchio/algorithm/joint-configuration.hpp>
#include <pinocchio/algorithm/kinematics.hpp>
#include <pinocchio/algorithm/rnea.hpp>

namespace spacebot
{
#ifndef SPACEBOT_DEFAULT_JOINT_COLLECTION
  /// The joints a SpaceRobot can have: a free-flyer or planar root and single-DoF revolute joints
  /// (plus the mimic joint, which Pinocchio's model code names). A narrower variant than
  /// Pinocchio's default collection: the algorithms are the same templates, instantiated over
  /// 7 joint types instead of 25, which builds about three times faster and dispatches faster.
  template<typename _Scalar, int _Options>
  struct JointCollectionTpl
  {
    typedef _Scalar Scalar;
    static constexpr int Options = _Options;

    typedef pinocchio::JointModelRevoluteTpl<Scalar, Options, 0> JointModelRX;
    typedef pinocchio::JointModelRevoluteTpl<Scalar, Options, 1> JointModelRY;
    typedef pinocchio::JointModelRevoluteTpl<Scalar, Options, 2> JointModelRZ;
    typedef pinocchio::JointModelRevoluteUnalignedTpl<Scalar, Options> JointModelRevoluteUnaligned;
    typedef pinocchio::JointModelFreeFlyerTpl<Scalar, Options> JointModelFreeFlyer;
    typedef pinocchio::JointModelPlanarTpl<Scalar, Options> JointModelPlanar;
    typedef pinocchio::JointModelMimicTpl<Scalar, Options, JointCollectionTpl> JointModelMimic;
    typedef boost::variant<
      JointModelRX,
      JointModelRY,
      JointModelRZ,
      JointModelFreeFlyer,
      JointModelPlanar,
      JointModelRevoluteUnaligned,
      boost::recursive_wrapper<JointModelMimic>>
      JointModelVariant;

    typedef pinocchio::JointDataRevoluteTpl<Scalar, Options, 0> JointDataRX;
    typedef pinocchio::JointDataRevoluteTpl<Scalar, Options, 1> JointDataRY;
    typedef pinocchio::JointDataRevoluteTpl<Scalar, Options, 2> JointDataRZ;
    typedef pinocchio::JointDataRevoluteUnalignedTpl<Scalar, Options> JointDataRevoluteUnaligned;
    typedef pinocchio::JointDataFreeFlyerTpl<Scalar, Options> JointDataFreeFlyer;
    typedef pinocchio::JointDataPlanarTpl<Scalar, Options> JointDataPlanar;
    typedef pinocchio::JointDataMimicTpl<Scalar, Options, JointCollectionTpl> JointDataMimic;
    typedef boost::variant<
      JointDataRX,
      JointDataRY,
      JointDataRZ,
      JointDataFreeFlyer,
      JointDataPlanar,
      JointDataRevoluteUnaligned,
      boost::recursive_wrapper<JointDataMimic>>
      JointDataVariant;
  };
  using Model = pinocchio::ModelTpl<double, 0, JointCollectionTpl>;
  using Data = pinocchio::DataTpl<double, 0, JointCollectionTpl>;
  using JointModel = pinocchio::JointModelTpl<double, 0, JointCollectionTpl>;
#else
  using Model = pinocchio::Model;
  using Data = pinocchio::Data;
  using JointModel = pinocchio::JointModel;
#endif

  /// What this build of the loop runs beyond the paper's trial, as spacebot.sim.engine.FEATURES names it:
  /// any end-point task rows, F/T sensors on a subset of the appendage joints, the model-based
  /// observer. Python checks them, so an extension built from older sources is refused for a trial
  /// it would get wrong.
  inline const char * const FEATURES[] = {"task-rows", "ft-subset", "observer"};

  using Vec = Eigen::VectorXd;
  using Mat = Eigen::MatrixXd;
  using Index = Eigen::Index;
  using Indices = std::vector<Index>;
  using Spec = std::map<std::string, std::vector<double>>;

  /// A malformed Spec: the message names the key.
  struct SpecError : std::runtime_error
  {
    using std::runtime_error::runtime_error;
  };

  /// Joint kinds, as spacebot.sim.engine.JOINT_KINDS numbers them.
  enum JointKind : int
  {
    FREE_FLYER = 0,
    PLANAR = 1,
    REVOLUTE_X = 2,
    REVOLUTE_Y = 3,
    REVOLUTE_Z = 4,
    REVOLUTE_UNALIGNED = 5
  };

  inline const std::vector<double> & get(const Spec & spec, const std::string & key, long size = -1)
  {
    auto it = spec.find(key);
    if (it == spec.end())
      throw SpecError("loop spec has no entry '" + key + "'");
    if (size >= 0 && long(it->second.size()) != size)
      throw SpecError(
        "loop spec entry '" + key + "' has " + std::to_string(it->second.size()) + " values, expected "
        + std::to_string(size));
    return it->second;
  }

  inline double scalar(const Spec & spec, const std::string & key)
  {
    return get(spec, key, 1)[0];
  }

  inline Vec vec(const Spec & spec, const std::string & key, long size = -1)
  {
    const auto & v = get(spec, key, size);
    return Eigen::Map<const Vec>(v.data(), Index(v.size()));
  }

  /// A rows × cols matrix from a spec entry written row by row (numpy's ravel).
  inline Mat mat(const Spec & spec, const std::string & key, Index rows, Index cols)
  {
    const auto & v = get(spec, key, long(rows * cols));
    return Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(v.data(), rows, cols);
  }

  inline Indices indices(const Spec & spec, const std::string & key)
  {
    const auto & v = get(spec, key);
    Indices out(v.size());
    for (size_t i = 0; i < v.size(); ++i)
      out[i] = Index(v[i]);
    return out;
  }

  inline pinocchio::SE3 placement(const double * p)
  {
    // 12 numbers: the rotation row by row, then the translation
    Eigen::Matrix3d R;
    R << p[0], p[1], p[2], p[3], p[4], p[5], p[6], p[7], p[8];
    return pinocchio::SE3(R, Eigen::Vector3d(p[9], p[10], p[11]));
  }

  /// A Pinocchio model rebuilt joint by joint from the Python model (spacebot.sim.engine._model_spec):
  /// same joint order, placements and inertias, so q, v and every algorithm's output match.
  /// Returns the model and the id of its end-point frame.
  inline std::pair<Model, pinocchio::FrameIndex> build_model(const Spec & spec, const std::string & prefix)
  {
    const auto & kinds = get(spec, prefix + "joint_kind");
    const long nj = long(kinds.size());
    const auto & parents = get(spec, prefix + "joint_parent", nj);
    const auto & placements = get(spec, prefix + "joint_placement", 12 * nj);
    const auto & axes = get(spec, prefix + "joint_axis", 3 * nj);
    const auto & inertias = get(spec, prefix + "inertia", 13 * nj);
    Model model;
    for (long i = 0; i < nj; ++i)
    {
      JointModel joint;
      switch (int(kinds[size_t(i)]))
      {
      case FREE_FLYER:
        joint = pinocchio::JointModelFreeFlyer();
        break;
      case PLANAR:
        joint = pinocchio::JointModelPlanar();
        break;
      case REVOLUTE_X:
        joint = pinocchio::JointModelRX();
        break;
      case REVOLUTE_Y:
        joint = pinocchio::JointModelRY();
        break;
      case REVOLUTE_Z:
        joint = pinocchio::JointModelRZ();
        break;
      case REVOLUTE_UNALIGNED:
        joint = pinocchio::JointModelRevoluteUnaligned(
          Eigen::Vector3d(axes[size_t(3 * i)], axes[size_t(3 * i + 1)], axes[size_t(3 * i + 2)]));
        break;
      default:
        throw SpecError(prefix + "joint_kind: unknown joint kind " + std::to_string(kinds[size_t(i)]));
      }
      const auto jid = model.addJoint(
        pinocchio::JointIndex(parents[size_t(i)]), joint, placement(&placements[size_t(12 * i)]),
        "joint" + std::to_string(i + 1));
      const double * in = &inertias[size_t(13 * i)];
      Eigen::Matrix3d I;
      I << in[4], in[5], in[6], in[7], in[8], in[9], in[10], in[11], in[12];
      // set, not appendBodyToJoint: adding to a zero inertia would round the lever
      model.inertias[jid] = pinocchio::Inertia(in[0], Eigen::Vector3d(in[1], in[2], in[3]), I);
    }
    model.armature = vec(spec, prefix + "armature", model.nv);
    model.gravity.setZero();
    const auto & frame = get(spec, prefix + "frame", 13);
    const auto fid = model.addFrame(
      Model::Frame("end_point", pinocchio::JointIndex(frame[0]), 0, placement(&frame[1]), pinocchio::OP_FRAME));
    return {model, fid};
  }

  /// Row-major views of the log arrays (one row per control instant), owned by the caller.
  struct LogBuffers
  {
    double * q = nullptr;
    double * v = nullptr;
    double * x_e = nullptr;
    double * xdot_e = nullptr;
    double * phi_f_est = nullptr;
    double * phidot_f_est = nullptr;
    double * tau_ft = nullptr;
    double * base_attitude = nullptr;
    double * qdot_m_cmd = nullptr;
    double * tau_m = nullptr;
    double * momentum = nullptr;
  };

  /// The names of the logged arrays the compiled loop writes, and their widths (n_ft: F/T readings).
  inline std::vector<std::pair<std::string, Index>> log_fields(Index nq, Index nv, Index n_arm, Index n_app,
                                                               Index n_ft)
  {
    return {{"q", nq},         {"v", nv},          {"x_e", 3},        {"xdot_e", 3},
            {"phi_f_est", n_app}, {"phidot_f_est", n_app}, {"tau_ft", n_ft}, {"base_attitude", 3},
            {"qdot_m_cmd", n_arm}, {"tau_m", n_arm},   {"momentum", 6}};
  }

  inline double clip(double x, double lo, double hi)
  {
    // np.clip: NaN passes through
    return x < lo ? lo : (x > hi ? hi : x);
  }

  /// The phases of one control step, for the benchmark's breakdown.
  enum Phase : int
  {
    PHASE_SENSE = 0,    // kinematics for the log, sensors, estimator, momentum
    PHASE_DYNAMICS = 1, // the controller's model: H, c, J, Schur complement (eq. 6-11)
    PHASE_LAW = 2,      // the control law (eq. 17, 18 or 25)
    PHASE_PLANT = 3,    // RK4 of the plant with the servo (eq. 4, 5)
    N_PHASES = 4
  };

  /// spacebot.sim.plant.Plant: prescribed arm acceleration, passive joint, servo, RK4 on the manifold.
  class Plant
  {
  public:
    Model model;
    Data data;
    Vec q, v;

    Plant(const Spec & spec, const Model & m)
    : model(m)
    , data(m)
    {
      q0 = vec(spec, "plant.q0", model.nq);
      v0 = vec(spec, "plant.v0", model.nv);
      arm_v = indices(spec, "plant.arm_v");
      app_q = indices(spec, "plant.app_q");
      app_v = indices(spec, "plant.app_v");
      K = vec(spec, "plant.stiffness", Index(app_v.size()));
      D = vec(spec, "plant.damping", Index(app_v.size()));
      n_base = Index(scalar(spec, "plant.n_base"));
      dt = scalar(spec, "dt");
      substeps = int(scalar(spec, "substeps"));
      lag = scalar(spec, "servo.lag") != 0.0;
      time_constant = scalar(spec, "servo.time_constant_s");
      rate_limit = scalar(spec, "servo.rate_limit_radps");
      torque_limit = scalar(spec, "servo.torque_limit_nm");
      const Index nv = model.nv, nm = Index(arm_v.size());
      H.resize(nv, nv);
      c.resize(nv);
      a.resize(nv);
      tau_m.resize(nm);
      tau_m2.resize(nm);
      tau_sat.resize(nm);
      saturated.assign(size_t(nm), false);
      none_saturated.assign(size_t(nm), false);
      for (int i = 0; i < 4; ++i)
      {
        ak[i].resize(nv);
        tk[i].resize(nm);
      }
      v2.resize(nv);
      v3.resize(nv);
      v4.resize(nv);
      q2.resize(model.nq);
      q3.resize(model.nq);
      q4.resize(model.nq);
      dq.resize(nv);
      a_m.resize(nm);
      a_hold.resize(nm);
      cmd.resize(nm);
      tau_sum.resize(nm);
      reset();
    }

    void reset()
    {
      q = q0;
      v = v0;
    }

    /// Plant.accelerations: the full acceleration and the arm torques for prescribed a_m (eq. 4).
    void accelerations(const Vec & qs, const Vec & vs, const Vec & am, Vec & acc, Vec & tau)
    {
      pinocchio::crba(model, data, qs);
      H = data.M;
      H.triangularView<Eigen::StrictlyLower>() = H.transpose();
      pinocchio::nonLinearEffects(model, data, qs, vs);
      c = data.nle;
      solve(qs, vs, am, none_saturated, acc, tau);
      if (std::isfinite(torque_limit))
      {
        bool any = false;
        for (Index i = 0; i < tau.size(); ++i)
        {
          saturated[size_t(i)] = std::abs(tau[i]) > torque_limit;
          any = any || saturated[size_t(i)];
        }
        if (any)
        {
          for (Index i = 0; i < tau.size(); ++i)
            tau_sat[i] = clip(tau[i], -torque_limit, torque_limit);
          solve(qs, vs, am, saturated, acc, tau);
        }
      }
    }

    /// Plant.step: one control period with the commanded arm rates held; returns the mean torques.
    const Vec & step(const Vec & qdot_m_cmd)
    {
      const Index nm = cmd.size();
      for (Index i = 0; i < nm; ++i)
      {
        cmd[i] = clip(qdot_m_cmd[i], -rate_limit, rate_limit);
        a_hold[i] = (cmd[i] - v[arm_v[size_t(i)]]) / dt;
      }
      const double h = dt / substeps;
      tau_sum.setZero();
      for (int s = 0; s < substeps; ++s)
      {
        arm_acceleration(v);
        accelerations(q, v, a_m, ak[0], tk[0]);
        v2 = v + 0.5 * h * ak[0];
        dq = 0.5 * h * v;
        pinocchio::integrate(model, q, dq, q2);
        arm_acceleration(v2);
        accelerations(q2, v2, a_m, ak[1], tk[1]);
        v3 = v + 0.5 * h * ak[1];
        dq = 0.5 * h * v2;
        pinocchio::integrate(model, q, dq, q3);
        arm_acceleration(v3);
        accelerations(q3, v3, a_m, ak[2], tk[2]);
        v4 = v + h * ak[2];
        dq = h * v3;
        pinocchio::integrate(model, q, dq, q4);
        arm_acceleration(v4);
        accelerations(q4, v4, a_m, ak[3], tk[3]);
        dq = h / 6.0 * (v + 2.0 * v2 + 2.0 * v3 + v4);
        pinocchio::integrate(model, q, dq, q2);
        q = q2;
        v = v + h / 6.0 * (ak[0] + 2.0 * ak[1] + 2.0 * ak[2] + ak[3]);
        tau_sum += (tk[0] + 2.0 * tk[1] + 2.0 * tk[2] + tk[3]) / 6.0;
      }
      tau_m = tau_sum / double(substeps);
      return tau_m;
    }

  private:
    Vec q0, v0, K, D;
    Indices arm_v, app_q, app_v;
    Index n_base = 6;
    double dt = 0.002, time_constant = 0.01, rate_limit = INFINITY, torque_limit = INFINITY;
    int substeps = 1;
    bool lag = false;
    Mat H;
    Vec c, a, tau_m, tau_m2, tau_sat;
    std::vector<bool> saturated, none_saturated;
    Vec ak[4], tk[4];
    Vec v2, v3, v4, q2, q3, q4, dq, a_m, a_hold, cmd, tau_sum;
    // workspace of solve()
    Indices free_, known_;
    Mat H_ff, H_fk;
    Vec rhs, a_known;
    Eigen::LLT<Mat> llt;

    /// plant.rk4_stage's arm acceleration: the lag servo's first-order response, or the ideal servo's hold.
    void arm_acceleration(const Vec & vs)
    {
      if (lag)
        for (Index i = 0; i < a_m.size(); ++i)
          a_m[i] = (cmd[i] - vs[arm_v[size_t(i)]]) / time_constant;
      else
        a_m = a_hold;
    }

    /// Plant._solve: known accelerations on unsaturated arm joints, known torques elsewhere.
    void solve(
      const Vec & qs, const Vec & vs, const Vec & am, const std::vector<bool> & sat, Vec & acc, Vec & tau)
    {
      free_.clear();
      known_.clear();
      for (Index i = 0; i < n_base; ++i)
        free_.push_back(i);
      for (Index j : app_v)
        free_.push_back(j);
      const size_t n_u = free_.size();
      for (size_t i = 0; i < arm_v.size(); ++i)
        (sat[i] ? free_ : known_).push_back(arm_v[i]);
      const Index nf = Index(free_.size()), nk = Index(known_.size());
      rhs.setZero(nf);
      for (size_t i = 0; i < app_v.size(); ++i)
        rhs[Index(n_base + Index(i))] = -K[Index(i)] * qs[app_q[i]] - D[Index(i)] * vs[app_v[i]]; // eq. (5)
      for (size_t i = 0, s = n_u; i < arm_v.size(); ++i)
        if (sat[i])
          rhs[Index(s++)] = tau_sat[Index(i)];
      acc.setZero();
      a_known.resize(nk);
      for (size_t i = 0, k = 0; i < arm_v.size(); ++i)
        if (!sat[i])
        {
          acc[arm_v[i]] = am[Index(i)];
          a_known[Index(k++)] = am[Index(i)];
        }
      H_ff.resize(nf, nf);
      H_fk.resize(nf, nk);
      for (Index r = 0; r < nf; ++r)
      {
        rhs[r] -= c[free_[size_t(r)]];
        for (Index col = 0; col < nf; ++col)
          H_ff(r, col) = H(free_[size_t(r)], free_[size_t(col)]);
        for (Index col = 0; col < nk; ++col)
          H_fk(r, col) = H(free_[size_t(r)], known_[size_t(col)]);
      }
      rhs.noalias() -= H_fk * a_known;
      llt.compute(H_ff);
      rhs = llt.solve(rhs);
      for (Index r = 0; r < nf; ++r)
        acc[free_[size_t(r)]] = rhs[r];
      for (size_t i = 0; i < arm_v.size(); ++i)
        tau[Index(i)] = H.row(arm_v[i]).dot(acc) + c[arm_v[i]];
    }
  };

  /// spacebot.control: the controller's model evaluation and the three laws.
  class Controller
  {
  public:
    Controller(const Spec & spec, const Model & m, pinocchio::FrameIndex frame)
    : model(m)
    , data(m)
    , fid(frame)
    {
      q0 = vec(spec, "control.q0", model.nq);
      arm_q = indices(spec, "control.arm_q");
      arm_v = indices(spec, "control.arm_v");
      app_v = indices(spec, "control.app_v");
      planar = scalar(spec, "control.planar") != 0.0;
      n_base = Index(scalar(spec, "control.n_base"));
      kind = int(scalar(spec, "controller.kind"));
      D_c = scalar(spec, "controller.D_c");
      D_q = scalar(spec, "controller.D_q");
      threshold = scalar(spec, "controller.singular_value_threshold");
      max_damping = scalar(spec, "controller.max_damping");
      relaxation = scalar(spec, "controller.relaxation") != 0.0;
      relaxation_gamma = scalar(spec, "controller.relaxation_gamma");
      max_command = scalar(spec, "controller.max_command_radps");
      rows = indices(spec, "controller.task_rows");
      dt = scalar(spec, "dt");
      r = arm_v;
      r.insert(r.end(), app_v.begin(), app_v.end());
      n_arm = Index(arm_v.size());
      n_app = Index(app_v.size());
      const Index nr = Index(r.size()), nv = model.nv, nt = Index(rows.size());
      q.resize(model.nq);
      v = Vec::Zero(nv);
      zero = Vec::Zero(nv);
      H.resize(nv, nv);
      H_bc.resize(n_base, nr);
      X.resize(n_base, nr);
      y.resize(n_base);
      c.resize(nv);
      J = Data::Matrix6x::Zero(6, nv);
      H_hat.resize(nr, nr);
      c_hat.resize(nr);
      J_g.resize(6, nr);
      J_gm.resize(nt, n_arm);
      J_gf.resize(nt, n_app);
      J_pinv.resize(n_arm, nt);
      P.resize(n_arm, n_arm);
      h.resize(n_app, n_arm);
      h_pinv.resize(n_arm, n_app);
      cmd.resize(n_arm);
      secondary.resize(n_arm);
      tmp_t.resize(nt);
      tmp_f.resize(n_app);
      tmp_m.resize(n_arm);
      hP.resize(n_app, n_arm);
    }

    /// Controller.model_state then coupled_dynamics(zero_momentum=True): eq. (6)-(11), (20)-(21).
    void dynamics(const Eigen::Vector3d & attitude, const Vec & phi_m, const Vec & phidot_m, const Vec & phidot_f)
    {
      q = q0;
      if (planar)
      {
        q[2] = std::cos(attitude[2]);
        q[3] = std::sin(attitude[2]);
      }
      else
      {
        const Eigen::Matrix3d R = pinocchio::rpy::rpyToMatrix(attitude[0], attitude[1], attitude[2]);
        q.segment<4>(3) = Eigen::Quaterniond(R).coeffs();
      }
      for (Index i = 0; i < n_arm; ++i)
      {
        q[arm_q[size_t(i)]] = phi_m[i];
        v[arm_v[size_t(i)]] = phidot_m[i];
      }
      for (Index i = 0; i < n_app; ++i)
        v[app_v[size_t(i)]] = phidot_f[i];
      pinocchio::crba(model, data, q);
      H = data.M;
      H.triangularView<Eigen::StrictlyLower>() = H.transpose();
      const Index nr = Index(r.size());
      for (Index j = 0; j < nr; ++j)
        H_bc.col(j) = H.col(r[size_t(j)]).head(n_base); // eq. (9)
      llt.compute(H.topLeftCorner(n_base, n_base));
      X = llt.solve(H_bc);
      v_r.resize(nr);
      for (Index j = 0; j < nr; ++j)
        v_r[j] = v[r[size_t(j)]];
      v.head(n_base).noalias() = -X * v_r; // zero momentum: the upper row of eq. (4)
      pinocchio::rnea(model, data, q, v, zero);
      c = data.tau;
      pinocchio::computeFrameJacobian(model, data, q, fid, pinocchio::LOCAL_WORLD_ALIGNED, J);
      y = llt.solve(c.head(n_base));
      for (Index i = 0; i < nr; ++i)
        for (Index j = 0; j < nr; ++j)
          H_hat(i, j) = H(r[size_t(i)], r[size_t(j)]);
      H_hat.noalias() -= H_bc.transpose() * X; // eq. (7)
      H_hat = 0.5 * (H_hat + H_hat.transpose()).eval();
      for (Index i = 0; i < nr; ++i)
        c_hat[i] = c[r[size_t(i)]];
      c_hat.noalias() -= H_bc.transpose() * y; // eq. (8)
      for (Index j = 0; j < nr; ++j)
        J_g.col(j) = J.col(r[size_t(j)]);
      J_g.noalias() -= J.leftCols(n_base) * X; // eq. (10)
    }

    /// Blocks of the last dynamics(): Ĥ_fm, Ĥ_f, ĉ_f of eq. (13) (empty for the rigid model).
    Eigen::Block<const Mat> H_hat_fm() const
    {
      return H_hat.bottomLeftCorner(n_app, n_arm);
    }

    Eigen::Block<const Mat> H_hat_f() const
    {
      return H_hat.bottomRightCorner(n_app, n_app);
    }

    Eigen::VectorBlock<const Vec> c_hat_f() const
    {
      return c_hat.tail(n_app);
    }

    Index appendage_joints() const
    {
      return n_app;
    }

    /// Controller.command after dynamics(): φ̇_m^d of the configured law, clipped.
    const Vec & law(const Vec & phidot_m, const Vec & phidot_f, const Vec & xdot_des)
    {
      const Index nt = Index(rows.size());
      for (Index i = 0; i < nt; ++i)
      {
        J_gm.row(i) = J_g.row(rows[size_t(i)]).head(n_arm);
        J_gf.row(i) = J_g.row(rows[size_t(i)]).tail(n_app);
      }
      if (kind == 0) // rigid_control, eq. (25)
      {
        damped_pinv(J_gm, J_pinv);
        cmd.noalias() = J_pinv * xdot_des;
      }
      else if (kind == 1) // suppression_control, eq. (17)
      {
        suppression_control(phidot_m, phidot_f, cmd);
      }
      else // simultaneous_control, eq. (18)
      {
        damped_pinv(J_gm, J_pinv);
        P.setIdentity();
        P.noalias() -= J_pinv * J_gm;
        tmp_t = xdot_des;
        tmp_t.noalias() -= J_gf * phidot_f;
        cmd.noalias() = J_pinv * tmp_t; // eq. (12) with the desired velocity
        suppression_control(phidot_m, phidot_f, tmp_m);
        secondary.noalias() = P * tmp_m;
        if (relaxation)
        {
          hP.noalias() = h * P;
          const double gamma = hP.squaredNorm() / std::max(h.squaredNorm(), 1e-300);
          secondary *= relaxation_gamma > 0 ? std::min(1.0, gamma / relaxation_gamma) : 1.0;
        }
        cmd += secondary;
      }
      for (Index i = 0; i < n_arm; ++i)
        cmd[i] = clip(cmd[i], -max_command, max_command);
      return cmd;
    }

  private:
    Model model;
    Data data;
    pinocchio::FrameIndex fid;
    Vec q0, q, v, zero, c, c_hat, y, v_r, cmd, secondary, tmp_t, tmp_f, tmp_m;
    Indices arm_q, arm_v, app_v, r, rows;
    Index n_base = 6, n_arm = 0, n_app = 0;
    bool planar = false, relaxation = false;
    int kind = 2;
    double D_c = 0, D_q = 0, threshold = 0.02, max_damping = 0.02, relaxation_gamma = 0, max_command = INFINITY,
           dt = 0.002;
    Mat H, H_bc, X, H_hat, J_g, J_gm, J_gf, J_pinv, P, h, h_pinv, hP, gram, gram_inv;
    Data::Matrix6x J;
    Eigen::LLT<Mat> llt, llt_small;

    /// control.damped_pinv: Jᵀ(JJᵀ + λ²I)⁻¹ with Chiaverini's variable damping (closed form for ≤ 2 rows;
    /// more rows, e.g. the Panda's 6-D task: λ_min by the symmetric eigensolver, the inverse by Cholesky).
    void damped_pinv(const Mat & A, Mat & out)
    {
      damped_pinv(A, out, threshold, max_damping);
    }

    void damped_pinv(const Mat & A, Mat & out, const double threshold, const double max_damping)
    {
      const Index m = A.rows();
      if (m == 0)
      {
        out.resize(A.cols(), 0);
        return;
      }
      gram.noalias() = A * A.transpose();
      double lam_min;
      if (m == 1)
        lam_min = gram(0, 0);
      else if (m == 2)
        lam_min = eig_min_2x2(gram(0, 0), gram(0, 1), gram(1, 1));
      else
        lam_min = Eigen::SelfAdjointEigenSolver<Mat>(gram, Eigen::EigenvaluesOnly).eigenvalues()[0];
      const double sigma_min = std::sqrt(std::max(lam_min, 0.0));
      double lam2 = 0.0;
      if (sigma_min < threshold)
        lam2 = max_damping * max_damping * (1.0 - (sigma_min / threshold) * (sigma_min / threshold));
      gram.diagonal().array() += lam2;
      if (m == 1)
        out = A.transpose() / gram(0, 0);
      else if (m == 2)
      {
        const double a = gram(0, 0), b = gram(0, 1), d = gram(1, 1);
        const double det = a * d - b * b;
        Eigen::Matrix2d inv;
        inv << d / det, -b / det, -b / det, a / det;
        out.noalias() = A.transpose() * inv;
      }
      else // Jᵀ (JJᵀ + λ²I)⁻¹: the inverse first, then the product, as control.damped_pinv does
      {
        llt_small.compute(gram);
        gram_inv.setIdentity(m, m);
        llt_small.solveInPlace(gram_inv);
        out.noalias() = A.transpose() * gram_inv;
      }
    }

    /// control.row_pinv: Ĥ_fm⁺ in closed form, hᵀ(h hᵀ)⁻¹ (a row: hᵀ/|h|²); (hᵀh)⁻¹hᵀ when tall.
    void row_pinv(const Mat & A, Mat & out)
    {
      const double eps = 1e-12;
      if (A.rows() == 1)
        out = A.transpose() / std::max(A.squaredNorm(), eps);
      else if (A.rows() <= A.cols())
      {
        gram.noalias() = A * A.transpose();
        gram.diagonal().array() += eps;
        llt_small.compute(gram);
        out = llt_small.solve(A).transpose();
      }
      else
      {
        gram.noalias() = A.transpose() * A;
        gram.diagonal().array() += eps;
        llt_small.compute(gram);
        out = llt_small.solve(A.transpose());
      }
    }

    /// control.suppression_pinv: Ĥ_fm⁺, exact for one joint, damped least squares for a chain.
    void suppression_pinv(const Mat & A, Mat & out)
    {
      if (A.rows() == 1)
      {
        row_pinv(A, out);
        return;
      }
      gram.noalias() = A * A.transpose();
      const double sigma_max =
        std::sqrt(std::max(Eigen::SelfAdjointEigenSolver<Mat>(gram, Eigen::EigenvaluesOnly).eigenvalues().maxCoeff(), 0.0));
      const double scale = 1e-2 * sigma_max; // control.CHAIN_DAMPING_FRACTION
      damped_pinv(A, out, scale, scale);
    }

    /// suppression_control: φ̇_m + Δt (Ĥ_fm⁺ (D_c φ̇_f − ĉ_f) − D_q φ̇_m), eq. (16)-(17).
    void suppression_control(const Vec & phidot_m, const Vec & phidot_f, Vec & out)
    {
      h = H_hat.bottomLeftCorner(n_app, n_arm);
      suppression_pinv(h, h_pinv);
      tmp_f = D_c * phidot_f - c_hat.tail(n_app);
      out.noalias() = h_pinv * tmp_f;
      out = phidot_m + dt * (out - D_q * phidot_m);
    }

    /// The smallest eigenvalue of [[a, b], [b, d]], as det / λ_max (no cancellation near singular).
    static double eig_min_2x2(double a, double b, double d)
    {
      const double lam_max = 0.5 * (a + d) + std::hypot(0.5 * (a - d), b);
      return lam_max > 0.0 ? (a * d - b * b) / lam_max : 0.0;
    }
  };

  /// spacebot.observer.ModalObserver: a Kalman filter on the modes [φ_f; φ̇_f; b], b the F/T offsets.
  class Observer
  {
  public:
    Observer() = default;

    Observer(const Spec & spec, Index n_app, Index n_ft, Index n_arm, double control_period_s)
    : n(n_app)
    , m(n_ft)
    , dt(control_period_s)
    {
      const Index N = 2 * n + m;
      F0 = mat(spec, "observer.F", N, N);
      G0 = mat(spec, "observer.G", N, n);
      Q0 = mat(spec, "observer.Q", N, N);
      H = mat(spec, "observer.H", m, N);
      R = mat(spec, "observer.R", m, m);
      P0 = mat(spec, "observer.P0", N, N);
      coupling0 = mat(spec, "observer.coupling", n, n_arm);
      k = vec(spec, "observer.stiffness", n);
      d = vec(spec, "observer.damping", n);
      qc = vec(spec, "observer.qc", n + m);
      A = Mat::Zero(N, N);
      B = Mat::Zero(N, n);
      L = Mat::Zero(N, n + m);
      aug = Mat::Zero(N + n, N + n);
      vl = Mat::Zero(2 * N, 2 * N);
      eye = Mat::Identity(N, N);
      u.resize(n);
      reset();
    }

    Mat F, G, Q, coupling;
    Vec x, u;
    bool has_c_hat_f = false;
    Vec c_hat_f;

    /// ModalObserver.reset, and the loop's observer inputs back to the trial's start.
    void reset()
    {
      F = F0;
      G = G0;
      Q = Q0;
      coupling = coupling0;
      has_c_hat_f = false;
      x = Vec::Zero(2 * n + m);
      P = P0;
      started = false;
    }

    /// ModalObserver.set_inertia: A, B, L for Ĥ_f = M, then discretise (exact ZOH, Van Loan).
    void set_inertia(const Mat & M)
    {
      const Index N = 2 * n + m;
      const Mat Minv = M.inverse();
      A.block(0, n, n, n).setIdentity();
      for (Index j = 0; j < n; ++j)
      {
        A.block(n, j, n, 1) = -(Minv.col(j) * k[j]);
        A.block(n, n + j, n, 1) = -(Minv.col(j) * d[j]);
      }
      B.middleRows(n, n) = Minv;
      L.block(n, 0, n, n) = Minv;
      L.block(2 * n, n, m, m).setIdentity();
      aug.topLeftCorner(N, N) = A;
      aug.topRightCorner(N, n) = B;
      const Mat E = (aug * dt).exp();
      F = E.topLeftCorner(N, N);
      G = E.topRightCorner(N, n);
      vl.topLeftCorner(N, N) = -A;
      vl.topRightCorner(N, N).noalias() = L * qc.asDiagonal() * L.transpose();
      vl.bottomRightCorner(N, N) = A.transpose();
      const Mat V = (vl * dt).exp();
      const Mat Qd = F * V.topRightCorner(N, N);
      Q = 0.5 * (Qd + Qd.transpose());
    }

    /// ModalObserver.update: predict over the last period (input u = −Ĥ_fm φ̈_m − ĉ_f), correct with y.
    void update(const Vec & y, const Vec * arm_accel)
    {
      bool has_u = false;
      if (arm_accel)
      {
        u.noalias() = -(coupling * *arm_accel);
        has_u = true;
      }
      if (has_c_hat_f)
      {
        if (has_u)
          u -= c_hat_f;
        else
          u = -c_hat_f;
        has_u = true;
      }
      if (started)
      {
        x = F * x;
        if (has_u)
          x += G * u;
        const Mat FP = F * P;
        P = FP * F.transpose() + Q;
      }
      started = true;
      const Vec nu = y - H * x;
      const Mat HP = H * P;
      const Mat S = HP * H.transpose() + R;
      const Mat PHt = P * H.transpose();
      const Mat gain = S.partialPivLu().solve(PHt.transpose()).transpose();
      x += gain * nu;
      const Mat IKH = eye - gain * H;
      const Mat IKHP = IKH * P;
      const Mat gR = gain * R;
      P = IKHP * IKH.transpose() + gR * gain.transpose(); // Joseph form
      P = 0.5 * (P + P.transpose()).eval();
    }

  private:
    Index n = 0, m = 0;
    double dt = 0.002;
    bool started = false;
    Mat F0, G0, Q0, H, R, P0, P, coupling0, A, B, L, aug, vl, eye;
    Vec k, d, qc;
  };

  /// The whole loop of spacebot.sim.loop.run_trial, stepping k = 0 … n_rows − 1.
  class Loop
  {
  public:
    explicit Loop(const Spec & spec)
    : Loop(spec, build_model(spec, "plant."), build_model(spec, "control."))
    {
    }

    Index n_rows = 0, nq = 0, nv = 0, n_arm = 0, n_app = 0;
    Index n_ft = 0;              // F/T readings: one per measured appendage joint
    Index k = 0;                 // the next control instant to run
    long diverged_at = -1;       // the step whose state or command was not finite, else −1
    bool profile = false;        // accumulate phase_ns[]
    double phase_ns[N_PHASES] = {0, 0, 0, 0};
    LogBuffers log;

    /// Back to the initial state (plant, estimator, step counter); the log is overwritten on the next run.
    void reset()
    {
      plant.reset();
      k = 0;
      diverged_at = -1;
      first_update = true;
      filter_state.setZero();
      if (use_observer)
        observer.reset();
      has_prev_cmd = false;
      for (double & p : phase_ns)
        p = 0;
    }

    const Vec & q() const
    {
      return plant.q;
    }

    const Vec & v() const
    {
      return plant.v;
    }

    /// Run control instants k … k_stop − 1 (or to the end, or to a divergence); returns the new k.
    Index run(Index k_stop)
    {
      if (!log.q)
        throw std::runtime_error("the log buffers are not bound");
      k_stop = std::min(k_stop, n_rows);
      while (k < k_stop && diverged_at < 0)
        step();
      return k;
    }

  private:
    Plant plant;
    Controller controller;
    Model model; // the plant's model again, for the logged kinematics
    Data data;
    pinocchio::FrameIndex fid;
    Indices arm_q, arm_v, app_q, app_v, measured;
    Vec K, D, tip_lengths, inv_k, b, a, offset, quantum, noise, xdot_des;
    std::vector<bool> noisy;
    Index noise_width = 0, n_rows_task = 0;
    double inv_dt = 500.0, dt = 0.002;
    int order = 2;
    bool feedback_true = false, first_update = true, use_observer = false, has_prev_cmd = false;
    Observer observer;
    Vec prev_cmd, prev_rate, arm_accel;
    Vec phi_m, phidot_m, phi_f, phidot_f, tau_true, phi_m_read, phidot_m_read, tau_read, phi_est, phidot_est,
      phi_meas, phidot_meas, phi_prev, r_diff, feedback, xdot_row;
    Mat filter_state;
    Eigen::Vector3d attitude, attitude_read;

    Loop(const Spec & spec, std::pair<Model, pinocchio::FrameIndex> plant_model,
         std::pair<Model, pinocchio::FrameIndex> control_model)
    : plant(spec, plant_model.first)
    , controller(spec, control_model.first, control_model.second)
    , model(plant_model.first)
    , data(plant_model.first)
    , fid(plant_model.second)
    {
      nq = model.nq;
      nv = model.nv;
      n_rows = Index(scalar(spec, "n_rows"));
      arm_q = indices(spec, "plant.arm_q");
      arm_v = indices(spec, "plant.arm_v");
      app_q = indices(spec, "plant.app_q");
      app_v = indices(spec, "plant.app_v");
      n_arm = Index(arm_q.size());
      n_app = Index(app_q.size());
      K = vec(spec, "plant.stiffness", n_app);
      D = vec(spec, "plant.damping", n_app);
      measured = indices(spec, "estimator.measured");
      n_ft = Index(measured.size());
      for (Index j : measured)
        if (j < 0 || j >= n_app)
          throw SpecError("estimator.measured: index " + std::to_string(j) + " is not an appendage joint");
      inv_k = vec(spec, "estimator.inv_stiffness", n_ft);
      order = int(scalar(spec, "estimator.order"));
      b = vec(spec, "estimator.b", order + 1);
      a = vec(spec, "estimator.a", order);
      inv_dt = scalar(spec, "estimator.inv_dt");
      dt = scalar(spec, "dt");
      feedback_true = scalar(spec, "controller.feedback_true") != 0.0;
      offset = vec(spec, "sensors.offset", 5);
      quantum = vec(spec, "sensors.quantum", 5);
      const Vec has_noise = vec(spec, "sensors.noisy", 5);
      noisy.resize(5);
      for (int i = 0; i < 5; ++i)
        noisy[size_t(i)] = has_noise[i] != 0.0;
      noise_width = 2 * n_arm + 6 + n_ft;
      noise = vec(spec, "sensors.noise", n_rows * noise_width);
      n_rows_task = Index(get(spec, "controller.task_rows").size());
      xdot_des = vec(spec, "trajectory.xdot_des_next", n_rows * n_rows_task);
      tip_lengths = vec(spec, "log.tip_lengths", n_app);
      phi_m.resize(n_arm);
      phidot_m.resize(n_arm);
      phi_f.resize(n_app);
      phidot_f.resize(n_app);
      tau_true.resize(n_ft);
      phi_m_read.resize(n_arm);
      phidot_m_read.resize(n_arm);
      tau_read.resize(n_ft);
      phi_est = Vec::Zero(n_app); // the joints no F/T sensor reads stay zero
      phidot_est = Vec::Zero(n_app);
      phi_meas.resize(n_ft);
      phidot_meas.resize(n_ft);
      phi_prev.resize(n_ft);
      r_diff.resize(n_ft);
      feedback.resize(n_app);
      xdot_row.resize(n_rows_task);
      filter_state = Mat::Zero(order, n_ft);
      use_observer = scalar(spec, "observer.on") != 0.0;
      if (use_observer)
        observer = Observer(spec, n_app, n_ft, n_arm, dt);
      prev_cmd = Vec::Zero(n_arm);
      prev_rate = Vec::Zero(n_arm);
      arm_accel = Vec::Zero(n_arm);
      reset();
    }

    /// sensors.imperfect_read for one value of channel ch: offset, the drawn noise, quantisation.
    double read(int ch, double value, double drawn) const
    {
      double x = value;
      if (offset[ch] != 0.0)
        x += offset[ch];
      if (noisy[size_t(ch)])
        x += drawn;
      if (quantum[ch] > 0.0)
        x = quantum[ch] * std::nearbyint(x / quantum[ch]); // np.round: half to even
      return x;
    }

    /// AppendageEstimator.update: eq. (19) and the low-passed backward difference, for the measured
    /// joints; the others are fed back as zero (run_trial's loop body).
    void estimate()
    {
      for (Index i = 0; i < n_ft; ++i)
        phi_meas[i] = tau_read[i] * inv_k[i]; // eq. (19)
      if (first_update)
        r_diff.setZero();
      else
        r_diff = (phi_meas - phi_prev) * inv_dt;
      first_update = false;
      phi_prev = phi_meas;
      for (Index i = 0; i < n_ft; ++i)
      {
        const double rr = r_diff[i];
        const double yy = b[0] * rr + filter_state(0, i);
        if (order == 1)
          filter_state(0, i) = b[1] * rr - a[0] * yy;
        else
        {
          filter_state(0, i) = b[1] * rr - a[0] * yy + filter_state(1, i);
          filter_state(1, i) = b[2] * rr - a[1] * yy;
        }
        phidot_meas[i] = yy;
      }
      for (Index i = 0; i < n_ft; ++i)
      {
        phi_est[measured[size_t(i)]] = phi_meas[i];
        phidot_est[measured[size_t(i)]] = phidot_meas[i];
      }
    }

    using Clock = std::chrono::steady_clock;

    void lap(Clock::time_point & t0, Phase phase)
    {
      if (!profile)
        return;
      const auto t1 = Clock::now();
      phase_ns[phase] += double(std::chrono::duration_cast<std::chrono::nanoseconds>(t1 - t0).count());
      t0 = t1;
    }

    /// One control instant of run_trial's loop body.
    void step()
    {
      auto t0 = profile ? Clock::now() : Clock::time_point();
      const Vec & q = plant.q;
      const Vec & v = plant.v;
      pinocchio::forwardKinematics(model, data, q, v);
      pinocchio::updateFramePlacement(model, data, fid);
      const Eigen::Vector3d x_e = data.oMf[fid].translation();
      const Eigen::Vector3d xdot_e =
        pinocchio::getFrameVelocity(model, data, fid, pinocchio::LOCAL_WORLD_ALIGNED).linear();
      attitude = pinocchio::rpy::matrixToRpy(data.oMi[1].rotation());
      for (Index i = 0; i < n_arm; ++i)
      {
        phi_m[i] = q[arm_q[size_t(i)]];
        phidot_m[i] = v[arm_v[size_t(i)]];
      }
      for (Index i = 0; i < n_app; ++i)
      {
        phi_f[i] = q[app_q[size_t(i)]];
        phidot_f[i] = v[app_v[size_t(i)]];
      }
      for (Index i = 0; i < n_ft; ++i) // the reaction on the base, −τ_f, about each measured joint
      {
        const Index j = measured[size_t(i)];
        tau_true[i] = K[j] * phi_f[j] + D[j] * phidot_f[j];
      }
      // the sensors, in the documented channel order (the gyro rate is drawn but not used here)
      const double * row = &noise[k * noise_width];
      for (Index i = 0; i < n_arm; ++i)
        phi_m_read[i] = read(0, phi_m[i], row[i]);
      for (Index i = 0; i < n_arm; ++i)
        phidot_m_read[i] = read(1, phidot_m[i], row[n_arm + i]);
      for (Index i = 0; i < 3; ++i)
        attitude_read[i] = read(2, attitude[i], row[2 * n_arm + i]);
      for (Index i = 0; i < n_ft; ++i)
        tau_read[i] = read(4, tau_true[i], row[2 * n_arm + 6 + i]);
      if (use_observer)
      {
        if (has_prev_cmd) // the ideal servo's φ̈_m over the period that ended now
          arm_accel = (prev_cmd - prev_rate) / dt;
        observer.update(tau_read, has_prev_cmd ? &arm_accel : nullptr);
        phi_est = observer.x.head(n_app);
        phidot_est = observer.x.segment(n_app, n_app);
      }
      else
        estimate();
      feedback = feedback_true ? phidot_f : phidot_est;
      for (Index i = 0; i < n_rows_task; ++i)
        xdot_row[i] = xdot_des[k * n_rows_task + i];
      const auto & hg = pinocchio::computeCentroidalMomentum(model, data); // the kinematics of (q, v) above
      // the log row k
      Eigen::Map<Vec>(log.q + k * nq, nq) = q;
      Eigen::Map<Vec>(log.v + k * nv, nv) = v;
      Eigen::Map<Eigen::Vector3d>(log.x_e + k * 3) = x_e;
      Eigen::Map<Eigen::Vector3d>(log.xdot_e + k * 3) = xdot_e;
      Eigen::Map<Vec>(log.phi_f_est + k * n_app, n_app) = phi_est;
      Eigen::Map<Vec>(log.phidot_f_est + k * n_app, n_app) = phidot_est;
      Eigen::Map<Vec>(log.tau_ft + k * n_ft, n_ft) = tau_read;
      Eigen::Map<Eigen::Vector3d>(log.base_attitude + k * 3) = attitude;
      Eigen::Map<Eigen::Matrix<double, 6, 1>>(log.momentum + k * 6) = hg.toVector();
      lap(t0, PHASE_SENSE);

      controller.dynamics(attitude_read, phi_m_read, phidot_m_read, feedback);
      lap(t0, PHASE_DYNAMICS);
      const Vec & cmd = controller.law(phidot_m_read, feedback, xdot_row);
      if (use_observer)
      {
        if (controller.appendage_joints() == n_app) // the rigid model has no Ĥ_fm: keep the initial one
        {
          observer.coupling = controller.H_hat_fm();
          observer.c_hat_f = controller.c_hat_f();
          observer.has_c_hat_f = true;
          observer.set_inertia(controller.H_hat_f()); // Ĥ_f follows the arm
        }
        // φ̇_m at the start of the period: the command the ideal servo reached (the first: the encoders)
        prev_rate = has_prev_cmd ? prev_cmd : phidot_m_read;
        prev_cmd = cmd;
        has_prev_cmd = true;
      }
      lap(t0, PHASE_LAW);

      Eigen::Map<Vec>(log.qdot_m_cmd + k * n_arm, n_arm) = cmd;
      double * tau_row = log.tau_m + k * n_arm;
      bool finite = cmd.allFinite() && v.allFinite();
      for (Index i = 0; finite && i < nv; ++i)
        finite = std::abs(v[i]) < 1e3; // spacebot.sim.loop.DIVERGENCE_RATE
      if (!finite)
      {
        diverged_at = long(k);
        ++k;
        return;
      }
      if (k == n_rows - 1)
      {
        for (Index i = 0; i < n_arm; ++i)
          tau_row[i] = k > 0 ? tau_row[i - n_arm] : 0.0;
        ++k;
        return;
      }
      Eigen::Map<Vec>(tau_row, n_arm) = plant.step(cmd);
      lap(t0, PHASE_PLANT);
      ++k;
    }
  };
} // namespace spacebot
