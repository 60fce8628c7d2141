// spacebot.control.Controller compiled: its own model at the measured state, the coupled dynamics of
// spacebot.dynamics (eq. 6-11, the null-space authority and its gradient), the end point for position
// feedback, and the law (laws.hpp).
#pragma once

#include <algorithm>
#include <cmath>
#include <string>
#include <utility>

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <Eigen/SVD>

#include <pinocchio/algorithm/crba.hpp>
#include <pinocchio/algorithm/frames.hpp>
#include <pinocchio/algorithm/joint-configuration.hpp>
#include <pinocchio/algorithm/kinematics.hpp>
#include <pinocchio/algorithm/rnea.hpp>

#include "laws.hpp"
#include "model.hpp"

namespace spacebot
{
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
      if (laws.kind != LawKind::rigid && laws.authority_on()) // Controller.vibration_rms, then control.authority_gate
      {
        vibration_ms += laws.authority_gate_alpha() * (phidot_f.head(n_app).squaredNorm() - vibration_ms);
        gate = laws.authority_gate(std::sqrt(std::max(vibration_ms, 0.0)));
      }
      // the authority term of eq. (18): the simultaneous law's, and the reactionless law's after the move
      const bool eq18 = laws.kind == LawKind::simultaneous || (laws.kind == LawKind::reactionless && !moving);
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
      planar = spec.root == RootJoint::planar;
      rate_from_command = spec.rate_reference == RateReference::command;
      if (planar ? model.nq < 4 : model.nq < 7)
        throw SpecError("control.root: the model's root does not match");
      n_base = Index(spec.n_base);
      rows = indices("control.task_rows", spec.task_rows, 6);
      r = arm_v;
      r.insert(r.end(), app_v.begin(), app_v.end());
      n_arm = Index(arm_v.size());
      n_app = Index(app_v.size());
      const Index nr = Index(r.size()), nt = Index(rows.size());
      if (n_base < 1 || n_base + nr != nv)
        throw SpecError("control.n_base: the base, arm and appendage do not make up nv = " + std::to_string(nv));
      if (n_app == 0 && laws.kind != LawKind::rigid)
        throw SpecError(
          std::string("control.law.kind: ") + enum_name(spec.law.kind) + " needs a model with appendage joints");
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
} // namespace spacebot
