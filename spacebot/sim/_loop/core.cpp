// spacebot.sim._loop._core: the compiled loop (loop.hpp and its parts) as a Python extension, bound with nanobind.
//
// The spec structs of spec.hpp are bound field by field from their one field list (def_rw), each with
// a keyword constructor that refuses a missing, unknown or mistyped field by name. spacebot.sim.engine
// builds a TrialSpec, binds the log arrays and calls Loop.run() in chunks. The submodule `twins` holds
// each C++ class that has a Python twin, for tests/sim/test_compiled_components.py.
#include <optional>
#include <tuple>

#include <nanobind/nanobind.h>
#include <nanobind/eigen/dense.h>
#include <nanobind/ndarray.h>
#include <nanobind/stl/optional.h>
#include <nanobind/stl/pair.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/tuple.h>
#include <nanobind/stl/vector.h>

#include "loop.hpp"
#include "spec_text.hpp"

#ifndef SPACEBOT_SOURCE_HASH
  #error "SPACEBOT_SOURCE_HASH (the hash of the sources, spacebot.sim.extension.source_hash) is set by CMakeLists.txt"
#endif

namespace nb = nanobind;
using namespace nb::literals;

namespace
{
  using Array2 = nb::ndarray<double, nb::ndim<2>, nb::c_contig, nb::device::cpu>;

  /// The keyword constructor of spec struct T: every field given, by name, with its type.
  template<class T>
  void keyword_init(nb::class_<T> & cls, const char * name)
  {
    cls.def(
      "__init__",
      [name](T * self, nb::kwargs kwargs)
      {
        T value;
        std::vector<std::string> missing;
        size_t used = 0;
        T::visit(
          value,
          [&](const char * field, auto & slot)
          {
            using V = std::remove_reference_t<decltype(slot)>;
            if (!kwargs.contains(field))
            {
              missing.push_back(field);
              return;
            }
            nb::handle given = kwargs[field];
            if (!nb::try_cast<V>(given, slot))
              throw nb::type_error((std::string(name) + "." + field + ": cannot take a "
                                    + nb::cast<std::string>(nb::type_name(given.type())))
                                     .c_str());
            ++used;
          });
        if (!missing.empty())
        {
          std::string names;
          for (const auto & m : missing)
            names += (names.empty() ? "" : ", ") + m;
          throw nb::type_error((std::string(name) + " is missing " + names).c_str());
        }
        if (used != kwargs.size())
          for (auto item : kwargs)
          {
            const std::string key = nb::cast<std::string>(item.first);
            bool known = false;
            T::visit(value, [&](const char * field, auto &) { known = known || key == field; });
            if (!known)
              throw nb::type_error((std::string(name) + " has no field " + key).c_str());
          }
        new (self) T(std::move(value));
      },
      "Every field by keyword (see FIELDS); a missing, unknown or mistyped one is a TypeError.");
    std::vector<std::string> fields;
    T value;
    T::visit(value, [&](const char * field, auto &) { fields.emplace_back(field); });
    cls.attr("FIELDS") = nb::cast(fields);
  }

