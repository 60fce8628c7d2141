// spacebot.sim._loop._core: the compiled loop (loop.hpp) as a Python extension, bound with nanobind.
//
// spacebot.sim.engine builds the spec and the log arrays, binds the arrays, and calls run() in chunks.
#include <iterator>

#include <nanobind/nanobind.h>
#include <nanobind/eigen/dense.h>
#include <nanobind/ndarray.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/vector.h>

#include "loop.hpp"

namespace nb = nanobind;

namespace
{
  using Array1 = nb::ndarray<const double, nb::ndim<1>, nb::c_contig, nb::device::cpu>;
  using Array2 = nb::ndarray<double, nb::ndim<2>, nb::c_contig, nb::device::cpu>;

  spacebot::Spec to_spec(const nb::dict & entries)
  {
    spacebot::Spec spec;
    for (auto item : entries)
    {
      const std::string key = nb::cast<std::string>(item.first);
      Array1 values;
      if (!nb::try_cast(item.second, values))
        throw nb::type_error(("loop spec entry '" + key + "' must be a 1-D C-contiguous float64 array").c_str());
      spec[key].assign(values.data(), values.data() + values.shape(0));
    }
    return spec;
  }

  /// The loop with the log arrays it writes into (kept alive here while bound).
  struct PyLoop
  {
    spacebot::Loop loop;
    std::map<std::string, Array2> arrays;

    explicit PyLoop(const nb::dict & spec)
    : loop(to_spec(spec))
    {
    }

    void bind(const std::string & name, Array2 array)
    {
      const auto fields = spacebot::log_fields(loop.nq, loop.nv, loop.n_arm, loop.n_app, loop.n_ft);
      for (const auto & [field, width] : fields)
        if (field == name)
        {
          if (array.shape(0) != size_t(loop.n_rows) || array.shape(1) != size_t(width))
            throw nb::value_error(
              ("log array '" + name + "' must have shape (" + std::to_string(loop.n_rows) + ", "
               + std::to_string(width) + ")")
                .c_str());
          double * data = array.data();
          auto & log = loop.log;
          double ** slot = name == "q"              ? &log.q
                           : name == "v"            ? &log.v
                           : name == "x_e"          ? &log.x_e
                           : name == "xdot_e"       ? &log.xdot_e
                           : name == "phi_f_est"    ? &log.phi_f_est
                           : name == "phidot_f_est" ? &log.phidot_f_est
                           : name == "tau_ft"       ? &log.tau_ft
                           : name == "base_attitude" ? &log.base_attitude
                           : name == "qdot_m_cmd"   ? &log.qdot_m_cmd
                           : name == "tau_m"        ? &log.tau_m
                                                    : &log.momentum;
          *slot = data;
          arrays[name] = array;
          return;
        }
      std::string names;
      for (const auto & field : fields)
        names += (names.empty() ? "" : ", ") + field.first;
      throw nb::value_error(("unknown log array '" + name + "'; the loop writes " + names).c_str());
    }

    long run(long k_stop)
    {
      if (arrays.size() != spacebot::log_fields(0, 0, 0, 0, 0).size())
        throw nb::value_error("bind every log array (spacebot.sim._loop._core.LOG_FIELDS) before run()");
      nb::gil_scoped_release release;
      return long(loop.run(spacebot::Index(k_stop)));
    }
  };
} // namespace

NB_MODULE(_core, m)
{
  m.doc() = "The compiled 500 Hz loop of spacebot (see spacebot.sim.engine); Pinocchio header-only.";
  std::vector<std::string> names;
  for (const auto & field : spacebot::log_fields(0, 0, 0, 0, 0))
    names.push_back(field.first);
  m.attr("LOG_FIELDS") = nb::cast(names);
  m.attr("FEATURES") = nb::cast(std::vector<std::string>(spacebot::FEATURES, std::end(spacebot::FEATURES)));
  m.attr("PINOCCHIO_VERSION") = PINOCCHIO_VERSION;
  m.attr("EIGEN_VERSION") = std::to_string(EIGEN_WORLD_VERSION) + "." + std::to_string(EIGEN_MAJOR_VERSION) + "."
                            + std::to_string(EIGEN_MINOR_VERSION);

  nb::class_<PyLoop>(m, "Loop", "One trial of the loop: build from a spec, bind the log arrays, run in chunks.")
    .def(nb::init<const nb::dict &>(), nb::arg("spec"))
    .def("bind", &PyLoop::bind, nb::arg("name"), nb::arg("array").noconvert(),
         "Write log field `name` into `array` (float64, C-contiguous, n_rows x width).")
    .def("run", &PyLoop::run, nb::arg("k_stop"),
         "Run control instants k ... k_stop - 1 (or to a divergence); returns the new k.")
    .def("reset", [](PyLoop & self) { self.loop.reset(); }, "Back to the initial state, k = 0.")
    .def_prop_ro("k", [](const PyLoop & self) { return long(self.loop.k); })
    .def_prop_ro("n_rows", [](const PyLoop & self) { return long(self.loop.n_rows); })
    .def_prop_ro("diverged_at", [](const PyLoop & self) { return self.loop.diverged_at; })
    .def_prop_ro("q", [](const PyLoop & self) { return Eigen::VectorXd(self.loop.q()); })
    .def_prop_ro("v", [](const PyLoop & self) { return Eigen::VectorXd(self.loop.v()); })
    .def_prop_rw(
      "profile", [](const PyLoop & self) { return self.loop.profile; },
      [](PyLoop & self, bool on) { self.loop.profile = on; }, "Accumulate the time of each phase (phase_ns).")
    .def_prop_ro(
      "phase_ns",
      [](const PyLoop & self)
      {
        return std::vector<double>(self.loop.phase_ns, self.loop.phase_ns + spacebot::N_PHASES);
      },
      "Nanoseconds spent in sense, dynamics, law, plant since the last reset.");
}
