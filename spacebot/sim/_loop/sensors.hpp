// spacebot.sim.sensors.SensorSuite compiled: the channels the loop reads, with the noise drawn up front.
#pragma once

#include <cmath>
#include <string>
#include <utility>

#include <Eigen/Core>

#include "model.hpp"

namespace spacebot
{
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
} // namespace spacebot
