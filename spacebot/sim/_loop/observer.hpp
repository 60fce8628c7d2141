// spacebot.observer.ModalObserver compiled: the Kalman filter on the appendage's modes and the F/T offsets.
#pragma once

#include <Eigen/Core>
#include <Eigen/LU>
#include <unsupported/Eigen/MatrixFunctions>

#include "model.hpp"

namespace spacebot
{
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
} // namespace spacebot