  /// The Python enum of a kind of spec.hpp, its values by their names (EnumInfo).
  template<class E>
  void bind_enum(nb::module_ & m)
  {
    using Info = spacebot::EnumInfo<E>;
    nb::enum_<E> cls(m, Info::type, Info::doc);
    for (int i = 0; i < Info::count; ++i)
      cls.value(Info::names[i], E(i));
  }

#define SPACEBOT_DEF_RW(type, name, doc) cls.def_rw(#name, &Self::name, doc);
#define SPACEBOT_BIND_SPEC(module, Name, FIELDS, doc)                                                               \
  {                                                                                                                  \
    using Self = spacebot::Name;                                                                                     \
    nb::class_<Self> cls(module, #Name, doc);                                                                        \
    keyword_init(cls, #Name);                                                                                        \
    FIELDS(SPACEBOT_DEF_RW)                                                                                          \
  }

  /// The loop with the log arrays it writes into (kept alive here while bound).
  struct PyLoop
  {
    spacebot::Loop loop;
    std::vector<Array2> arrays;

    explicit PyLoop(const spacebot::TrialSpec & spec)
    : loop(spec)
    {
    }

    /// bind(**arrays): every logged array by name, each float64, C-contiguous, n_rows × its width.
    void bind(nb::kwargs given)
    {
      std::vector<Array2> kept;
      spacebot::LogBuffers buffers;
      size_t used = 0;
      buffers.visit(
        loop.dims(),
        [&](const char * name, double *& slot, spacebot::Index width)
        {
          if (!given.contains(name))
            throw nb::type_error((std::string("Loop.bind is missing the log array ") + name).c_str());
          Array2 array;
          if (!nb::try_cast(given[name], array, false))
            throw nb::type_error(
              (std::string("log array ") + name + " must be a 2-D C-contiguous float64 numpy array").c_str());
          if (array.shape(0) != size_t(loop.n_rows) || array.shape(1) != size_t(width))
            throw nb::value_error(
              (std::string("log array ") + name + " must have shape (" + std::to_string(loop.n_rows) + ", "
               + std::to_string(width) + ")")
                .c_str());
          slot = array.data();
          kept.push_back(array);
          ++used;
        });
      if (used != given.size())
        throw nb::type_error("Loop.bind got arrays the loop does not write (see LOG_FIELDS)");
      loop.log = buffers;
      arrays = std::move(kept);
    }

    long run(long k_stop)
    {
      if (arrays.empty())
        throw nb::value_error("bind the log arrays (Loop.bind(**arrays)) before run()");
      nb::gil_scoped_release release;
      return long(loop.run(spacebot::Index(k_stop)));
    }
  };

  void bind_twins(nb::module_ & m)
  {
    using namespace spacebot;
    m.doc() = "The C++ classes that have a Python twin, each usable alone (tests/sim/test_compiled_components.py).";

    nb::class_<Plant>(m, "Plant", "spacebot.sim.plant.Plant")
      .def(nb::init<const PlantSpec &, double>(), "spec"_a, "control_period_s"_a)
      .def_rw("q", &Plant::q)
      .def_rw("v", &Plant::v)
      .def_rw("integral", &Plant::integral, "The velocity loop's integral of the rate error per arm joint [rad].")
      .def("step", [](Plant & self, const Vec & cmd) { return Vec(self.step(cmd)); }, "qdot_m_cmd"_a,
           "One control period (RK4 on the manifold); returns the mean arm torques tau_m.")
      .def(
        "accelerations",
        [](Plant & self, const Vec & q, const Vec & v, const Vec & a_m)
        {
          Vec acc(self.model.nv), tau(self.n_arm());
          self.accelerations(q, v, a_m, acc, tau);
          return std::make_pair(acc, tau);
        },
        "q"_a, "v"_a, "a_m"_a, "The full acceleration and the arm torques for prescribed a_m (eq. 4).");

    nb::class_<Sensors>(m, "Sensors", "spacebot.sim.sensors.SensorSuite: the read of every channel the loop uses.")
      .def(nb::init<const SensorSpec &, Index, Index, Index, double>(), "spec"_a, "n_rows"_a, "n_arm"_a, "n_ft"_a,
           "control_period_s"_a)
      .def("reset", &Sensors::reset, "Before the first read: the walks at zero, the rate's window empty.")
      .def(
        "read",
        [](Sensors & self, Index k, const Vec & phi_m, const Vec & phidot_m, const Vec & attitude, const Vec & tau_ft)
        {
          if (k < 0 || k >= self.rows())
            throw SpecError("k must be in [0, n_rows)");
          expect_size("phi_m", phi_m.size(), self.phi_m.size());
          expect_size("phidot_m", phidot_m.size(), self.phidot_m.size());
          expect_size("attitude", attitude.size(), 3);
          expect_size("tau_ft", tau_ft.size(), self.tau_ft.size());
          self.read(k, phi_m, phidot_m, Eigen::Vector3d(attitude), tau_ft);
          return nb::make_tuple(Vec(self.phi_m), Vec(self.phidot_m), Vec(self.attitude), Vec(self.tau_ft));
        },
        "k"_a, "phi_m"_a, "phidot_m"_a, "attitude"_a, "tau_ft"_a,
        "Read k from the true values: (phi_m, phidot_m, attitude, tau_ft) as the loop sees them.")
      .def(
        "mocap",
        [](Sensors & self, Index k, const Eigen::Vector3d & position, const Eigen::Vector3d & rpy)
        {
          if (k < 0 || k >= self.rows())
            throw SpecError("k must be in [0, n_rows)");
          self.mocap(k, position, rpy);
          return nb::make_tuple(Vec(self.mocap_position), Vec(self.mocap_attitude));
        },
        "k"_a, "position"_a, "rpy"_a, "SensorSuite.mocap_read of the frame held at read k, its true pose given.");

    nb::class_<Laws>(m, "Laws", "The laws of spacebot.control on the model's blocks.")
      .def(nb::init<const LawSpec &, double>(), "spec"_a, "control_period_s"_a)
      .def(
        "damped_pinv",
        [](Laws & self, const Mat & A, double threshold, double max_damping)
        {
          Mat out;
          self.damped_pinv(A, threshold, max_damping, out);
          return out;
        },
        "A"_a, "threshold"_a, "max_damping"_a)
      .def(
        "row_pinv",
        [](Laws & self, const Mat & A)
        {
          Mat out;
          self.row_pinv(A, out);
          return out;
        },
        "A"_a)
      .def(
        "suppression_pinv",
        [](Laws & self, const Mat & A)
        {
          Mat out;
          self.suppression_pinv(A, out);
          return out;
        },
        "A"_a)
      .def("rigid", [](Laws & self, const Mat & J_gm, const Vec & xdot) { return Vec(self.rigid(J_gm, xdot)); },
           "J_gm"_a, "xdot_des"_a, "Eq. (25).")
      .def(
        "suppression",
        [](Laws & self, const Mat & H_fm, const Vec & c_f, const Vec & phidot_m, const Vec & phidot_f)
        { return Vec(self.suppression(H_fm, c_f, phidot_m, phidot_f)); },
        "H_hat_fm"_a, "c_hat_f"_a, "phidot_m"_a, "phidot_f"_a, "Eq. (17).")
      .def(
        "simultaneous",
        [](Laws & self, const Mat & J_gm, const Mat & J_gf, const Mat & H_fm, const Vec & c_f, const Vec & phidot_m,
           const Vec & phidot_f, const Vec & xdot, const Vec & phiddot_a, const Mat & H_f, const Vec & grad_gamma)
        { return Vec(self.simultaneous(J_gm, J_gf, H_fm, c_f, phidot_m, phidot_f, xdot, phiddot_a, H_f, grad_gamma)); },
        "J_gm"_a, "J_gf"_a, "H_hat_fm"_a, "c_hat_f"_a, "phidot_m"_a, "phidot_f"_a, "xdot_des"_a,
        "phiddot_a"_a = Vec(), "H_hat_f"_a = Mat(), "grad_gamma"_a = Vec(),
        "Eq. (18), with the authority term phiddot_a in its null space (empty: none); H_hat_f (empty: D_c as set)\n"
        "bounds D_c in the authority null space (control.bandwidth_limited_gain); grad_gamma (empty: none) adds\n"
        "control.authority_damper.")
      .def("bandwidth_limited_gain", [](Laws & self, const Mat & H_f, double gamma)
           { return self.bandwidth_limited_gain(H_f, gamma); }, "H_hat_f"_a, "gamma"_a,
           "control.bandwidth_limited_gain.")
      .def(
        "reactionless",
        [](Laws & self, const Mat & J_gm, const Mat & J_gf, const Mat & H_fm, const Vec & c_f, const Vec & phidot_m,
           const Vec & phidot_f, const Vec & xdot, bool moving, const Vec & phiddot_a, const Mat & H_f)
        { return Vec(self.reactionless(J_gm, J_gf, H_fm, c_f, phidot_m, phidot_f, xdot, moving, phiddot_a, H_f)); },
        "J_gm"_a, "J_gf"_a, "H_hat_fm"_a, "c_hat_f"_a, "phidot_m"_a, "phidot_f"_a, "xdot_des"_a, "moving"_a,
        "phiddot_a"_a = Vec(), "H_hat_f"_a = Mat(),
        "control.reactionless_control; after the move (eq. 18) with the authority term phiddot_a (empty: none) and\n"
        "H_hat_f (empty: D_c as set).")
      .def("authority", [](Laws & self, double gamma, const Vec & grad) { return Vec(self.authority(gamma, grad)); },
           "gamma"_a, "grad_gamma"_a, "control.authority_acceleration.");

    nb::class_<Controller>(m, "Controller", "spacebot.control.Controller: the model evaluation and the law.")
      .def(nb::init<const ControlSpec &, double>(), "spec"_a, "control_period_s"_a)
      .def("set_state", &Controller::set_state, "q"_a, "v"_a)
      .def(
        "model_state",
        [](Controller & self, const Eigen::Vector3d & attitude, const Vec & phi_m, const Vec & phidot_m,
           const Vec & phidot_f)
        {
          self.model_state(attitude, phi_m, phidot_m, phidot_f);
          return std::make_pair(Vec(self.q()), Vec(self.v()));
        },
        "base_attitude"_a, "phi_m"_a, "phidot_m"_a, "phidot_f"_a)
      .def("coupled_dynamics", &Controller::coupled_dynamics, "zero_momentum"_a = false, "Eq. (6)-(11).")
      .def(
        "end_point",
        [](Controller & self, const Eigen::Vector3d & position, const Eigen::Vector3d & rpy, const Vec & phi_m)
        {
          expect_size("phi_m", phi_m.size(), self.arm_joints());
          return Vec(self.end_point(position, rpy, phi_m));
        },
        "base_position"_a, "base_attitude"_a, "phi_m"_a, "Controller.end_point: x_hat at the base pose and phi_m.")
      .def("authority_at", &Controller::authority_at, "q"_a, "dynamics.null_space_authority at q (v = 0).")
      .def("authority_gradient", [](Controller & self) { return Vec(self.authority_gradient()); },
           "dynamics.null_space_gamma_gradient at the model state.")
      .def("law", [](Controller & self, const Vec & phidot_m, const Vec & phidot_f, const Vec & xdot, bool moving)
           { return Vec(self.law(phidot_m, phidot_f, xdot, moving)); }, "phidot_m"_a, "phidot_f"_a, "xdot_des"_a,
           "moving"_a = true)
      .def_prop_ro("q", [](const Controller & self) { return Vec(self.q()); })
      .def_prop_ro("v", [](const Controller & self) { return Vec(self.v()); })
      .def_prop_ro("H_hat", [](const Controller & self) { return Mat(self.H_hat_()); })
      .def_prop_ro("c_hat", [](const Controller & self) { return Vec(self.c_hat_()); })
      .def_prop_ro("J_g", [](const Controller & self) { return Mat(self.J_g_()); });

    nb::class_<Estimator>(m, "Estimator", "spacebot.estimator.AppendageEstimator")
      .def(nb::init<const EstimatorSpec &>(), "spec"_a)
      .def("reset", &Estimator::reset)
      .def(
        "update",
        [](Estimator & self, const Vec & tau_ft)
        {
          expect_size("tau_ft", tau_ft.size(), self.phi.size());
          self.update(tau_ft);
          return std::make_pair(Vec(self.phi), Vec(self.phidot));
        },
        "tau_ft"_a, "(phi_f, phidot_f): eq. (19) and the low-passed difference.");

    nb::class_<Observer>(m, "Observer", "spacebot.observer.ModalObserver")
      .def(nb::init<const ObserverSpec &, Index, Index, Index, double>(), "spec"_a, "n_app"_a, "n_ft"_a, "n_arm"_a,
           "control_period_s"_a)
      .def("reset", &Observer::reset)
      .def("set_inertia", [](Observer & self, const Mat & M) { self.set_inertia(M); }, "inertia_kg_m2"_a)
      .def(
        "update",
        [](Observer & self, const Vec & tau_ft, std::optional<Vec> arm_accel, std::optional<Mat> coupling,
           std::optional<Vec> c_hat_f)
        {
          if (coupling)
            self.coupling = *coupling;
          self.has_c_hat_f = bool(c_hat_f);
          if (c_hat_f)
            self.c_hat_f = *c_hat_f;
          self.update(tau_ft, arm_accel ? &*arm_accel : nullptr);
          const Index n = self.appendage_joints();
          return std::make_pair(Vec(self.x.head(n)), Vec(self.x.segment(n, n)));
        },
        "tau_ft"_a, "arm_accel"_a = nb::none(), "coupling"_a = nb::none(), "c_hat_f"_a = nb::none())
      .def_prop_ro("x", [](const Observer & self) { return Vec(self.x); })
      .def_prop_ro("P", [](const Observer & self) { return Mat(self.P); })
      .def_prop_ro("F", [](const Observer & self) { return Mat(self.F); })
      .def_prop_ro("G", [](const Observer & self) { return Mat(self.G); })
      .def_prop_ro("Q", [](const Observer & self) { return Mat(self.Q); });
  }
} // namespace

NB_MODULE(_core, m)
{
  using namespace spacebot;
  m.doc() = "The compiled 500 Hz loop of spacebot (see spacebot.sim.engine); Pinocchio header-only.";
  m.attr("SOURCE_HASH") = SPACEBOT_SOURCE_HASH;
  m.attr("PINOCCHIO_VERSION") = PINOCCHIO_VERSION;
  m.attr("EIGEN_VERSION") = std::to_string(EIGEN_WORLD_VERSION) + "." + std::to_string(EIGEN_MAJOR_VERSION) + "."
                            + std::to_string(EIGEN_MINOR_VERSION);
  m.attr("PHASES") = nb::cast(std::vector<std::string>(PHASE_NAMES, PHASE_NAMES + N_PHASES));
  std::vector<std::string> names;
  for (const auto & field : log_fields(LogDims{}))
    names.push_back(field.first);
  m.attr("LOG_FIELDS") = nb::cast(names);
  m.def(
    "log_widths",
    [](Index nq, Index nv, Index n_arm, Index n_app, Index n_ft, Index n_tip)
    {
      std::vector<std::pair<std::string, Index>> out = log_fields(LogDims{nq, nv, n_arm, n_app, n_ft, n_tip});
      return out;
    },
    "nq"_a, "nv"_a, "n_arm"_a, "n_app"_a, "n_ft"_a, "n_tip"_a, "(name, width) of each logged array, in order.");

  nb::register_exception_translator(
    [](const std::exception_ptr & p, void *)
    {
      try
      {
        std::rethrow_exception(p);
      }
      catch (const SpecError & e)
      {
        PyErr_SetString(PyExc_ValueError, e.what());
      }
    });

  bind_enum<JointType>(m);
  bind_enum<RootJoint>(m);
  bind_enum<ServoKind>(m);
  bind_enum<LawKind>(m);
  bind_enum<NullSpace>(m);
  bind_enum<Feedback>(m);
  bind_enum<RateReference>(m);
  bind_enum<EstimatorKind>(m);
  bind_enum<TipKind>(m);
  SPACEBOT_BIND_SPEC(m, ModelSpec, SPACEBOT_MODEL_SPEC, "A robot's Pinocchio model, joint by joint.")
  SPACEBOT_BIND_SPEC(m, ServoSpec, SPACEBOT_SERVO_SPEC, "spacebot.sim.config.ServoConfig.")
  SPACEBOT_BIND_SPEC(m, PlantSpec, SPACEBOT_PLANT_SPEC, "spacebot.sim.plant.Plant's robot and servo.")
  SPACEBOT_BIND_SPEC(m, LawSpec, SPACEBOT_LAW_SPEC, "The law, its gains and the constants of spacebot.control.")
  SPACEBOT_BIND_SPEC(m, ControlSpec, SPACEBOT_CONTROL_SPEC, "spacebot.control.Controller: its model and law.")
  SPACEBOT_BIND_SPEC(m, EstimatorSpec, SPACEBOT_ESTIMATOR_SPEC, "spacebot.estimator.AppendageEstimator.")
  SPACEBOT_BIND_SPEC(m, ChannelSpec, SPACEBOT_CHANNEL_SPEC, "One sensor channel and its drawn noise.")
  SPACEBOT_BIND_SPEC(m, SensorSpec, SPACEBOT_SENSOR_SPEC, "spacebot.sim.sensors.SensorSuite's channels.")
  SPACEBOT_BIND_SPEC(m, ObserverSpec, SPACEBOT_OBSERVER_SPEC, "spacebot.observer.ModalObserver at the start.")
  SPACEBOT_BIND_SPEC(m, TipSpec, SPACEBOT_TIP_SPEC, "spacebot.sim.log.TipGeometry: the tip deflection logged.")
  {
    using Self = TrialSpec;
    nb::class_<Self> cls(m, "TrialSpec", "The whole trial, as spacebot.sim.engine.loop_spec builds it.");
    keyword_init(cls, "TrialSpec");
    SPACEBOT_TRIAL_SPEC(SPACEBOT_DEF_RW)
    cls.def("to_text", &write_text<TrialSpec>, "The text form the standalone benchmark reads.")
      .def_static("from_text", &read_text<TrialSpec>, "text"_a, "The spec of to_text's text.");
  }

  nb::class_<PyLoop>(m, "Loop", "One trial of the loop: build from a TrialSpec, bind the log arrays, run in chunks.")
    .def(nb::init<const TrialSpec &>(), "spec"_a)
    .def("bind", &PyLoop::bind, "Write the log into these arrays, one keyword per LOG_FIELDS entry.")
    .def("run", &PyLoop::run, "k_stop"_a, "Run control instants k ... k_stop - 1 (or to a divergence); returns the new k.")
    .def("reset", [](PyLoop & self) { self.loop.reset(); }, "Back to the initial state, k = 0.")
    .def_prop_ro("k", [](const PyLoop & self) { return long(self.loop.k); })
    .def_prop_ro("n_rows", [](const PyLoop & self) { return long(self.loop.n_rows); })
    .def_prop_ro("diverged_at", [](const PyLoop & self) { return self.loop.diverged_at; })
    .def_prop_ro("q", [](const PyLoop & self) { return Vec(self.loop.q()); })
    .def_prop_ro("v", [](const PyLoop & self) { return Vec(self.loop.v()); })
    .def_prop_rw(
      "profile", [](const PyLoop & self) { return self.loop.profile; },
      [](PyLoop & self, bool on) { self.loop.profile = on; }, "Accumulate the time of each phase (phase_ns).")
    .def_prop_ro(
      "phase_ns",
      [](const PyLoop & self) { return std::vector<double>(self.loop.phase_ns, self.loop.phase_ns + N_PHASES); },
      "Nanoseconds spent in each of PHASES since the last reset.");

  nb::module_ twins = m.def_submodule("twins");
  bind_twins(twins);
}
