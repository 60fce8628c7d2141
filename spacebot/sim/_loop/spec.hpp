// What crosses the Python/C++ boundary, declared once: the typed spec of a trial and the logged arrays.
//
// Each struct is generated from one field list (an X-macro: type, name, doc). The same list gives
//   - the C++ struct the loop reads (spacebot::PlantSpec, ...),
//   - its Python class (core.cpp binds every field with nb::class_::def_rw, and a keyword constructor
//     that refuses a missing, unknown or mistyped field by name),
//   - the text form the standalone benchmark reads (write_text / read_text, spec_text.hpp), one leaf field a line.
// spacebot.sim.engine.loop_spec fills them from the trial's Python objects; nothing is looked up by a
// string key inside the loop. The kinds (which law, which servo, ...) are enums, each from one value list
// too: core.cpp binds each as a Python enum (nb::enum_), spec_text.hpp writes and reads its value names.
#pragma once

#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>

namespace spacebot
{
  using Vec = Eigen::VectorXd;
  using Mat = Eigen::MatrixXd;
  using Index = Eigen::Index;
  using Ints = std::vector<long>;
  using Names = std::vector<std::string>;

  /// A malformed spec: the message names the field.
  struct SpecError : std::runtime_error
  {
    using std::runtime_error::runtime_error;
  };

  // ---------------------------------------------------------------------------------------------
  // The kinds: spacebot.sim.config's Literal types as the loop runs them, X(enumerator, "name"), each
  // name the config's string with '-' as '_' (spacebot.sim.engine converts the config's strings), and
  // the joint types by Pinocchio's shortnames

  /// The Python name, the doc and the value names, in order, of an enum declared by SPACEBOT_ENUM.
  template<class E>
  struct EnumInfo;

#define SPACEBOT_ENUM_VALUE(value, name) value,
#define SPACEBOT_ENUM_NAME(value, name) name,
  /// enum class Name : int with the values of VALUES(X), and its EnumInfo.
#define SPACEBOT_ENUM(Name, VALUES, doc_)                                                                            \
  enum class Name : int                                                                                              \
  {                                                                                                                  \
    VALUES(SPACEBOT_ENUM_VALUE)                                                                                      \
  };                                                                                                                 \
  template<>                                                                                                         \
  struct EnumInfo<Name>                                                                                              \
  {                                                                                                                  \
    static constexpr const char * type = #Name;                                                                      \
    static constexpr const char * doc = doc_;                                                                        \
    static constexpr const char * names[] = {VALUES(SPACEBOT_ENUM_NAME)};                                            \
    static constexpr int count = int(sizeof(names) / sizeof(names[0]));                                              \
  };

#define SPACEBOT_JOINT_TYPES(X)                                                                                      \
  X(free_flyer, "JointModelFreeFlyer")                                                                               \
  X(planar, "JointModelPlanar")                                                                                      \
  X(rx, "JointModelRX")                                                                                              \
  X(ry, "JointModelRY")                                                                                              \
  X(rz, "JointModelRZ")                                                                                              \
  X(revolute_unaligned, "JointModelRevoluteUnaligned")
  SPACEBOT_ENUM(JointType, SPACEBOT_JOINT_TYPES, "The Pinocchio joints the compiled loop builds, by their shortname.")
  using JointTypes = std::vector<JointType>;

#define SPACEBOT_ROOT_JOINTS(X) X(free_flyer, "free_flyer") X(planar, "planar")
  SPACEBOT_ENUM(RootJoint, SPACEBOT_ROOT_JOINTS, "spacebot.sim.config.RootJoint: the model's root joint.")

#define SPACEBOT_SERVO_KINDS(X) X(ideal, "ideal") X(lag, "lag") X(velocity_loop, "velocity_loop")
  SPACEBOT_ENUM(ServoKind, SPACEBOT_SERVO_KINDS, "spacebot.sim.config.ServoModel: the servo of the arm joints.")

#define SPACEBOT_LAW_KINDS(X)                                                                                        \
  X(rigid, "rigid") X(suppression, "suppression") X(simultaneous, "simultaneous") X(reactionless, "reactionless")
  SPACEBOT_ENUM(LawKind, SPACEBOT_LAW_KINDS,
                "spacebot.sim.config.ControllerKind's laws: eq. (25), (17), (18), ref. [6] (shaped: the rigid law).")

#define SPACEBOT_NULL_SPACES(X) X(paper, "paper") X(authority, "authority")
  SPACEBOT_ENUM(NullSpace, SPACEBOT_NULL_SPACES, "spacebot.sim.config.NullSpace: eq. (18)'s null-space term.")

#define SPACEBOT_FEEDBACKS(X) X(estimated, "estimated") X(truth, "true")
  SPACEBOT_ENUM(Feedback, SPACEBOT_FEEDBACKS, "spacebot.sim.config.Feedback: the phidot_f the law is fed.")

#define SPACEBOT_RATE_REFERENCES(X) X(command, "command") X(measured, "measured")
  SPACEBOT_ENUM(RateReference, SPACEBOT_RATE_REFERENCES,
                "spacebot.sim.config.RateReference: the rate eq. (16)-(17) build on.")

#define SPACEBOT_ESTIMATOR_KINDS(X) X(eq19, "eq19") X(observer, "observer")
  SPACEBOT_ENUM(EstimatorKind, SPACEBOT_ESTIMATOR_KINDS,
                "spacebot.sim.config.EstimatorKind: eq. (19) or the model-based observer.")

