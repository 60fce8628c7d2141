// The 500 Hz loop of spacebot.sim.loop, compiled: plant, sensors, estimator or observer, controllers, log.
//
// This header is the loop itself; each part is the header of its Python twin's name (model.hpp,
// plant.hpp, sensors.hpp, estimator.hpp, observer.hpp, laws.hpp, controller.hpp). It is included by
// exactly one translation unit per target (the Python extension core.cpp, the standalone benchmark
// bench_main.cpp), so Pinocchio's header-only algorithms are instantiated once per target, with
// hidden visibility.
//
// Every class and function mirrors a Python function of the reference engine, named in its comment;
// the Python code is the readable reference. tests/sim/test_compiled*.py hold whole trials of the two
// to 1e-9 and tests/sim/test_compiled_components.py each function with its twin.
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

#include <Eigen/Core>

#include <pinocchio/algorithm/centroidal.hpp>
#include <pinocchio/algorithm/frames.hpp>
#include <pinocchio/algorithm/kinematics.hpp>

#include "controller.hpp"
#include "estimator.hpp"
#include "model.hpp"
#include "observer.hpp"
#include "plant.hpp"
#include "sensors.hpp"
#include "spec.hpp"

namespace spacebot
{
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

    Index n_tip = 0;       // the tip deflection's columns
    LogDims dims() const
    {
      return {nq, nv, n_arm, n_app, n_ft, n_tip};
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
    Model model; // the plant's model again, for the logged kinematics, with the frames the tip deflection reads
    Data data;
    pinocchio::FrameIndex fid;
    TipKind tip_kind = TipKind::joint_sine;
    Vec tip_lengths;                             // l_f per appendage joint (joint_sine)
    Index chain_root = 0;                        // the chain's root joint (chain)
    std::vector<pinocchio::FrameIndex> tip_frames; // the chain's tip; each panel's root frame then its tip's
    Indices normal_index;                        // per panel: its root frame's axis along the normal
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
    , model(with_frames(plant_model.first, spec.tip))
    , data(model)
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
      feedback_true = spec.control.feedback == Feedback::truth;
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
      use_observer = spec.estimator_kind == EstimatorKind::observer;
      if (use_observer)
        observer = Observer(spec.observer, n_app, n_ft, n_arm, dt);
      prev_cmd = Vec::Zero(n_arm);
      prev_rate = Vec::Zero(n_arm);
      arm_accel = Vec::Zero(n_arm);
      set_tip(spec.tip);
      reset();
    }

    /// The plant's model with the frames the tip deflection reads (add_frames, named tip_frame0, ...).
    static Model with_frames(Model m, const TipSpec & tip)
    {
      add_frames(m, tip.frame_parent, tip.frame_placement, "tip");
      return m;
    }

    /// TipGeometry of the spec: its kind, its lengths or frames, and the columns it logs.
    void set_tip(const TipSpec & tip)
    {
      tip_kind = tip.kind;
      const Index n_frames = Index(tip.frame_parent.size());
      for (Index i = 0; i < n_frames; ++i)
        tip_frames.push_back(model.getFrameId("tip_frame" + std::to_string(i)));
      switch (tip_kind)
      {
      case TipKind::joint_sine:
        expect_size("tip.lengths_m", tip.lengths_m.size(), n_app);
        tip_lengths = tip.lengths_m;
        n_tip = n_app;
        break;
      case TipKind::chain:
        expect_size("tip.frame_parent", n_frames, 1);
        if (tip.chain_root < 1 || tip.chain_root >= long(model.njoints))
          throw SpecError("tip.chain_root: no joint " + std::to_string(tip.chain_root));
        chain_root = Index(tip.chain_root);
        n_tip = 1;
        break;
      case TipKind::panels:
        n_tip = Index(tip.normal_index.size());
        expect_size("tip.frame_parent", n_frames, 2 * n_tip);
        normal_index = indices("tip.normal_index", tip.normal_index, 3);
        break;
      default:
        throw SpecError("tip.kind: no kind " + std::to_string(int(tip_kind)));
      }
    }

    /// TipGeometry.row: the tip deflection at the plant's q, from the kinematics of step() (data's joint
    /// placements), into row: l_f sin φ_f; the chain tip's displacement along the undeformed strip's normal
    /// (log.chain_tip_deflection); each panel tip's displacement along its normal (panels.panel_tip_deflections).
    void tip_deflection(double * row)
    {
      switch (tip_kind)
      {
      case TipKind::joint_sine:
        for (Index i = 0; i < n_app; ++i)
          row[i] = tip_lengths[i] * std::sin(phi_f[i]);
        break;
      case TipKind::chain:
      {
        pinocchio::updateFramePlacement(model, data, tip_frames[0]);
        const size_t root = size_t(chain_root);
        const pinocchio::SE3 undeformed = data.oMi[model.parents[root]] * model.jointPlacements[root];
        const Eigen::Vector3d d = data.oMf[tip_frames[0]].translation() - undeformed.translation();
        const auto & R = undeformed.rotation();
        row[0] = R(0, 1) * d[0] + R(1, 1) * d[1] + R(2, 1) * d[2]; // numpy's dot of three: left to right
        break;
      }
      case TipKind::panels:
        for (Index p = 0; p < n_tip; ++p)
        {
          const auto root = tip_frames[size_t(2 * p)], tip = tip_frames[size_t(2 * p + 1)];
          pinocchio::updateFramePlacement(model, data, root);
          pinocchio::updateFramePlacement(model, data, tip);
          const pinocchio::SE3 relative = data.oMf[root].inverse() * data.oMf[tip];
          row[p] = relative.translation()[normal_index[size_t(p)]];
        }
        break;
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
      tip_deflection(log.tip_deflection + k * n_tip);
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
