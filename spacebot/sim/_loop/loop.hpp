// The 500 Hz loop of spacebot.sim.loop, compiled: plant, sensors, estimator or observer, controllers, log.
//
// This header is the whole compiled engine. It is included by exactly one translation unit per
// target (the Python extension core.cpp, the standalone benchmark bench_main.cpp), so Pinocchio's
// header-only algorithms are instantiated once per target, with hidden visibility.
//
// Every class and function mirrors a Python function of the reference engine, named in its comment;
// the Python code is the readable reference. tests/test_compiled*.py hold whole trials of the two
// to 1e-9 and tests/test_compiled_components.py each function with its twin.
//
// Inputs come as a TrialSpec (spec.hpp): typed structs built by spacebot.sim.engine.loop_spec() (the
// models' joints, inertias and frames, the gains and the constants of spacebot.control, the filter
// coefficients, the sensor noise drawn up front from the seed, the trajectory table).
#pragma once

#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <Eigen/LU>
#include <Eigen/SVD>
#include <unsupported/Eigen/MatrixFunctions>

#include <pinocchio/multibody.hpp>
#include <pinocchio/algorithm/aba.hpp>
#include <pinocchio/algorithm/centroidal.hpp>
#include <pinocchio/algorithm/crba.hpp>
#include <pinocchio/algorithm/frames.hpp>
#include <pinocchio/algorithm/joint-configuration.hpp>
#include <pinocchio/algorithm/kinematics.hpp>
#include <pinocchio/algorithm/rnea.hpp>