  /// The name of an enum's value ("?" outside its values).
  template<class E>
  const char * enum_name(E value)
  {
    const int i = int(value);
    return i >= 0 && i < EnumInfo<E>::count ? EnumInfo<E>::names[i] : "?";
  }

  /// The value of an enum named `name`; a SpecError naming the field and the values otherwise.
  template<class E>
  E enum_value(const std::string & field, const std::string & name)
  {
    std::string all;
    for (int i = 0; i < EnumInfo<E>::count; ++i)
    {
      if (name == EnumInfo<E>::names[i])
        return E(i);
      all += std::string(i ? ", " : "") + EnumInfo<E>::names[i];
    }
    throw SpecError("spec field " + field + ": '" + name + "' is none of " + all);
  }

#define SPACEBOT_FIELD_DECLARE(type, name, doc) type name{};
#define SPACEBOT_FIELD_VISIT(type, name, doc) f(#name, s.name);
  /// A struct of the fields FIELDS(X), with visit(s, f) calling f(name, field) for each in order.
#define SPACEBOT_SPEC_STRUCT(Name, FIELDS)                                                                           \
  struct Name                                                                                                        \
  {                                                                                                                  \
    static constexpr bool is_spec = true;                                                                            \
    FIELDS(SPACEBOT_FIELD_DECLARE)                                                                                   \
    template<class S, class F>                                                                                       \
    static void visit(S & s, F && f)                                                                                 \
    {                                                                                                                \
      FIELDS(SPACEBOT_FIELD_VISIT)                                                                                   \
    }                                                                                                                \
  };

  // ---------------------------------------------------------------------------------------------
  // The spec of one trial (spacebot.sim.engine.loop_spec fills it)

  /// A robot's Pinocchio model, joint by joint (spacebot.sim.engine.model_spec): the C++ loop rebuilds
  /// it with the same joint order, placements and inertias, so q, v and every algorithm's output match.
#define SPACEBOT_MODEL_SPEC(X)                                                                                       \
  X(JointTypes, joint_type, "the type of each joint after the universe")                                             \
  X(Ints, joint_parent, "the parent joint of each joint")                                                            \
  X(Mat, joint_placement, "njoints x 12: the placement in the parent, rotation row by row then translation")         \
  X(Mat, joint_axis, "njoints x 3: the axis of a JointModelRevoluteUnaligned (else zero)")                           \
  X(Mat, inertia, "njoints x 13: mass [kg], lever [m], rotational inertia at the centre of mass row by row")         \
  X(Vec, armature, "the model's armature, nv")                                                                       \
  X(long, frame_parent, "the joint of the end-point frame")                                                          \
  X(Vec, frame_placement, "12: the end-point frame in its joint, rotation row by row then translation")
  SPACEBOT_SPEC_STRUCT(ModelSpec, SPACEBOT_MODEL_SPEC)

