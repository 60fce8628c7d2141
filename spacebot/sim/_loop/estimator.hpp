// spacebot.estimator.AppendageEstimator compiled: eq. (19) and the low-passed backward difference.
#pragma once

#include <string>

#include <Eigen/Core>

#include "model.hpp"

namespace spacebot
{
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
} // namespace spacebot
