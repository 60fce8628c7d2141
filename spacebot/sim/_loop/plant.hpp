// spacebot.sim.plant.Plant compiled: the simulated robot, its servo (ideal, lag or velocity loop) and RK4.
#pragma once

#include <algorithm>
#include <cmath>
#include <vector>

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <Eigen/Geometry>

#include <pinocchio/algorithm/aba.hpp>
#include <pinocchio/algorithm/crba.hpp>
#include <pinocchio/algorithm/joint-configuration.hpp>
#include <pinocchio/algorithm/rnea.hpp>

#include "model.hpp"

namespace spacebot
{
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
      lag = spec.servo.kind == ServoKind::lag;
      time_constant = spec.servo.time_constant_s;
      const Index nm = Index(arm_v.size());
      expect_size("plant.servo.rate_limit_radps", spec.servo.rate_limit_radps.size(), nm);
      expect_size("plant.servo.torque_limit_nm", spec.servo.torque_limit_nm.size(), nm);
      rate_limit = spec.servo.rate_limit_radps;
      torque_limit = spec.servo.torque_limit_nm;
      torque_limited = torque_limit.array().isFinite().any();
      velocity_loop = spec.servo.kind == ServoKind::velocity_loop;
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
} // namespace spacebot