  /// spacebot.sim.config.ServoConfig.
#define SPACEBOT_SERVO_SPEC(X)                                                                                       \
  X(ServoKind, kind, "ideal, the first-order lag, or the PI velocity loop (torque-driven arm joints)")               \
  X(double, time_constant_s, "the lag servo's time constant [s]")                                                    \
  X(Vec, rate_limit_radps, "bound on the commanded rate of each arm joint [rad/s] (inf: none)")                      \
  X(Vec, torque_limit_nm, "bound on the torque of each arm joint [N m] (inf: none)")                                 \
  X(Vec, k_p, "the velocity loop's proportional gain per arm joint [N m s/rad]")                                     \
  X(Vec, k_i, "the velocity loop's integral gain per arm joint [N m/rad]")
  SPACEBOT_SPEC_STRUCT(ServoSpec, SPACEBOT_SERVO_SPEC)

  /// spacebot.sim.plant.Plant: the simulated robot and its servo.
#define SPACEBOT_PLANT_SPEC(X)                                                                                       \
  X(ModelSpec, model, "the plant's model")                                                                           \
  X(Vec, q0, "the initial configuration, nq")                                                                        \
  X(Vec, v0, "the initial velocity, nv")                                                                             \
  X(Ints, arm_q, "the arm joints' indices in q")                                                                     \
  X(Ints, arm_v, "the arm joints' indices in v")                                                                     \
  X(Ints, app_q, "the appendage joints' indices in q")                                                               \
  X(Ints, app_v, "the appendage joints' indices in v")                                                               \
  X(Mat, stiffness, "K of eq. (5) over the appendage joints, n_app x n_app [N m/rad]")                               \
  X(Mat, damping, "D of eq. (5) over the appendage joints, n_app x n_app [N m s/rad]")                               \
  X(long, n_base, "the base's velocity dimension (6 free-flyer, 3 planar)")                                          \
  X(long, substeps, "RK4 steps per control period")                                                                  \
  X(Mat, flow_step, "exp(L h) of the chain's linear part L on (phi_f, phidot_f), 2 n_app square (plant.LinearFlow)")  \
  X(Mat, flow_half_step, "exp(L h / 2), 2 n_app square")                                                             \
  X(Mat, flow_gain, "M_c^-1 [K D], n_app x 2 n_app: minus L's acceleration rows")                                   \
  X(ServoSpec, servo, "the servo")                                                                                   \
  X(Vec, base_force_n, "3: the constant force on the base, world axes [N] (air-bearing drift)")                      \
  X(Vec, base_torque_nm, "3: the constant torque on the base, world axes [N m]")
  SPACEBOT_SPEC_STRUCT(PlantSpec, SPACEBOT_PLANT_SPEC)

  /// spacebot.sim.config.ControllerConfig's law and gains, and the constants of spacebot.control.
#define SPACEBOT_LAW_SPEC(X)                                                                                         \
  X(LawKind, kind, "rigid (eq. 25), suppression (eq. 17), simultaneous (eq. 18) or reactionless (ref. [6])")         \
  X(double, D_c, "vibration-suppression gain D_c of eq. (14) [N m s/rad]")                                           \
  X(double, D_q, "manipulator joint damping D_q of eq. (16) [1/s]")                                                  \
  X(double, singular_value_threshold, "sigma_min below which the damped pseudo-inverse damps [m/rad]")               \
  X(double, max_damping, "the largest damping factor lambda, at sigma_min = 0 [m/rad]")                              \
  X(bool, relaxation, "lower-priority relaxation of eq. (18)'s null-space term")                                     \
  X(double, relaxation_gamma, "the null-space authority gamma below which relaxation scales the term")               \
  X(double, max_command_radps, "bound on every commanded joint rate [rad/s]")                                        \
  X(NullSpace, null_space, "eq. (18)'s null space: the paper's, or with the authority term")                         \
  X(double, authority_gain_radps2, "k_a: the authority term's acceleration at gamma = 0 [rad/s^2]")                 \
  X(double, authority_gamma, "gamma_0: the authority gamma above which the authority term is off")                  \
  X(double, authority_gradient_floor, "spacebot.control.AUTHORITY_GRADIENT_FLOOR: |grad gamma| below it, no term")  \
  X(long, authority_update_steps, "control periods the authority term is held between evaluations")               \
  X(double, authority_gamma_floor, "gamma_s: the authority damper keeps gamma above it where gamma < gamma_0")    \
  X(double, authority_damper_time_s, "tau: the authority damper's time constant of approach to gamma_s [s]")        \
  X(double, authority_damper_max_radps, "bound on the authority damper's null-space rate [rad/s] (0: none)")       \
  X(double, authority_gate_radps, "r_0: the authority term is off below this RMS of phidot_f, full at 2 r_0 [rad/s]")  \
  X(double, authority_gate_time_s, "the time constant of the gate's running mean square of phidot_f [s]")         \
  X(double, authority_bandwidth_hz, "f_s: the bound on gamma D_c / H_hat_f in the authority null space [Hz] (inf)")  \
  X(double, gamma_gradient_step, "spacebot.dynamics.GAMMA_GRADIENT_STEP: the central differences' step [rad]")      \
  X(double, row_pinv_eps, "spacebot.control.ROW_PINV_EPS: the regulariser of row_pinv")                              \
  X(double, chain_damping_fraction, "spacebot.control.CHAIN_DAMPING_FRACTION: suppression_pinv's damping")
  SPACEBOT_SPEC_STRUCT(LawSpec, SPACEBOT_LAW_SPEC)

