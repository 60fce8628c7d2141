// The control laws of spacebot.control compiled (eq. 17, 18, 25, the reaction null space, the authority
// term), with the pseudo-inverses they use, on the blocks of the controller's model.
#pragma once

#include <algorithm>
#include <cmath>
#include <string>

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <Eigen/Eigenvalues>

#include "model.hpp"

namespace spacebot
{
  /// The laws of spacebot.control (eq. 17, 18, 25, reaction null space) and their pseudo-inverses, on the model's blocks.
  class Laws
  {
  public:
    LawKind kind = LawKind::simultaneous;

    Laws() = default;

    Laws(const LawSpec & spec, double control_period_s)
    : kind(spec.kind)
    , gains(spec)
    , dt(control_period_s)
    {
      if (std::string(enum_name(kind)) == "?")
        throw SpecError("control.law.kind: no law " + std::to_string(int(kind)));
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
      return gains.null_space == NullSpace::authority;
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
      const bool limited = authority_on() && std::isfinite(gains.authority_bandwidth_hz) && H_hat_f.size() > 0;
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
      if (kind == LawKind::rigid)
        rigid(J_gm, xdot_des);
      else if (kind == LawKind::suppression)
        suppression(H_hat_fm, c_hat_f, phidot_m, phidot_f);
      else if (kind == LawKind::reactionless)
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
} // namespace spacebot
