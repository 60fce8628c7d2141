// spacebot_loop_bench: the compiled loop (loop.hpp) as a standalone executable, for `spacebot bench`.
//
//   spacebot_loop_bench SPEC_FILE REPEATS [--profile]
//
// SPEC_FILE has one entry per line, `name count v1 ... vcount` (written by spacebot.apps.bench). The
// whole trial is run REPEATS times; printed as one JSON object: the wall time of each run per
// control step, the phase breakdown of the last run (with --profile) and the final state.
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <string>
#include <vector>

#include "loop.hpp"

namespace
{
  spacebot::Spec read_spec(const char * path)
  {
    std::ifstream in(path);
    if (!in)
      throw std::runtime_error(std::string("cannot read ") + path);
    spacebot::Spec spec;
    std::string key, token;
    while (in >> key)
    {
      long n = 0;
      if (!(in >> n) || n < 0)
        throw std::runtime_error("bad count for " + key);
      auto & values = spec[key];
      values.resize(size_t(n));
      for (long i = 0; i < n; ++i)
      {
        if (!(in >> token))
          throw std::runtime_error("truncated entry " + key);
        values[size_t(i)] = std::strtod(token.c_str(), nullptr); // also reads inf and nan
      }
    }
    return spec;
  }
} // namespace

int main(int argc, char ** argv)
{
  if (argc < 3)
  {
    std::fprintf(stderr, "usage: %s SPEC_FILE REPEATS [--profile]\n", argv[0]);
    return 2;
  }
  try
  {
    const spacebot::Spec spec = read_spec(argv[1]);
    const int repeats = std::atoi(argv[2]);
    const bool profile = argc > 3 && std::string(argv[3]) == "--profile";
    spacebot::Loop loop(spec);
    const auto fields = spacebot::log_fields(loop.nq, loop.nv, loop.n_arm, loop.n_app, loop.n_ft);
    std::vector<std::vector<double>> buffers;
    for (const auto & field : fields)
      buffers.emplace_back(size_t(loop.n_rows * field.second), 0.0);
    auto & log = loop.log;
    double ** slots[] = {&log.q,      &log.v,             &log.x_e,        &log.xdot_e,
                         &log.phi_f_est, &log.phidot_f_est, &log.tau_ft,     &log.base_attitude,
                         &log.qdot_m_cmd, &log.tau_m,        &log.momentum};
    for (size_t i = 0; i < buffers.size(); ++i)
      *slots[i] = buffers[i].data();
    const double n_steps = double(loop.n_rows - 1);
    std::vector<double> us_per_step;
    for (int r = 0; r < repeats; ++r)
    {
      loop.reset();
      loop.profile = profile;
      const auto t0 = std::chrono::steady_clock::now();
      loop.run(loop.n_rows);
      const auto t1 = std::chrono::steady_clock::now();
      us_per_step.push_back(std::chrono::duration<double, std::micro>(t1 - t0).count() / n_steps);
    }
    std::printf("{\"us_per_step\": [");
    for (size_t i = 0; i < us_per_step.size(); ++i)
      std::printf("%s%.6g", i ? ", " : "", us_per_step[i]);
    std::printf("], \"phase_us_per_step\": {\"sense\": %.6g, \"dynamics\": %.6g, \"law\": %.6g, \"plant\": %.6g}",
                loop.phase_ns[0] / 1e3 / n_steps, loop.phase_ns[1] / 1e3 / n_steps, loop.phase_ns[2] / 1e3 / n_steps,
                loop.phase_ns[3] / 1e3 / n_steps);
    std::printf(", \"diverged_at\": %ld, \"final_q\": [", loop.diverged_at);
    for (spacebot::Index i = 0; i < loop.nq; ++i)
      std::printf("%s%.17g", i ? ", " : "", loop.q()[i]);
    std::printf("]}\n");
  }
  catch (const std::exception & e)
  {
    std::fprintf(stderr, "spacebot_loop_bench: %s\n", e.what());
    return 1;
  }
  return 0;
}