#include "spec.hpp"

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

  using Indices = std::vector<Index>;
  using ConstMatRef = Eigen::Ref<const Mat>;
  using ConstVecRef = Eigen::Ref<const Vec>;

  inline pinocchio::SE3 placement(const double * p)
  {
    // 12 numbers: the rotation row by row, then the translation
    Eigen::Matrix3d R;
    R << p[0], p[1], p[2], p[3], p[4], p[5], p[6], p[7], p[8];
    return pinocchio::SE3(R, Eigen::Vector3d(p[9], p[10], p[11]));
  }

  inline pinocchio::SE3 placement_row(const Mat & rows, Index i)
  {
    double p[12];
    for (int j = 0; j < 12; ++j)
      p[j] = rows(i, j);
    return placement(p);
  }

  /// The Pinocchio model of a ModelSpec (spacebot.sim.engine.model_spec), with its end-point frame.
  inline std::pair<Model, pinocchio::FrameIndex> build_model(const ModelSpec & spec, const std::string & field)
  {
    const Index nj = Index(spec.joint_type.size());
    expect_size(field + ".joint_parent", Index(spec.joint_parent.size()), nj);
    expect_shape(field + ".joint_placement", spec.joint_placement, nj, 12);
    expect_shape(field + ".joint_axis", spec.joint_axis, nj, 3);
    expect_shape(field + ".inertia", spec.inertia, nj, 13);
    expect_size(field + ".frame_placement", spec.frame_placement.size(), 12);
    Model model;
    for (Index i = 0; i < nj; ++i)
    {
      const std::string & type = spec.joint_type[size_t(i)];
      JointModel joint;
      if (type == "JointModelFreeFlyer")
        joint = pinocchio::JointModelFreeFlyer();
      else if (type == "JointModelPlanar")
        joint = pinocchio::JointModelPlanar();
      else if (type == "JointModelRX")
        joint = pinocchio::JointModelRX();
      else if (type == "JointModelRY")
        joint = pinocchio::JointModelRY();
      else if (type == "JointModelRZ")
        joint = pinocchio::JointModelRZ();
      else if (type == "JointModelRevoluteUnaligned")
        joint = pinocchio::JointModelRevoluteUnaligned(Eigen::Vector3d(spec.joint_axis.row(i).transpose()));
      else
        throw SpecError(field + ".joint_type: the compiled loop has no joint " + type);
      const long parent = spec.joint_parent[size_t(i)];
      if (parent < 0 || parent > i)
        throw SpecError(field + ".joint_parent: joint " + std::to_string(i + 1) + " has parent " + std::to_string(parent));
      const auto jid = model.addJoint(
        pinocchio::JointIndex(parent), joint, placement_row(spec.joint_placement, i), "joint" + std::to_string(i + 1));
      const auto in = spec.inertia.row(i);
      Eigen::Matrix3d I;
      I << in[4], in[5], in[6], in[7], in[8], in[9], in[10], in[11], in[12];
      // set, not appendBodyToJoint: adding to a zero inertia would round the lever
      model.inertias[jid] = pinocchio::Inertia(in[0], Eigen::Vector3d(in[1], in[2], in[3]), I);
    }
    expect_size(field + ".armature", spec.armature.size(), model.nv);
    model.armature = spec.armature;
    model.gravity.setZero();
    if (spec.frame_parent < 0 || spec.frame_parent > nj)
      throw SpecError(field + ".frame_parent: no joint " + std::to_string(spec.frame_parent));
    const auto fid = model.addFrame(Model::Frame(
      "end_point", pinocchio::JointIndex(spec.frame_parent), 0, placement(spec.frame_placement.data()),
      pinocchio::OP_FRAME));
    return {model, fid};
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
  inline const char * const PHASE_NAMES[N_PHASES] = {"sense", "dynamics", "law", "plant"};

  /// spacebot.sim.plant.Plant: prescribed arm acceleration (ideal, lag) or the velocity loop's torque (ABA),
  /// passive joint, servo, the base's drift wrench, RK4 on the manifold.
  class Plant
  {
  public:
    Model model;
    Data data;
    Vec q, v;

    Plant(const PlantSpec & spec, double control_period_s)
    : Plant(spec, build_model(spec.model, "plant.model").first, control_period_s)
    {
    }

    Plant(const PlantSpec & spec, const Model & m, double control_period_s)
    : model(m)
    , data(m)
    , dt(control_period_s)
    {
      const Index nv = model.nv;
      expect_size("plant.q0", spec.q0.size(), model.nq);
      expect_size("plant.v0", spec.v0.size(), nv);
      q0 = spec.q0;
      v0 = spec.v0;
      arm_v = indices("plant.arm_v", spec.arm_v, nv);
      app_q = indices("plant.app_q", spec.app_q, model.nq);
      app_v = indices("plant.app_v", spec.app_v, nv);
      expect_size("plant.app_q", Index(app_q.size()), Index(app_v.size()));
      const Index n_app = Index(app_v.size());
      expect_shape("plant.stiffness", spec.stiffness, n_app, n_app);
      expect_shape("plant.damping", spec.damping, n_app, n_app);
      expect_shape("plant.flow_step", spec.flow_step, 2 * n_app, 2 * n_app);
      expect_shape("plant.flow_half_step", spec.flow_half_step, 2 * n_app, 2 * n_app);
      expect_shape("plant.flow_gain", spec.flow_gain, n_app, 2 * n_app);
      K = spec.stiffness;
      D = spec.damping;
      flow_step = spec.flow_step;
      flow_half_step = spec.flow_half_step;
      flow_step_v = flow_step.rightCols(n_app);
      flow_half_step_v = flow_half_step.rightCols(n_app);
      flow_gain = spec.flow_gain;
      for (int i = 0; i < 5; ++i)
        uk[i].resize(2 * n_app);
      for (int i = 0; i < 4; ++i)
        nk[i].resize(n_app);
      phi_s.resize(n_app);
      phidot_s.resize(n_app);
      tau_app.resize(n_app);
      n_base = Index(spec.n_base);
      if (n_base < 0 || n_base + Index(arm_v.size() + app_v.size()) != nv)
        throw SpecError("plant.n_base: the base, arm and appendage do not make up nv = " + std::to_string(nv));
      if (spec.substeps < 1)
        throw SpecError("plant.substeps must be >= 1");
      substeps = int(spec.substeps);
      lag = spec.servo.lag;
      time_constant = spec.servo.time_constant_s;
      const Index nm = Index(arm_v.size());
      expect_size("plant.servo.rate_limit_radps", spec.servo.rate_limit_radps.size(), nm);
      expect_size("plant.servo.torque_limit_nm", spec.servo.torque_limit_nm.size(), nm);
      rate_limit = spec.servo.rate_limit_radps;
      torque_limit = spec.servo.torque_limit_nm;
      torque_limited = torque_limit.array().isFinite().any();
      velocity_loop = spec.servo.velocity_loop;
      if (velocity_loop)
      {
        expect_size("plant.servo.k_p", spec.servo.k_p.size(), nm);
        expect_size("plant.servo.k_i", spec.servo.k_i.size(), nm);
      }
      k_p = spec.servo.k_p;
      k_i = spec.servo.k_i;
      expect_size("plant.base_force_n", spec.base_force_n.size(), 3);
      expect_size("plant.base_torque_nm", spec.base_torque_nm.size(), 3);
      base_force = spec.base_force_n;
      base_torque = spec.base_torque_nm;
      drift = base_force.cwiseAbs().maxCoeff() > 0.0 || base_torque.cwiseAbs().maxCoeff() > 0.0;
      if (drift && n_base != 6 && n_base != 3)
        throw SpecError("plant.base_force_n: the drift needs a free-flyer or planar root");
      wrench.resize(n_base);
      integral.resize(nm);
      for (int i = 0; i < 4; ++i)
        zk[i].resize(nm);
      zs.resize(nm);
      u.resize(nm);
      tau_full.resize(nv);
      H.resize(nv, nv);
      c.resize(nv);
      tau_m.resize(nm);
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
      integral.setZero();
    }

    /// Plant.servo_integral: the velocity loop's ∫e per arm joint [rad].
    Vec integral;

    /// Plant.base_wrench: the drift's world-frame force and torque in the base's axes (zero without drift).
    void base_wrench(const Vec & qs, Vec & out) const
    {
      out.setZero(n_base);
      if (!drift)
        return;
      if (n_base == 3) // planar: q = (x, y, cos, sin), the force in the base's axes
      {
        const double c_ = qs[2], s_ = qs[3];
        out[0] = c_ * base_force[0] + s_ * base_force[1];
        out[1] = -s_ * base_force[0] + c_ * base_force[1];
        out[2] = base_torque[2];
      }
      else
      {
        const Eigen::Matrix3d R = Eigen::Quaterniond(qs[6], qs[3], qs[4], qs[5]).toRotationMatrix();
        out.head<3>().noalias() = R.transpose() * base_force;
        out.segment<3>(3).noalias() = R.transpose() * base_torque;
      }
    }

    /// Plant.servo_torque: τ_m = sat(K_P e + K_I ∫e) and d∫e/dt = e + (τ_m − u) / K_P (back-calculation).
    void servo_torque(const Vec & vs, const Vec & z, Vec & tau, Vec & zdot)
    {
      for (Index i = 0; i < tau.size(); ++i)
      {
        const double e = cmd[i] - vs[arm_v[size_t(i)]];
        u[i] = k_p[i] * e + k_i[i] * z[i];
        tau[i] = clip(u[i], -torque_limit[i], torque_limit[i]);
        zdot[i] = e + (tau[i] - u[i]) / k_p[i];
      }
    }

    /// Plant.passive_torque: eq. (5), τ_f = −K φ_f − D φ̇_f, into tau_app.
    void passive_torque(const Vec & qs, const Vec & vs)
    {
      for (size_t i = 0; i < app_v.size(); ++i)
      {
        phi_s[Index(i)] = qs[app_q[i]];
        phidot_s[Index(i)] = vs[app_v[i]];
      }
      tau_app.noalias() = -K * phi_s;
      tau_app.noalias() -= D * phidot_s;
    }

    /// Plant.forward_dynamics: ABA (armature included) with the base's wrench and eq. (5) on the appendage.
    void forward_dynamics(const Vec & qs, const Vec & vs, const Vec & tau_m_, Vec & acc)
    {
      base_wrench(qs, wrench);
      tau_full.head(n_base) = wrench;
      for (size_t i = 0; i < arm_v.size(); ++i)
        tau_full[arm_v[i]] = tau_m_[Index(i)];
      passive_torque(qs, vs);
      for (size_t i = 0; i < app_v.size(); ++i)
        tau_full[app_v[i]] = tau_app[Index(i)];
      acc = pinocchio::aba(model, data, qs, vs, tau_full);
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
      if (torque_limited)
      {
        std::fill(saturated.begin(), saturated.end(), false);
        while (true) // a joint held at its limit can push another past it: until none is new
        {
          bool any = false;
          for (Index i = 0; i < tau.size(); ++i)
            if (!saturated[size_t(i)] && std::abs(tau[i]) > torque_limit[i])
            {
              saturated[size_t(i)] = true;
              tau_sat[i] = clip(tau[i], -torque_limit[i], torque_limit[i]);
              any = true;
            }
          if (!any)
            break;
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
        cmd[i] = clip(qdot_m_cmd[i], -rate_limit[i], rate_limit[i]);
        a_hold[i] = (cmd[i] - v[arm_v[size_t(i)]]) / dt;
      }
      if (velocity_loop)
        return step_velocity_loop();
      const double h = dt / substeps;
      tau_sum.setZero();
      for (int s = 0; s < substeps; ++s)
      {
        gather(q, v, uk[0]);
        arm_acceleration(v);
        accelerations(q, v, a_m, ak[0], tk[0]);
        remainder(ak[0], uk[0], nk[0]);
        v2 = v + 0.5 * h * ak[0];
        dq = 0.5 * h * v;
        pinocchio::integrate(model, q, dq, q2);
        stage_two(h, q2, v2);
        arm_acceleration(v2);
        accelerations(q2, v2, a_m, ak[1], tk[1]);
        remainder(ak[1], uk[1], nk[1]);
        v3 = v + 0.5 * h * ak[1];
        dq = 0.5 * h * v2;
        pinocchio::integrate(model, q, dq, q3);
        stage_three(h, q3, v3);
        arm_acceleration(v3);
        accelerations(q3, v3, a_m, ak[2], tk[2]);
        remainder(ak[2], uk[2], nk[2]);
        v4 = v + h * ak[2];
        dq = h * v3;
        pinocchio::integrate(model, q, dq, q4);
        stage_four(h, q4, v4);
        arm_acceleration(v4);
        accelerations(q4, v4, a_m, ak[3], tk[3]);
        remainder(ak[3], uk[3], nk[3]);
        dq = h / 6.0 * (v + 2.0 * v2 + 2.0 * v3 + v4);
        pinocchio::integrate(model, q, dq, q2);
        q = q2;
        v = v + h / 6.0 * (ak[0] + 2.0 * ak[1] + 2.0 * ak[2] + ak[3]);
        stage_end(h, q, v);
        tau_sum += (tk[0] + 2.0 * tk[1] + 2.0 * tk[2] + tk[3]) / 6.0;
      }
      tau_m = tau_sum / double(substeps);
      return tau_m;
    }

    Index n_arm() const
    {
      return Index(arm_v.size());
    }

    /// Plant._step_velocity_loop: RK4 on (q, v, ∫e) with the velocity loop's torques and ABA.
    const Vec & step_velocity_loop()
    {
      const double h = dt / substeps;
      tau_sum.setZero();
      for (int s = 0; s < substeps; ++s)
      {
        gather(q, v, uk[0]);
        servo_torque(v, integral, tk[0], zk[0]);
        forward_dynamics(q, v, tk[0], ak[0]);
        remainder(ak[0], uk[0], nk[0]);
        v2 = v + 0.5 * h * ak[0];
        dq = 0.5 * h * v;
        pinocchio::integrate(model, q, dq, q2);
        stage_two(h, q2, v2);
        zs = integral + 0.5 * h * zk[0];
        servo_torque(v2, zs, tk[1], zk[1]);
        forward_dynamics(q2, v2, tk[1], ak[1]);
        remainder(ak[1], uk[1], nk[1]);
        v3 = v + 0.5 * h * ak[1];
        dq = 0.5 * h * v2;
        pinocchio::integrate(model, q, dq, q3);
        stage_three(h, q3, v3);
        zs = integral + 0.5 * h * zk[1];
        servo_torque(v3, zs, tk[2], zk[2]);
        forward_dynamics(q3, v3, tk[2], ak[2]);
        remainder(ak[2], uk[2], nk[2]);
        v4 = v + h * ak[2];
        dq = h * v3;
        pinocchio::integrate(model, q, dq, q4);
        stage_four(h, q4, v4);
        zs = integral + h * zk[2];
        servo_torque(v4, zs, tk[3], zk[3]);
        forward_dynamics(q4, v4, tk[3], ak[3]);
        remainder(ak[3], uk[3], nk[3]);
        dq = h / 6.0 * (v + 2.0 * (v2 + v3) + v4);
        pinocchio::integrate(model, q, dq, q2);
        q = q2;
        v = v + h / 6.0 * (ak[0] + 2.0 * (ak[1] + ak[2]) + ak[3]);
        stage_end(h, q, v);
        integral = integral + h / 6.0 * (zk[0] + 2.0 * (zk[1] + zk[2]) + zk[3]);
        tau_sum += (tk[0] + 2.0 * (tk[1] + tk[2]) + tk[3]) / 6.0;
      }
      tau_m = tau_sum / double(substeps);
      return tau_m;
    }

  private:
    Vec q0, v0;
    Mat K, D;
    // plant.LinearFlow: the chain's linear part, integrated exactly (Lawson's RK4); uk: the stage states
    // (φ_f, φ̇_f) u_1 … u_4 and u_n's copy, nk: the stages' remainders a_f + M_c⁻¹ (K φ_f + D φ̇_f)
    Mat flow_step, flow_half_step, flow_step_v, flow_half_step_v, flow_gain;
    Vec uk[5], nk[4], phi_s, phidot_s, tau_app;

    /// Plant._gather: u = (φ_f, φ̇_f) of (qs, vs).
    void gather(const Vec & qs, const Vec & vs, Vec & u) const
    {
      const Index n = Index(app_v.size());
      for (Index i = 0; i < n; ++i)
      {
        u[i] = qs[app_q[size_t(i)]];
        u[n + i] = vs[app_v[size_t(i)]];
      }
    }

    /// Plant._scatter: write u = (φ_f, φ̇_f) into (qs, vs).
    void scatter(const Vec & u, Vec & qs, Vec & vs) const
    {
      const Index n = Index(app_v.size());
      for (Index i = 0; i < n; ++i)
      {
        qs[app_q[size_t(i)]] = u[i];
        vs[app_v[size_t(i)]] = u[n + i];
      }
    }

    /// LinearFlow.remainder: the part of φ̈_f that the linear flow leaves, a_f + M_c⁻¹ (K φ_f + D φ̇_f).
    void remainder(const Vec & acc, const Vec & u, Vec & out) const
    {
      out.noalias() = flow_gain * u;
      for (Index i = 0; i < out.size(); ++i)
        out[i] += acc[app_v[size_t(i)]];
    }

    /// The stages of Plant._lawson_stage: u_2 = E½ (u_n + h/2 [0; n_1]), u_3 = E½ u_n + h/2 [0; n_2],
    /// u_4 = E u_n + h E½ [0; n_3], u_n+1 = E u_n + h/6 (E [0; n_1] + 2 E½ [0; n_2 + n_3] + [0; n_4]).
    void stage_two(double h, Vec & qs, Vec & vs)
    {
      uk[1].noalias() = flow_half_step * uk[0];
      uk[1].noalias() += (0.5 * h) * (flow_half_step_v * nk[0]);
      scatter(uk[1], qs, vs);
    }

    void stage_three(double h, Vec & qs, Vec & vs)
    {
      const Index n = Index(app_v.size());
      uk[2].noalias() = flow_half_step * uk[0];
      uk[2].tail(n) += (0.5 * h) * nk[1];
      scatter(uk[2], qs, vs);
    }

    void stage_four(double h, Vec & qs, Vec & vs)
    {
      uk[3].noalias() = flow_step * uk[0];
      uk[3].noalias() += h * (flow_half_step_v * nk[2]);
      scatter(uk[3], qs, vs);
    }

    void stage_end(double h, Vec & qs, Vec & vs)
    {
      const Index n = Index(app_v.size());
      uk[4].noalias() = flow_step * uk[0];
      uk[4].noalias() += (h / 6.0) * (flow_step_v * nk[0]);
      nk[1] += nk[2];
      uk[4].noalias() += (h / 3.0) * (flow_half_step_v * nk[1]);
      uk[4].tail(n) += (h / 6.0) * nk[3];
      scatter(uk[4], qs, vs);
    }
    Indices arm_v, app_q, app_v;
    Index n_base = 0;
    double dt = 0, time_constant = 0;
    Vec rate_limit, torque_limit; // per arm joint
    bool torque_limited = false;
    int substeps = 1;
    bool lag = false, velocity_loop = false, drift = false;
    Vec k_p, k_i, base_force, base_torque, wrench, zk[4], zs, u, tau_full;
    Mat H;
    Vec c, tau_m, tau_sat;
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
      if (drift)
      {
        base_wrench(qs, wrench);
        rhs.head(n_base) = wrench;
      }
      passive_torque(qs, vs); // eq. (5)
      for (size_t i = 0; i < app_v.size(); ++i)
        rhs[Index(n_base + Index(i))] = tau_app[Index(i)];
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

  /// The laws of spacebot.control (eq. 17, 18, 25, reaction null space) and their pseudo-inverses, on the model's blocks.
  class Laws
  {
  public:
    enum Kind : int
    {
      RIGID,
      SUPPRESSION,
      SIMULTANEOUS,
      REACTIONLESS
    };

    Kind kind = SIMULTANEOUS;

    Laws() = default;

    Laws(const LawSpec & spec, double control_period_s)
    : gains(spec)
    , dt(control_period_s)
    {
      if (spec.kind == "rigid")
        kind = RIGID;
      else if (spec.kind == "suppression")
        kind = SUPPRESSION;
      else if (spec.kind == "simultaneous")
        kind = SIMULTANEOUS;
      else if (spec.kind == "reactionless")
        kind = REACTIONLESS;
      else
        throw SpecError(
          "control.law.kind: '" + spec.kind + "' is none of rigid, suppression, simultaneous, reactionless");
    }

    /// control.damped_pinv: Jᵀ(JJᵀ + λ²I)⁻¹ with Chiaverini's variable damping (closed form for ≤ 2 rows;
    /// more rows, e.g. the Panda's 6-D task: λ_min by the symmetric eigensolver, the inverse by Cholesky).
    void damped_pinv(const ConstMatRef & A, double threshold, double max_damping, Mat & out)
    {
      const Index m = A.rows();
      if (m == 0)
      {
        out.setZero(A.cols(), 0);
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

    /// control.row_pinv: a full-rank matrix's pseudo-inverse in closed form, hᵀ(h hᵀ)⁻¹ (a row: hᵀ/|h|²);
    /// (hᵀh)⁻¹hᵀ when tall; regularised by row_pinv_eps.
    void row_pinv(const ConstMatRef & A, Mat & out)
    {
      const double eps = gains.row_pinv_eps;
      if (A.rows() == 1)
        out = A.transpose() / std::max(A.squaredNorm(), eps);
      else if (A.rows() <= A.cols())
      {
        gram.noalias() = A * A.transpose();
        gram.diagonal().array() += eps;
        llt_small.compute(gram);
        out = llt_small.solve(Mat(A)).transpose();
      }
      else
      {
        gram.noalias() = A.transpose() * A;
        gram.diagonal().array() += eps;
        llt_small.compute(gram);
        out = llt_small.solve(Mat(A.transpose()));
      }
    }

    /// control.suppression_pinv: Ĥ_fm⁺, exact for one joint, damped least squares for a chain.
    void suppression_pinv(const ConstMatRef & A, Mat & out)
    {
      if (A.rows() == 1)
      {
        row_pinv(A, out);
        return;
      }
      const double scale = gains.chain_damping_fraction * sigma_max(A);
      damped_pinv(A, scale, scale, out);
    }

    /// The largest singular value of A: |A| for a row, else the square root of A Aᵀ's largest eigenvalue.
    double sigma_max(const ConstMatRef & A)
    {
      if (A.rows() == 1)
        return A.norm();
      gram.noalias() = A * A.transpose();
      return std::sqrt(
        std::max(Eigen::SelfAdjointEigenSolver<Mat>(gram, Eigen::EigenvaluesOnly).eigenvalues().maxCoeff(), 0.0));
    }

    /// control.rigid_control, eq. (25): φ̇_m^d = J_gm⁺ ẋ_e^d.
    const Vec & rigid(const ConstMatRef & J_gm, const ConstVecRef & xdot_des)
    {
      damped_pinv(J_gm, gains.singular_value_threshold, gains.max_damping, J_pinv);
      cmd.noalias() = J_pinv * xdot_des;
      return cmd;
    }

    /// control.suppression_control, eq. (16)-(17): φ̇_m + Δt (Ĥ_fm⁺ (D_c φ̇_f − ĉ_f) − D_q φ̇_m).
    const Vec & suppression(
      const ConstMatRef & H_hat_fm, const ConstVecRef & c_hat_f, const ConstVecRef & phidot_m,
      const ConstVecRef & phidot_f)
    {
      suppression_rates(H_hat_fm, c_hat_f, phidot_m, phidot_f, cmd, gains.D_c);
      return cmd;
    }

    /// control.authority_acceleration: φ̈_a = k_a w(γ) ∇γ / |∇γ|, w(γ) = clamp(1 − γ/γ_0, 0, 1)²
    /// (zero where |∇γ| < authority_gradient_floor).
    const Vec & authority(double gamma, const ConstVecRef & grad_gamma)
    {
      const double norm = grad_gamma.norm();
      if (norm < gains.authority_gradient_floor)
      {
        phiddot_a.setZero(grad_gamma.size());
        return phiddot_a;
      }
      const double w = clip(1.0 - gamma / gains.authority_gamma, 0.0, 1.0);
      phiddot_a = (gains.authority_gain_radps2 * (w * w) / norm) * grad_gamma;
      return phiddot_a;
    }

    /// control.authority_damper, added to cmd: where γ < γ_0 and ∇γᵀ cmd is below −(γ − γ_s)/τ by s > 0,
    /// cmd += n s / |n|², n = P ∇γ, unless that takes cmd's rate along n / |n| above authority_damper_max_radps
    /// (0: none): then up to it; nothing where |n| < authority_gradient_floor or grad_gamma is empty.
    /// P: task_rates()'s projector.
    void authority_damper(double gamma, const ConstVecRef & grad_gamma)
    {
      const double limit = gains.authority_damper_max_radps;
      if (grad_gamma.size() == 0 || limit <= 0.0 || gamma >= gains.authority_gamma)
        return;
      const double shortfall =
        -(gamma - gains.authority_gamma_floor) / gains.authority_damper_time_s - grad_gamma.dot(cmd);
      damper.noalias() = P * grad_gamma;
      const double n2 = damper.squaredNorm();
      const double floor = gains.authority_gradient_floor;
      if (shortfall <= 0.0 || n2 < floor * floor)
        return;
      const double norm = std::sqrt(n2);
      const double along = damper.dot(cmd) / norm;                       // the rate along n / |n| now
      const double target = std::min(along + shortfall / norm, limit); // what meets the bound, at most the limit
      if (target <= along)
        return;
      cmd.noalias() += ((target - along) / norm) * damper;
    }

    /// The spec's null_space is authority (control.Controller.authority feeds simultaneous()).
    bool authority_on() const
    {
      return gains.authority;
    }

    double gamma_gradient_step() const
    {
      return gains.gamma_gradient_step;
    }

    long authority_update_steps() const
    {
      return gains.authority_update_steps;
    }

    /// control.authority_gate: clamp(r / r_0 − 1, 0, 1)², 1 for r_0 = 0.
    double authority_gate(double rms) const
    {
      const double r0 = gains.authority_gate_radps;
      if (r0 <= 0.0)
        return 1.0;
      const double x = std::min(std::max(rms / r0 - 1.0, 0.0), 1.0);
      return x * x;
    }

    /// Controller.vibration_rms's α = min(1, Δt / authority_gate_time_s).
    double authority_gate_alpha() const
    {
      return std::min(1.0, dt / gains.authority_gate_time_s);
    }

    /// control.bandwidth_limited_gain: min(D_c, 2π f_s λ_min(Ĥ_f) / γ) (D_c where γ ≤ 0 or f_s is infinite).
    double bandwidth_limited_gain(const ConstMatRef & H_hat_f, double gamma) const
    {
      const double limit = 6.283185307179586 * gains.authority_bandwidth_hz; // 2π, as Python's 2.0 * math.pi
      if (!std::isfinite(limit) || gamma <= 0.0)
        return gains.D_c;
      const double H_f = H_hat_f.rows() == 1
                           ? H_hat_f(0, 0)
                           : Eigen::SelfAdjointEigenSolver<Mat>(H_hat_f, Eigen::EigenvaluesOnly).eigenvalues()[0];
      return std::min(gains.D_c, limit * H_f / gamma);
    }

    /// The end-point task of eq. (18) and of the reactionless law: cmd = J_gm⁺ (ẋ_e^d − J_gf φ̇_f), eq. (12)
    /// with the desired velocity, and the task's null-space projector P = I − J_gm⁺ J_gm.
    void task_rates(
      const ConstMatRef & J_gm, const ConstMatRef & J_gf, const ConstVecRef & phidot_f, const ConstVecRef & xdot_des)
    {
      const Index n_arm = J_gm.cols();
      damped_pinv(J_gm, gains.singular_value_threshold, gains.max_damping, J_pinv);
      P.setIdentity(n_arm, n_arm);
      P.noalias() -= J_pinv * J_gm;
      tmp_t = xdot_des;
      tmp_t.noalias() -= J_gf * phidot_f;
      cmd.noalias() = J_pinv * tmp_t;
    }

    /// control.simultaneous_control, eq. (18): the task first, eq. (17) in its null space
    /// (scaled by min(1, γ / relaxation_gamma) with the relaxation, γ = |Ĥ_fm P|² / |Ĥ_fm|²);
    /// a non-empty phiddot_a (the authority term) is added to eq. (16)'s φ̈_m^d inside the null space.
    /// With the authority null space and a non-empty H_hat_f, eq. (16)'s D_c is bandwidth_limited_gain;
    /// a non-empty grad_gamma (the authority term's ∇γ) adds authority_damper().
    const Vec & simultaneous(
      const ConstMatRef & J_gm, const ConstMatRef & J_gf, const ConstMatRef & H_hat_fm, const ConstVecRef & c_hat_f,
      const ConstVecRef & phidot_m, const ConstVecRef & phidot_f, const ConstVecRef & xdot_des,
      const ConstVecRef & phiddot_extra, const ConstMatRef & H_hat_f, const ConstVecRef & grad_gamma)
    {
      task_rates(J_gm, J_gf, phidot_f, xdot_des); // eq. (12) with the desired velocity
      const bool limited = gains.authority && std::isfinite(gains.authority_bandwidth_hz) && H_hat_f.size() > 0;
      const bool relaxed = gains.relaxation && gains.relaxation_gamma > 0.0;
      const bool damped = grad_gamma.size() > 0 && gains.authority_damper_max_radps > 0.0;
      double gamma = 0.0;
      if (limited || relaxed || damped)
      {
        hP.noalias() = H_hat_fm * P;
        const double h2 = H_hat_fm.squaredNorm();
        gamma = h2 > 0.0 ? hP.squaredNorm() / h2 : 0.0;
      }
      const double D_c = limited ? bandwidth_limited_gain(H_hat_f, gamma) : gains.D_c;
      suppression_rates(H_hat_fm, c_hat_f, phidot_m, phidot_f, tmp_m, D_c);
      if (phiddot_extra.size() > 0)
        tmp_m += dt * phiddot_extra;
      secondary.noalias() = P * tmp_m;
      if (relaxed)
        secondary *= std::min(1.0, gamma / gains.relaxation_gamma);
      cmd += secondary;
      if (damped)
        authority_damper(gamma, grad_gamma);
      return cmd;
    }

    /// control.reactionless_control: while moving, the coupling momentum Ĥ_fm φ̇_m held at h_d = 0 in the
    /// task's null space P = I − J_gm⁺ J_gm: φ̇_m^d = J_gm⁺ r + P (Ĥ_fm P)⁺ (h_d − Ĥ_fm J_gm⁺ r),
    /// r = ẋ_e^d − J_gf φ̇_f, (Ĥ_fm P)⁺ damped below γ = relaxation_gamma (threshold and damping
    /// sqrt(relaxation_gamma) σ_max(Ĥ_fm)); after the move, eq. (18): simultaneous() with the authority term
    /// phiddot_a (empty: none) and H_hat_f (empty: D_c as set).
    const Vec & reactionless(
      const ConstMatRef & J_gm, const ConstMatRef & J_gf, const ConstMatRef & H_hat_fm, const ConstVecRef & c_hat_f,
      const ConstVecRef & phidot_m, const ConstVecRef & phidot_f, const ConstVecRef & xdot_des, bool moving,
      const ConstVecRef & phiddot_extra, const ConstMatRef & H_hat_f)
    {
      if (!moving) // the suppression phase, without the damper (control.reactionless_control says why)
        return simultaneous(J_gm, J_gf, H_hat_fm, c_hat_f, phidot_m, phidot_f, xdot_des, phiddot_extra, H_hat_f, none);
      h_des.setZero(H_hat_fm.rows());
      task_rates(J_gm, J_gf, phidot_f, xdot_des); // eq. (12) with the desired velocity
      h_des.noalias() -= H_hat_fm * cmd; // what the null space must supply
      hP.noalias() = H_hat_fm * P;
      const double scale = std::sqrt(gains.relaxation_gamma) * sigma_max(H_hat_fm);
      damped_pinv(hP, scale, scale, h_pinv);
      tmp_m.noalias() = h_pinv * h_des;
      cmd.noalias() += P * tmp_m;
      return cmd;
    }

    /// Controller.law: the configured law, each rate clipped to ±max_command_radps; moving: the
    /// phase of the reactionless law (ControlInput.moving), ignored by the others.
    const Vec & command(
      const ConstMatRef & J_gm, const ConstMatRef & J_gf, const ConstMatRef & H_hat_fm, const ConstVecRef & c_hat_f,
      const ConstVecRef & phidot_m, const ConstVecRef & phidot_f, const ConstVecRef & xdot_des,
      const ConstVecRef & phiddot_extra, const ConstMatRef & H_hat_f, const ConstVecRef & grad_gamma,
      bool moving = true)
    {
      if (kind == RIGID)
        rigid(J_gm, xdot_des);
      else if (kind == SUPPRESSION)
        suppression(H_hat_fm, c_hat_f, phidot_m, phidot_f);
      else if (kind == REACTIONLESS)
        reactionless(J_gm, J_gf, H_hat_fm, c_hat_f, phidot_m, phidot_f, xdot_des, moving, phiddot_extra, H_hat_f);
      else
        simultaneous(J_gm, J_gf, H_hat_fm, c_hat_f, phidot_m, phidot_f, xdot_des, phiddot_extra, H_hat_f, grad_gamma);
      for (Index i = 0; i < cmd.size(); ++i)
        cmd[i] = clip(cmd[i], -gains.max_command_radps, gains.max_command_radps);
      return cmd;
    }

  private:
    LawSpec gains;
    double dt = 0;
    Vec cmd, secondary, tmp_t, tmp_f, tmp_m, phiddot_a, h_des, damper, none; // none: stays empty
    Mat J_pinv, P, h_pinv, hP, gram, gram_inv;
    Eigen::LLT<Mat> llt_small;

    void suppression_rates(
      const ConstMatRef & H_hat_fm, const ConstVecRef & c_hat_f, const ConstVecRef & phidot_m,
      const ConstVecRef & phidot_f, Vec & out, double D_c)
    {
      suppression_pinv(H_hat_fm, h_pinv);
      tmp_f = D_c * phidot_f - c_hat_f; // eq. (16)
      out.noalias() = h_pinv * tmp_f;
      out = phidot_m + dt * (out - gains.D_q * phidot_m); // eq. (17)
    }

    /// The smallest eigenvalue of [[a, b], [b, d]], as det / λ_max (no cancellation near singular).
    static double eig_min_2x2(double a, double b, double d)
    {
      const double lam_max = 0.5 * (a + d) + std::hypot(0.5 * (a - d), b);
      return lam_max > 0.0 ? (a * d - b * b) / lam_max : 0.0;
    }
  };

  /// spacebot.control.Controller: the controller's own model evaluated at the measured state, and the law.
  class Controller
  {
  public:
    Laws laws;

    Controller(const ControlSpec & spec, double control_period_s)
    : Controller(spec, build_model(spec.model, "control.model"), control_period_s)
    {
    }

    /// The model state (q, v) of the last model_state() or set_state(); v's base part after coupled_dynamics().
    const Vec & q() const
    {
      return q_;
    }
    const Vec & v() const
    {
      return v_;
    }

    /// Controller.model_state: the readings written into the model's (q, v), φ_f = 0 (eq. 20-21).
    void model_state(const Eigen::Vector3d & attitude, const Vec & phi_m, const Vec & phidot_m, const Vec & phidot_f)
    {
      q_ = q0;
      if (planar)
      {
        q_[2] = std::cos(attitude[2]);
        q_[3] = std::sin(attitude[2]);
      }
      else
      {
        const Eigen::Matrix3d R = pinocchio::rpy::rpyToMatrix(attitude[0], attitude[1], attitude[2]);
        q_.segment<4>(3) = Eigen::Quaterniond(R).coeffs();
      }
      for (Index i = 0; i < n_arm; ++i)
      {
        q_[arm_q[size_t(i)]] = phi_m[i];
        v_[arm_v[size_t(i)]] = phidot_m[i];
      }
      for (Index i = 0; i < n_app; ++i)
        v_[app_v[size_t(i)]] = phidot_f[i];
    }

    /// The model state set directly (for the component tests).
    void set_state(const Vec & q, const Vec & v)
    {
      expect_size("q", q.size(), model.nq);
      expect_size("v", v.size(), model.nv);
      q_ = q;
      v_ = v;
    }

    /// dynamics.coupled_dynamics at the model state: eq. (6)-(11). With zero_momentum, v's base part is
    /// first set from the upper row of eq. (4), v_b = −H_b⁻¹ H_bc φ̇.
    void coupled_dynamics(bool zero_momentum)
    {
      pinocchio::crba(model, data, q_);
      H = data.M;
      H.triangularView<Eigen::StrictlyLower>() = H.transpose();
      const Index nr = Index(r.size());
      for (Index j = 0; j < nr; ++j)
        H_bc.col(j) = H.col(r[size_t(j)]).head(n_base); // eq. (9)
      llt.compute(H.topLeftCorner(n_base, n_base));
      X = llt.solve(H_bc);
      if (zero_momentum)
      {
        for (Index j = 0; j < nr; ++j)
          v_r[j] = v_[r[size_t(j)]];
        v_.head(n_base).noalias() = -X * v_r;
      }
      pinocchio::rnea(model, data, q_, v_, zero);
      c = data.tau;
      pinocchio::computeFrameJacobian(model, data, q_, fid, pinocchio::LOCAL_WORLD_ALIGNED, J);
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

    /// Controller.end_point: x̂_e, the model's end point (φ_f = 0, eq. 20-21) with its base at (position, rpy)
    /// and the arm at phi_m, world axes: forward kinematics into the controller's third data.
    Eigen::Vector3d end_point(const Eigen::Vector3d & position, const Eigen::Vector3d & rpy, const Vec & phi_m)
    {
      if (planar)
      {
        fq[0] = position[0];
        fq[1] = position[1];
        fq[2] = std::cos(rpy[2]);
        fq[3] = std::sin(rpy[2]);
      }
      else
      {
        fq.head<3>() = position;
        const Eigen::Matrix3d R = pinocchio::rpy::rpyToMatrix(rpy[0], rpy[1], rpy[2]);
        fq.segment<4>(3) = Eigen::Quaterniond(R).coeffs();
      }
      for (Index i = 0; i < n_arm; ++i)
        fq[arm_q[size_t(i)]] = phi_m[i];
      pinocchio::forwardKinematics(model, fdata, fq);
      pinocchio::updateFramePlacement(model, fdata, fid);
      return fdata.oMf[fid].translation();
    }

    /// Controller.dynamics: the model state of the readings, then eq. (6)-(11) with zero momentum.
    void dynamics(const Eigen::Vector3d & attitude, const Vec & phi_m, const Vec & phidot_m, const Vec & phidot_f)
    {
      model_state(attitude, phi_m, phidot_m, phidot_f);
      coupled_dynamics(true);
    }

    /// Controller.law after dynamics(): φ̇_m^d of the configured law over the task rows, clipped; eq. (16)-(17)
    /// on Controller.reference_rate (the previous command with rate_from_command, else the measured rate);
    /// moving: ControlInput.moving, the reactionless law's phase.
    const Vec & law(const Vec & phidot_m, const Vec & phidot_f, const Vec & xdot_des, bool moving = true)
    {
      const Index nt = Index(rows.size());
      for (Index i = 0; i < nt; ++i)
      {
        J_gm.row(i) = J_g.row(rows[size_t(i)]).head(n_arm);
        J_gf.row(i) = J_g.row(rows[size_t(i)]).tail(n_app);
      }
      const Vec & ref = (rate_from_command && has_last_cmd) ? last_cmd : phidot_m;
      double gate = 0.0;
      if (laws.kind != Laws::RIGID && laws.authority_on()) // Controller.vibration_rms, then control.authority_gate
      {
        vibration_ms += laws.authority_gate_alpha() * (phidot_f.head(n_app).squaredNorm() - vibration_ms);
        gate = laws.authority_gate(std::sqrt(std::max(vibration_ms, 0.0)));
      }
      // the authority term of eq. (18): the simultaneous law's, and the reactionless law's after the move
      const bool eq18 = laws.kind == Laws::SIMULTANEOUS || (laws.kind == Laws::REACTIONLESS && !moving);
      if (eq18 && laws.authority_on())
      {
        // Controller.held_authority: evaluated at the first step and every authority_update_steps after it
        if (authority_age < 0 || authority_age >= laws.authority_update_steps())
        {
          authority_gradient();
          held = laws.authority(gamma_of(H_hat_fm(), J_gm), grad_gamma);
          authority_age = 0;
        }
        ++authority_age;
        extra = gate * held;
      }
      else
        extra.resize(0);
      // the damper reads the held ∇γ (Laws::command gives it to eq. 18 of the simultaneous law only)
      const Vec & cmd = laws.command(
        J_gm, J_gf, H_hat_fm(), c_hat_f(), ref, phidot_f, xdot_des, extra, H_hat_f(),
        extra.size() > 0 ? grad_gamma : no_gradient, moving);
      last_cmd = cmd;
      has_last_cmd = true;
      return cmd;
    }

    /// dynamics.null_space_gamma with the exact projector of the task rows J_t: |Ĥ_fm P|² / |Ĥ_fm|²,
    /// P = I − J_t⁺ J_t, J_t⁺ by the SVD with numpy.linalg.pinv's cutoff 1e-15 σ_max.
    double gamma_of(const ConstMatRef & H_fm, const ConstMatRef & J_t)
    {
      const Index n = J_t.cols();
      Eigen::JacobiSVD<Mat> svd(J_t, Eigen::ComputeThinU | Eigen::ComputeThinV);
      const Vec & sigma = svd.singularValues();
      const double cutoff = sigma.size() > 0 ? 1e-15 * sigma[0] : 0.0;
      sigma_inv.resize(sigma.size());
      for (Index i = 0; i < sigma.size(); ++i)
        sigma_inv[i] = sigma[i] > cutoff ? 1.0 / sigma[i] : 0.0;
      P_exact.setIdentity(n, n);
      P_exact.noalias() -= svd.matrixV() * sigma_inv.asDiagonal() * svd.matrixU().transpose() * J_t;
      hP_exact.noalias() = H_fm * P_exact;
      const double h2 = H_fm.squaredNorm();
      return h2 > 0.0 ? hP_exact.squaredNorm() / h2 : 0.0;
    }

    /// dynamics.null_space_authority at a configuration qs, evaluated into the gradient's own data (v = 0:
    /// eq. 7's Ĥ_fm and eq. 10's J_g over the task rows; the controller's blocks stay as they are).
    double authority_at(const Vec & qs)
    {
      pinocchio::crba(model, gdata, qs);
      gH = gdata.M;
      gH.triangularView<Eigen::StrictlyLower>() = gH.transpose();
      const Index nr = Index(r.size());
      for (Index j = 0; j < nr; ++j)
        gH_bc.col(j) = gH.col(r[size_t(j)]).head(n_base);
      gllt.compute(gH.topLeftCorner(n_base, n_base));
      gX = gllt.solve(gH_bc);
      for (Index i = 0; i < nr; ++i)
        for (Index j = 0; j < nr; ++j)
          gH_hat(i, j) = gH(r[size_t(i)], r[size_t(j)]);
      gH_hat.noalias() -= gH_bc.transpose() * gX; // eq. (7)
      gH_hat = 0.5 * (gH_hat + gH_hat.transpose()).eval();
      gJ.setZero();
      pinocchio::computeFrameJacobian(model, gdata, qs, fid, pinocchio::LOCAL_WORLD_ALIGNED, gJ);
      for (Index j = 0; j < nr; ++j)
        gJ_g.col(j) = gJ.col(r[size_t(j)]);
      gJ_g.noalias() -= gJ.leftCols(n_base) * gX; // eq. (10)
      for (Index i = 0; i < Index(rows.size()); ++i)
        gJ_t.row(i) = gJ_g.row(rows[size_t(i)]).head(n_arm);
      return gamma_of(gH_hat.bottomLeftCorner(n_app, n_arm), gJ_t);
    }

    /// dynamics.null_space_gamma_gradient at the model state: central differences over the arm joints,
    /// each configuration stepped on the manifold (pinocchio::integrate), step gamma_gradient_step.
    const Vec & authority_gradient()
    {
      const double h = laws.gamma_gradient_step();
      gdq.setZero(model.nv);
      for (Index i = 0; i < n_arm; ++i)
      {
        gdq[arm_v[size_t(i)]] = h;
        pinocchio::integrate(model, q_, gdq, gq);
        const double plus = authority_at(gq);
        gdq[arm_v[size_t(i)]] = -h;
        pinocchio::integrate(model, q_, gdq, gq);
        const double minus = authority_at(gq);
        gdq[arm_v[size_t(i)]] = 0.0;
        grad_gamma[i] = (plus - minus) / (2.0 * h);
      }
      return grad_gamma;
    }

    /// Controller.reset: forget the previous command.
    void reset()
    {
      has_last_cmd = false;
      authority_age = -1;
      vibration_ms = 0.0;
    }

    /// Blocks of the last coupled_dynamics() (CoupledDynamics): Ĥ, ĉ, J_g and Ĥ_fm, Ĥ_f, ĉ_f of eq. (13).
    const Mat & H_hat_() const
    {
      return H_hat;
    }
    const Vec & c_hat_() const
    {
      return c_hat;
    }
    const Mat & J_g_() const
    {
      return J_g;
    }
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
    Index arm_joints() const
    {
      return n_arm;
    }

  private:
    Model model;
    Data data, gdata, fdata; // fdata: end_point()'s
    pinocchio::FrameIndex fid;
    // workspace of authority_gradient() and gamma_of()
    Vec gq, gdq, grad_gamma, sigma_inv, extra, held, no_gradient;
    double vibration_ms = 0.0; // Controller.vibration_ms: the authority gate's running mean square of φ̇_f
    Mat gH, gH_bc, gX, gH_hat, gJ_g, gJ_t, P_exact, hP_exact;
    Data::Matrix6x gJ;
    Eigen::LLT<Mat> gllt;
    Vec q0, q_, v_, zero, c, c_hat, y, v_r, fq;
    Indices arm_q, arm_v, app_v, r, rows;
    Index n_base = 0, n_arm = 0, n_app = 0;
    bool planar = false, rate_from_command = false, has_last_cmd = false;
    long authority_age = -1; // periods since the authority term was evaluated (-1: never)
    Vec last_cmd;
    Mat H, H_bc, X, H_hat, J_g, J_gm, J_gf;
    Data::Matrix6x J;
    Eigen::LLT<Mat> llt;

    Controller(const ControlSpec & spec, std::pair<Model, pinocchio::FrameIndex> m, double control_period_s)
    : laws(spec.law, control_period_s)
    , model(m.first)
    , data(m.first)
    , gdata(m.first)
    , fdata(m.first)
    , fid(m.second)
    {
      const Index nv = model.nv;
      expect_size("control.q0", spec.q0.size(), model.nq);
      q0 = spec.q0;
      fq = q0;
      arm_q = indices("control.arm_q", spec.arm_q, model.nq);
      arm_v = indices("control.arm_v", spec.arm_v, nv);
      app_v = indices("control.app_v", spec.app_v, nv);
      expect_size("control.arm_q", Index(arm_q.size()), Index(arm_v.size()));
      planar = spec.planar;
      rate_from_command = spec.rate_from_command;
      if (planar ? model.nq < 4 : model.nq < 7)
        throw SpecError("control.planar: the model's root does not match");
      n_base = Index(spec.n_base);
      rows = indices("control.task_rows", spec.task_rows, 6);
      r = arm_v;
      r.insert(r.end(), app_v.begin(), app_v.end());
      n_arm = Index(arm_v.size());
      n_app = Index(app_v.size());
      const Index nr = Index(r.size()), nt = Index(rows.size());
      if (n_base < 1 || n_base + nr != nv)
        throw SpecError("control.n_base: the base, arm and appendage do not make up nv = " + std::to_string(nv));
      if (n_app == 0 && laws.kind != Laws::RIGID)
        throw SpecError("control.law.kind: " + spec.law.kind + " needs a model with appendage joints");
      q_ = q0;
      v_ = Vec::Zero(nv);
      zero = Vec::Zero(nv);
      H.resize(nv, nv);
      H_bc.resize(n_base, nr);
      X.resize(n_base, nr);
      y.resize(n_base);
      c.resize(nv);
      v_r.resize(nr);
      J = Data::Matrix6x::Zero(6, nv);
      H_hat.resize(nr, nr);
      c_hat.resize(nr);
      J_g.resize(6, nr);
      J_gm.resize(nt, n_arm);
      J_gf.resize(nt, n_app);
      gq.resize(model.nq);
      gdq.resize(nv);
      grad_gamma.setZero(n_arm);
      gH.resize(nv, nv);
      gH_bc.resize(n_base, nr);
      gX.resize(n_base, nr);
      gH_hat.resize(nr, nr);
      gJ = Data::Matrix6x::Zero(6, nv);
      gJ_g.resize(6, nr);
      gJ_t.resize(nt, n_arm);
    }
  };

  /// spacebot.estimator.AppendageEstimator: eq. (19) and the low-passed backward difference, per F/T reading.
  class Estimator
  {
  public:
    Vec phi, phidot; // of the last update(), one per reading

    Estimator() = default;

    explicit Estimator(const EstimatorSpec & spec)
    : K(spec.stiffness_nm_per_rad)
    , dt(spec.control_period_s)
    {
      const Index n = K.size();
      if (spec.order != 1 && spec.order != 2)
        throw SpecError("estimator.order must be 1 or 2, got " + std::to_string(spec.order));
      order = int(spec.order);
      expect_size("estimator.b", spec.b.size(), order + 1);
      expect_size("estimator.a", spec.a.size(), order + 1);
      if (spec.a[0] != 1.0)
        throw SpecError("estimator.a must start with 1");
      b = spec.b;
      a = spec.a;
      if (!(dt > 0.0))
        throw SpecError("estimator.control_period_s must be > 0");
      phi.resize(n);
      phidot.resize(n);
      phi_prev.resize(n);
      state = Mat::Zero(order, n);
      reset();
    }

    /// AppendageEstimator.reset: the next update is a first sample (zero rate).
    void reset()
    {
      started = false;
      state.setZero();
    }

    /// AppendageEstimator.update: φ_f = τ_ft / K_f (eq. 19), φ̇_f the low-passed (φ_f − φ_f,prev) / Δt.
    void update(const Vec & tau_ft)
    {
      phi = tau_ft.cwiseQuotient(K); // eq. (19)
      if (!started)
        phi_prev = phi; // the first sample: the filter's steady state, zero rate
      started = true;
      for (Index i = 0; i < phi.size(); ++i) // transposed direct form II
      {
        const double rr = (phi[i] - phi_prev[i]) / dt;
        const double yy = b[0] * rr + state(0, i);
        if (order == 1)
          state(0, i) = b[1] * rr - a[1] * yy;
        else
        {
          state(0, i) = b[1] * rr - a[1] * yy + state(1, i);
          state(1, i) = b[2] * rr - a[2] * yy;
        }
        phidot[i] = yy;
      }
      phi_prev = phi;
    }

  private:
    Vec K, b, a, phi_prev;
    Mat state;
    double dt = 0;
    int order = 2;
    bool started = false;
  };

  /// spacebot.observer.ModalObserver: a Kalman filter on the modes [φ_f; φ̇_f; b], b the F/T offsets.
  class Observer
  {
  public:
    Observer() = default;

    Observer(const ObserverSpec & spec, Index n_app, Index n_ft, Index n_arm, double control_period_s)
    : n(n_app)
    , m(n_ft)
    , dt(control_period_s)
    {
      const Index N = 2 * n + m;
      expect_shape("observer.F", spec.F, N, N);
      expect_shape("observer.G", spec.G, N, n);
      expect_shape("observer.Q", spec.Q, N, N);
      expect_shape("observer.H", spec.H, m, N);
      expect_shape("observer.R", spec.R, m, m);
      expect_shape("observer.P0", spec.P0, N, N);
      expect_shape("observer.coupling", spec.coupling, n, n_arm);
      expect_size("observer.stiffness_nm_per_rad", spec.stiffness_nm_per_rad.size(), n);
      expect_size("observer.damping_nms_per_rad", spec.damping_nms_per_rad.size(), n);
      expect_size("observer.qc", spec.qc.size(), n + m);
      F0 = spec.F;
      G0 = spec.G;
      Q0 = spec.Q;
      H = spec.H;
      R = spec.R;
      P0 = spec.P0;
      coupling0 = spec.coupling;
      k = spec.stiffness_nm_per_rad;
      d = spec.damping_nms_per_rad;
      qc = spec.qc;
      A = Mat::Zero(N, N);
      B = Mat::Zero(N, n);
      L = Mat::Zero(N, n + m);
      aug = Mat::Zero(N + n, N + n);
      vl = Mat::Zero(2 * N, 2 * N);
      eye = Mat::Identity(N, N);
      u.resize(n);
      reset();
    }

    Mat F, G, Q, P, coupling;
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
    void set_inertia(const ConstMatRef & M)
    {
      const Index N = 2 * n + m;
      expect_shape("inertia", M, n, n);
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

    Index appendage_joints() const
    {
      return n;
    }

  private:
    Index n = 0, m = 0;
    double dt = 0;
    bool started = false;
    Mat F0, G0, Q0, H, R, P0, coupling0, A, B, L, aug, vl, eye;
    Vec k, d, qc;
  };

  /// spacebot.sim.sensors.SensorSuite.read: each channel's offset, drawn noise, offset walk and quantum, and
  /// with encoder_rate_window = N > 0 the arm rates differenced from the angle readings over N periods.
  class Sensors
  {
  public:
    Sensors() = default;

    Sensors(const SensorSpec & spec, Index n_rows, Index n_arm, Index n_ft, double dt)
    : spec(spec)
    , n_rows(n_rows)
    , n_arm(n_arm)
    , n_ft(n_ft)
    , dt(dt)
    {
      const std::pair<const char *, const ChannelSpec *> channels[] = {
        {"sensors.encoder_angle", &spec.encoder_angle}, {"sensors.encoder_rate", &spec.encoder_rate},
        {"sensors.gyro_angle", &spec.gyro_angle},       {"sensors.gyro_rate", &spec.gyro_rate},
        {"sensors.ft_torque", &spec.ft_torque}};
      const Index widths[] = {n_arm, n_arm, 3, 3, n_ft};
      for (int i = 0; i < 5; ++i)
      {
        expect_shape(std::string(channels[i].first) + ".noise", channels[i].second->noise, n_rows, widths[i]);
        expect_shape(std::string(channels[i].first) + ".drift", channels[i].second->drift, n_rows, widths[i]);
      }
      if (spec.encoder_rate_window < 0)
        throw SpecError("sensors.encoder_rate_window must be >= 0");
      expect_shape("sensors.mocap_position.noise", spec.mocap_position.noise, n_rows, 3);
      expect_shape("sensors.mocap_attitude.noise", spec.mocap_attitude.noise, n_rows, 3);
      if (spec.mocap_position.drifts || spec.mocap_attitude.drifts)
        throw SpecError("sensors.mocap_position.drifts: the motion capture does not drift");
      mocap_source = indices("sensors.mocap_source", spec.mocap_source, n_rows);
      expect_size("sensors.mocap_source", Index(mocap_source.size()), n_rows);
      window = Index(spec.encoder_rate_window);
      phi_m.resize(n_arm);
      phidot_m.resize(n_arm);
      tau_ft.resize(n_ft);
      reset();
    }

    /// Before the first read: the walks at zero, the rate's window empty.
    void reset()
    {
      walk_angle = Vec::Zero(n_arm);
      walk_rate = Vec::Zero(n_arm);
      walk_attitude.setZero();
      walk_ft = Vec::Zero(n_ft);
      history.resize(window, n_arm);
      oldest = 0;
      started = false;
    }

    /// Read k: phi_m, phidot_m, attitude and tau_ft from the true values (the gyro rate is not read here:
    /// the loop does not use it, and its walk, read by read, does not touch the other channels).
    void read(Index k, const Vec & phi_true, const Vec & phidot_true, const Eigen::Vector3d & attitude_true,
              const Vec & tau_true)
    {
      for (Index i = 0; i < n_arm; ++i)
        phi_m[i] = channel(spec.encoder_angle, walk_angle[i], k, i, phi_true[i]);
      if (window > 0)
      {
        if (!started) // the window filled with the first reading: the arm at rest before it
          history = phi_m.transpose().replicate(window, 1);
        for (Index i = 0; i < n_arm; ++i)
        {
          const double differenced = (phi_m[i] - history(oldest, i)) / (double(window) * dt);
          phidot_m[i] = channel(spec.encoder_rate, walk_rate[i], k, i, differenced);
        }
        history.row(oldest) = phi_m.transpose();
        oldest = (oldest + 1) % window;
      }
      else
      {
        for (Index i = 0; i < n_arm; ++i)
          phidot_m[i] = channel(spec.encoder_rate, walk_rate[i], k, i, phidot_true[i]);
      }
      for (Index i = 0; i < 3; ++i)
        attitude[i] = channel(spec.gyro_angle, walk_attitude[i], k, i, attitude_true[i]);
      for (Index i = 0; i < n_ft; ++i)
        tau_ft[i] = channel(spec.ft_torque, walk_ft[i], k, i, tau_true[i]);
      started = true;
    }

    /// SensorSuite.mocap_read of the frame held at read k, whose true pose is (position, rpy): mocap_position,
    /// mocap_attitude. The true pose is the plant's at mocap_row(k).
    void mocap(Index k, const Eigen::Vector3d & position, const Eigen::Vector3d & rpy)
    {
      double no_walk = 0.0;
      for (Index i = 0; i < 3; ++i)
      {
        mocap_position[i] = channel(spec.mocap_position, no_walk, k, i, position[i]);
        mocap_attitude[i] = channel(spec.mocap_attitude, no_walk, k, i, rpy[i]);
      }
    }

    /// The control instant whose true base pose the frame held at read k measured (≤ k).
    Index mocap_row(Index k) const
    {
      return mocap_source[size_t(k)];
    }

    Vec phi_m, phidot_m, tau_ft; // the readings of the last read
    Eigen::Vector3d attitude, mocap_position, mocap_attitude;

    /// The reads the drawn noise covers (k = 0 … rows() − 1).
    Index rows() const
    {
      return n_rows;
    }

  private:
    SensorSpec spec;
    Index n_rows = 0, n_arm = 0, n_ft = 0, window = 0, oldest = 0;
    double dt = 0;
    bool started = false;
    Vec walk_angle, walk_rate, walk_ft; // the offsets' walks b_k
    Eigen::Vector3d walk_attitude;
    Mat history; // the last N angle readings, the oldest at row `oldest`
    Indices mocap_source;

    /// One value of a channel at read k: the walk advanced by its increment, then sensors.imperfect:
    /// value + offset + (noise + walk), quantised (np.rint: half to even).
    static double channel(const ChannelSpec & ch, double & walk, Index k, Index i, double value)
    {
      if (ch.drifts)
        walk += ch.drift(k, i);
      double x = value;
      if (ch.offset != 0.0)
        x += ch.offset;
      const double disturbance = (ch.noisy ? ch.noise(k, i) : 0.0) + walk;
      x += disturbance;
      if (ch.quantum > 0.0)
        x = ch.quantum * std::nearbyint(x / ch.quantum);
      return x;
    }
  };

  /// The whole loop of spacebot.sim.loop.run_trial, stepping k = 0 … n_rows − 1.
  class Loop
  {
  public:
    explicit Loop(const TrialSpec & spec)
    : Loop(spec, build_model(spec.plant.model, "plant.model"))
    {
    }

    Index n_rows = 0, nq = 0, nv = 0, n_arm = 0, n_app = 0;
    Index n_ft = 0;        // F/T readings: one per measured appendage joint
    Index k = 0;           // the next control instant to run
    long diverged_at = -1; // the step whose state or command was not finite, else −1
    bool profile = false;  // accumulate phase_ns[]
    double phase_ns[N_PHASES] = {0, 0, 0, 0};
    LogBuffers log;

    LogDims dims() const
    {
      return {nq, nv, n_arm, n_app, n_ft};
    }

    /// Back to the initial state (plant, estimator, step counter); the log is overwritten on the next run.
    void reset()
    {
      plant.reset();
      k = 0;
      diverged_at = -1;
      estimator.reset();
      sensors.reset();
      if (use_observer)
        observer.reset();
      has_prev_cmd = false;
      controller.reset();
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
      bool bound = true;
      log.visit(dims(), [&](const char *, double * slot, Index) { bound = bound && slot; });
      if (!bound)
        throw std::runtime_error("the log buffers are not bound");
      k_stop = std::min(k_stop, n_rows);
      while (k < k_stop && diverged_at < 0)
        step();
      return k;
    }

  private:
    Plant plant;
    Controller controller;
    Estimator estimator;
    Observer observer;
    Sensors sensors;
    Model model; // the plant's model again, for the logged kinematics
    Data data;
    pinocchio::FrameIndex fid;
    Indices arm_q, arm_v, app_q, app_v, measured, feedback_joints;
    Mat K, D, true_feedback;
    Mat xdot_des, x_des, base_pose; // base_pose: the true base position and rpy at each t_k (the motion capture's)
    Indices task_rows;
    double dt = 0, divergence_rate = 0, position_gain = 0;
    std::vector<bool> moving; // setup.TrialSetup.moving, per control instant
    bool feedback_true = false, use_observer = false, has_prev_cmd = false;
    Vec prev_cmd, prev_rate, arm_accel;
    Vec phi_m, phidot_m, phi_f, phidot_f, tau_true, phi_est, phidot_est, feedback,
      xdot_row; // feedback: phidot_f of the controller's model
    Eigen::Vector3d attitude;

    Loop(const TrialSpec & spec, std::pair<Model, pinocchio::FrameIndex> plant_model)
    : plant(spec.plant, plant_model.first, spec.control_period_s)
    , controller(spec.control, spec.control_period_s)
    , estimator(spec.estimator)
    , model(plant_model.first)
    , data(plant_model.first)
    , fid(plant_model.second)
    {
      nq = model.nq;
      nv = model.nv;
      if (spec.n_rows < 1)
        throw SpecError("n_rows must be >= 1");
      n_rows = Index(spec.n_rows);
      dt = spec.control_period_s;
      divergence_rate = spec.divergence_rate;
      arm_q = indices("plant.arm_q", spec.plant.arm_q, nq);
      arm_v = indices("plant.arm_v", spec.plant.arm_v, nv);
      app_q = indices("plant.app_q", spec.plant.app_q, nq);
      app_v = indices("plant.app_v", spec.plant.app_v, nv);
      n_arm = Index(arm_q.size());
      n_app = Index(app_q.size());
      K = spec.plant.stiffness;
      D = spec.plant.damping;
      measured = indices("estimator.measured", spec.estimator.measured, n_app);
      n_ft = Index(measured.size());
      expect_size("estimator.stiffness_nm_per_rad", spec.estimator.stiffness_nm_per_rad.size(), n_ft);
      if (controller.arm_joints() != n_arm)
        throw SpecError("control.arm_v: the controller's model has another number of arm joints than the plant");
      feedback_true = spec.control.feedback_true;
      feedback_joints = indices("control.feedback_joints", spec.control.feedback_joints, n_app);
      true_feedback = spec.control.true_feedback;
      expect_shape("control.true_feedback", true_feedback, Index(feedback_joints.size()), n_app);
      if (controller.appendage_joints() != 0 && Index(feedback_joints.size()) != controller.appendage_joints())
        throw SpecError("control.feedback_joints: need one plant joint per appendage joint of the controller's model");
      sensors = Sensors(spec.sensors, n_rows, n_arm, n_ft, dt);
      expect_shape(
        "xdot_des_next", spec.xdot_des_next, n_rows, Index(spec.control.task_rows.size()));
      xdot_des = spec.xdot_des_next;
      expect_shape("x_des_next", spec.x_des_next, n_rows, 3);
      x_des = spec.x_des_next;
      task_rows = indices("control.task_rows", spec.control.task_rows, 6);
      position_gain = spec.control.position_gain_per_s;
      if (!(position_gain >= 0.0))
        throw SpecError("control.position_gain_per_s must be >= 0");
      for (Index i = 0; i < n_rows; ++i)
        if (sensors.mocap_row(i) > i)
          throw SpecError("sensors.mocap_source: a frame is read before it is taken, at row " + std::to_string(i));
      if (position_gain > 0.0)
        base_pose = Mat::Zero(n_rows, 6);
      expect_size("moving", Index(spec.moving.size()), n_rows);
      moving.assign(spec.moving.begin(), spec.moving.end()); // nonzero: inside the move
      phi_m.resize(n_arm);
      phidot_m.resize(n_arm);
      phi_f.resize(n_app);
      phidot_f.resize(n_app);
      tau_true.resize(n_ft);
      phi_est = Vec::Zero(n_app); // the joints no F/T sensor reads stay zero
      phidot_est = Vec::Zero(n_app);
      feedback.resize(Index(feedback_joints.size()));
      xdot_row.resize(xdot_des.cols());
      use_observer = spec.observer.on;
      if (use_observer)
        observer = Observer(spec.observer, n_app, n_ft, n_arm, dt);
      prev_cmd = Vec::Zero(n_arm);
      prev_rate = Vec::Zero(n_arm);
      arm_accel = Vec::Zero(n_arm);
      reset();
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
        tau_true[i] = K.row(j).dot(phi_f) + D.row(j).dot(phidot_f);
      }
      // the sensors, with the noise drawn for this row (the gyro rate is drawn but not used here)
      sensors.read(k, phi_m, phidot_m, attitude, tau_true);
      const Vec & phi_m_read = sensors.phi_m;
      const Vec & phidot_m_read = sensors.phidot_m;
      const Eigen::Vector3d & attitude_read = sensors.attitude;
      const Vec & tau_read = sensors.tau_ft;
      if (use_observer)
      {
        if (has_prev_cmd) // the ideal servo's φ̈_m over the period that ended now
          arm_accel = (prev_cmd - prev_rate) / dt;
        observer.update(tau_read, has_prev_cmd ? &arm_accel : nullptr);
        phi_est = observer.x.head(n_app);
        phidot_est = observer.x.segment(n_app, n_app);
      }
      else
      {
        estimator.update(tau_read); // the measured joints; the others are fed back as zero
        for (Index i = 0; i < n_ft; ++i)
        {
          phi_est[measured[size_t(i)]] = estimator.phi[i];
          phidot_est[measured[size_t(i)]] = estimator.phidot[i];
        }
      }
      if (feedback_true) // setup.TrialSetup.model_feedback
        feedback.noalias() = true_feedback * phidot_f;
      else
        for (size_t i = 0; i < feedback_joints.size(); ++i)
          feedback[Index(i)] = phidot_est[feedback_joints[i]];
      xdot_row = xdot_des.row(k).transpose();
      if (position_gain > 0.0) // end-point position feedback: x̂_e at the motion capture's pose and the encoders' φ_m
      {
        base_pose.row(k).head<3>() = data.oMi[1].translation().transpose();
        base_pose.row(k).tail<3>() = attitude.transpose();
        const Index src = sensors.mocap_row(k);
        sensors.mocap(k, base_pose.row(src).head<3>().transpose(), base_pose.row(src).tail<3>().transpose());
        const Eigen::Vector3d x_hat = controller.end_point(sensors.mocap_position, sensors.mocap_attitude, phi_m_read);
        for (size_t i = 0; i < task_rows.size(); ++i) // control.position_feedback: the linear rows
          if (task_rows[i] < 3)
            xdot_row[Index(i)] += position_gain * (x_des(k, task_rows[i]) - x_hat[task_rows[i]]);
      }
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
      const Vec & cmd = controller.law(phidot_m_read, feedback, xdot_row, moving[size_t(k)]);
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
        finite = std::abs(v[i]) < divergence_rate;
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
