// spacebot_loop_bench: the compiled loop (loop.hpp) as a standalone executable, for `spacebot bench`.
//
//   spacebot_loop_bench SPEC_FILE REPEATS [--profile]
//
// SPEC_FILE is a TrialSpec in its text form (spec_text.hpp's write_text, written by spacebot.apps.bench
// through the extension's TrialSpec.to_text): the very spec the compiled engine runs. The whole trial
// is run REPEATS times; printed as one JSON object: the wall time of each run per control step, the
// phase breakdown of the last run (with --profile), the final state and the hash of the sources.
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "loop.hpp"
#include "spec_text.hpp"

#ifndef SPACEBOT_SOURCE_HASH
  #error "SPACEBOT_SOURCE_HASH (the hash of the sources) is set by CMakeLists.txt"
#endif

int main(int argc, char ** argv)
{
  if (argc < 3)
  {
    std::fprintf(stderr, "usage: %s SPEC_FILE REPEATS [--profile]\n", argv[0]);
    return 2;
  }
  try
  {
    const auto spec = spacebot::read_text_file<spacebot::TrialSpec>(argv[1]);
    const int repeats = std::atoi(argv[2]);
    const bool profile = argc > 3 && std::string(argv[3]) == "--profile";
    spacebot::Loop loop(spec);
    std::vector<std::vector<double>> buffers;
    loop.log.visit(
      loop.dims(),
      [&](const char *, double *& slot, spacebot::Index width)
      {
        buffers.emplace_back(size_t(loop.n_rows * width), 0.0);
        slot = buffers.back().data();
      });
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
    std::printf("], \"phase_us_per_step\": {");
    for (int p = 0; p < spacebot::N_PHASES; ++p)
      std::printf("%s\"%s\": %.6g", p ? ", " : "", spacebot::PHASE_NAMES[p], loop.phase_ns[p] / 1e3 / n_steps);
    std::printf("}, \"diverged_at\": %ld, \"final_q\": [", loop.diverged_at);
    for (spacebot::Index i = 0; i < loop.nq; ++i)
      std::printf("%s%.17g", i ? ", " : "", loop.q()[i]);
    std::printf("], \"source_hash\": \"%s\"}\n", SPACEBOT_SOURCE_HASH);
  }
  catch (const std::exception & e)
  {
    std::fprintf(stderr, "spacebot_loop_bench: %s\n", e.what());
    return 1;
  }
  return 0;
}