  /// spacebot.control.Controller: its own model of the robot (the believed one), and the law.
#define SPACEBOT_CONTROL_SPEC(X)                                                                                     \
  X(ModelSpec, model, "the controller's model (locked appendage for the rigid law)")                                 \
  X(Vec, q0, "the model's configuration before the readings are written in (eq. 20-21), nq")                        \
  X(Ints, arm_q, "the arm joints' indices in the model's q")                                                         \
  X(Ints, arm_v, "the arm joints' indices in the model's v")                                                         \
  X(Ints, app_v, "the appendage joints' indices in the model's v (none for the rigid model)")                        \
  X(RootJoint, root, "the model's root joint")                                                                       \
  X(long, n_base, "the base's velocity dimension")                                                                   \
  X(Ints, task_rows, "the rows of the 6-D end-point velocity the task controls")                                     \
  X(Feedback, feedback, "feed back the estimate of phidot_f, or the plant's true phidot_f")                          \
  X(Ints, feedback_joints, "per model appendage joint: the plant's phi_f index whose estimate it is fed")           \
  X(Mat, true_feedback, "the model's phidot_f from the plant's true phidot_f, n_model_app x n_app")               \
  X(RateReference, rate_reference, "eq. (16)-(17) build on the previous command or the measured rate")               \
  X(LawSpec, law, "the law and its gains")                                                                           \
  X(double, position_gain_per_s, "K_p: the law is given xdot_des + K_p (x_des - x_hat) on the linear rows [1/s]")
  SPACEBOT_SPEC_STRUCT(ControlSpec, SPACEBOT_CONTROL_SPEC)

  /// spacebot.estimator.AppendageEstimator on the F/T-measured joints: eq. (19) and the low-passed difference.
#define SPACEBOT_ESTIMATOR_SPEC(X)                                                                                   \
  X(Ints, measured, "indices into phi_f of the joints the F/T sensors read")                                         \
  X(Vec, stiffness_nm_per_rad, "K_f of each measured joint, the believed one [N m/rad]")                             \
  X(double, control_period_s, "the sample period of the difference [s]")                                             \
  X(long, order, "the low-pass order (1 or 2)")                                                                      \
  X(Vec, b, "the low-pass numerator, order + 1")                                                                     \
  X(Vec, a, "the low-pass denominator with its leading 1, order + 1")
  SPACEBOT_SPEC_STRUCT(EstimatorSpec, SPACEBOT_ESTIMATOR_SPEC)

  /// spacebot.sim.sensors.ChannelNoise of one channel, with its noise drawn up front (SensorSuite.noise_table).
#define SPACEBOT_CHANNEL_SPEC(X)                                                                                     \
  X(double, offset, "the constant offset added to each read")                                                        \
  X(double, quantum, "the quantisation step (0: none)")                                                              \
  X(bool, noisy, "std > 0: the drawn noise is added")                                                                \
  X(Mat, noise, "n_rows x width: the drawn noise of each read, already scaled by std")                               \
  X(bool, drifts, "drift_per_sqrt_s > 0: the offset walks")                                                          \
  X(Mat, drift, "n_rows x width: the walk's increment at each read, already scaled by drift_per_sqrt_s sqrt(dt)")
  SPACEBOT_SPEC_STRUCT(ChannelSpec, SPACEBOT_CHANNEL_SPEC)

  /// spacebot.sim.sensors.SensorSuite: its channels in draw order.
#define SPACEBOT_SENSOR_SPEC(X)                                                                                      \
  X(ChannelSpec, encoder_angle, "phi_m [rad]")                                                                       \
  X(ChannelSpec, encoder_rate, "phidot_m [rad/s]")                                                                   \
  X(ChannelSpec, gyro_angle, "the base's roll, pitch, yaw [rad]")                                                    \
  X(ChannelSpec, gyro_rate, "the base's angular rate [rad/s] (drawn, not used by the loop)")                         \
  X(ChannelSpec, ft_torque, "tau_ft of each measured joint [N m]")                                                  \
  X(long, encoder_rate_window, "N: phidot_m differenced from the angle readings over N periods (0: its own channel)") \
  X(ChannelSpec, mocap_position, "the motion capture's base position [m], noise n_rows x 3 (held frames; no walk)")  \
  X(ChannelSpec, mocap_attitude, "the motion capture's base roll, pitch, yaw [rad], noise n_rows x 3")                \
  X(Ints, mocap_source, "n_rows: the control instant whose true base pose the held frame measured")
  SPACEBOT_SPEC_STRUCT(SensorSpec, SPACEBOT_SENSOR_SPEC)

  /// spacebot.observer.ModalObserver at the start of the trial: state [phi_f; phidot_f; b], b the F/T offsets.
#define SPACEBOT_OBSERVER_SPEC(X)                                                                                    \
  X(Mat, F, "the discrete state transition, N x N (N = 2 n_app + n_ft)")                                             \
  X(Mat, G, "the discrete input matrix, N x n_app")                                                                  \
  X(Mat, Q, "the discrete process noise, N x N")                                                                     \
  X(Mat, H, "the measurement matrix, n_ft x N")                                                                      \
  X(Mat, R, "the measurement noise, n_ft x n_ft")                                                                    \
  X(Mat, P0, "the prior covariance, N x N")                                                                          \
  X(Mat, coupling, "H_hat_fm at the start, n_app x n_arm")                                                           \
  X(Vec, stiffness_nm_per_rad, "K of each appendage joint")                                                          \
  X(Vec, damping_nms_per_rad, "D of each appendage joint")                                                           \
  X(Vec, qc, "the diagonal of the continuous noise intensity Qc, n_app + n_ft")
  SPACEBOT_SPEC_STRUCT(ObserverSpec, SPACEBOT_OBSERVER_SPEC)

#define SPACEBOT_TIP_KINDS(X) X(joint_sine, "joint_sine") X(chain, "chain") X(panels, "panels")
  SPACEBOT_ENUM(TipKind, SPACEBOT_TIP_KINDS, "spacebot.sim.log.TipKind: what the logged tip deflection is.")

  /// spacebot.sim.log.TipGeometry: what the loop logs as the tip deflection, read from the plant's kinematics.
#define SPACEBOT_TIP_SPEC(X)                                                                                         \
  X(TipKind, kind, "l_f sin phi_f per appendage joint, a chain's tip normal to its strip, or each panel's tip")      \
  X(Vec, lengths_m, "joint_sine: l_f of each appendage joint [m] (spacebot.sim.log.tip_lengths)")                    \
  X(long, chain_root, "chain: the chain's root joint")                                                               \
  X(Ints, frame_parent, "the joint of each frame read: the chain's tip; each panel's root frame then its tip's")     \
  X(Mat, frame_placement, "n_frames x 12: those frames in their joints, rotation row by row then translation")       \
  X(Ints, normal_index, "panels: the axis of each panel's root frame along the panel's normal")
  SPACEBOT_SPEC_STRUCT(TipSpec, SPACEBOT_TIP_SPEC)

  /// The whole trial: what spacebot.sim.engine.loop_spec builds and the Loop runs.
#define SPACEBOT_TRIAL_SPEC(X)                                                                                       \
  X(long, n_rows, "control instants logged, n_steps + 1")                                                            \
  X(double, control_period_s, "the control period dt [s]")                                                           \
  X(double, divergence_rate, "spacebot.sim.setup.DIVERGENCE_RATE: a velocity component above it diverged")           \
  X(PlantSpec, plant, "the simulated robot")                                                                         \
  X(ControlSpec, control, "the controller")                                                                          \
  X(EstimatorKind, estimator_kind, "what estimates phi_f, phidot_f: eq. (19) (estimator) or the observer")           \
  X(EstimatorSpec, estimator, "the eq. (19) estimator")                                                              \
  X(ObserverSpec, observer, "the model-based observer (empty matrices when it does not run)")                        \
  X(SensorSpec, sensors, "the sensors and their noise")                                                              \
  X(TipSpec, tip, "the tip deflection logged")                                                                       \
  X(Mat, xdot_des_next, "n_rows x task rows: the desired end-point velocity at t_k + dt [m/s, rad/s]")             \
  X(Mat, x_des_next, "n_rows x 3: the desired end-point position at t_k + dt, world axes [m]")                       \
  X(Ints, moving, "n_rows: 1 where t_k + dt is inside the move (t_k + dt < t_f), else 0 (setup.TrialSetup.moving)")
  SPACEBOT_SPEC_STRUCT(TrialSpec, SPACEBOT_TRIAL_SPEC)

  // ---------------------------------------------------------------------------------------------
  // The logged arrays (spacebot.sim.log.ENGINE_FIELDS): name and width, in n_q, n_v, n_arm, n_app, n_ft, n_tip

  /// Log dimensions of a trial.
  struct LogDims
  {
    Index nq = 0, nv = 0, n_arm = 0, n_app = 0, n_ft = 0, n_tip = 0;
  };

#define SPACEBOT_LOG_FIELDS(X)                                                                                       \
  X(q, d.nq)                                                                                                         \
  X(v, d.nv)                                                                                                         \
  X(x_e, 3)                                                                                                          \
  X(xdot_e, 3)                                                                                                       \
  X(phi_f_est, d.n_app)                                                                                              \
  X(phidot_f_est, d.n_app)                                                                                           \
  X(tau_ft, d.n_ft)                                                                                                  \
  X(base_attitude, 3)                                                                                                \
  X(qdot_m_cmd, d.n_arm)                                                                                             \
  X(tau_m, d.n_arm)                                                                                                  \
  X(momentum, 6)                                                                                                     \
  X(tip_deflection, d.n_tip)

  /// Row-major views of the log arrays (one row per control instant), owned by the caller.
  struct LogBuffers
  {
#define SPACEBOT_LOG_DECLARE(name, width) double * name = nullptr;
    SPACEBOT_LOG_FIELDS(SPACEBOT_LOG_DECLARE)
#undef SPACEBOT_LOG_DECLARE

    /// f(name, slot, width) for each logged array, in order.
    template<class F>
    void visit(const LogDims & d, F && f)
    {
#define SPACEBOT_LOG_VISIT(name, width) f(#name, name, Index(width));
      SPACEBOT_LOG_FIELDS(SPACEBOT_LOG_VISIT)
#undef SPACEBOT_LOG_VISIT
    }
  };

  /// The names and widths of the logged arrays.
  inline std::vector<std::pair<std::string, Index>> log_fields(const LogDims & dims)
  {
    std::vector<std::pair<std::string, Index>> out;
    LogBuffers().visit(dims, [&](const char * name, double *, Index width) { out.emplace_back(name, width); });
    return out;
  }

  // ---------------------------------------------------------------------------------------------
  // Checks of a spec's sizes, naming the field

  inline void expect_size(const std::string & field, Index got, Index want)
  {
    if (got != want)
      throw SpecError(
        "spec field " + field + " has " + std::to_string(got) + " values, expected " + std::to_string(want));
  }

  inline void expect_shape(const std::string & field, const Mat & m, Index rows, Index cols)
  {
    if (m.rows() != rows || m.cols() != cols)
      throw SpecError(
        "spec field " + field + " is " + std::to_string(m.rows()) + " x " + std::to_string(m.cols()) + ", expected "
        + std::to_string(rows) + " x " + std::to_string(cols));
  }

  /// Indices checked to lie in [0, bound).
  inline std::vector<Index> indices(const std::string & field, const Ints & values, Index bound)
  {
    std::vector<Index> out;
    for (long i : values)
    {
      if (i < 0 || i >= bound)
        throw SpecError(
          "spec field " + field + ": index " + std::to_string(i) + " is outside 0.." + std::to_string(bound - 1));
      out.push_back(Index(i));
    }
    return out;
  }
} // namespace spacebot
