// Command-line flags for every loopmap binary but loopmapd (server/loopmapd.cc
// declares its own the same way): CLI11 options, typed, their defaults shown
// by --help, malformed values refused by flag name.
//
//   AddChoice   a flag whose words map onto a typed value (an enum, a bool).
//   AtLeast, InRange  bounds for a numeric flag (check()); unlike
//               CLI::PositiveNumber they read well and refuse "-1" for an
//               unsigned flag, which CLI11 2.1 would wrap silently.
//   ParseFlags  parses argv; --help prints on stdout and exits 0, a usage
//               error prints one line "NAME: MESSAGE" on stderr and exits 2.
//   SplitBenchmarkFlags  for binaries on Google Benchmark: its --benchmark_*
//               flags go to benchmark::Initialize, the rest to CLI11.
//   ParseBenchFlags  for the other benchmarks: --benchmark_* (which
//               bench/run_all.sh passes every benchmark) are ignored.
#ifndef LOOPMAP_TOOLS_FLAGS_H_
#define LOOPMAP_TOOLS_FLAGS_H_

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "CLI/CLI.hpp"
#include "base/cli_choice.h"

namespace loopmap {

namespace flags_internal {

inline std::string Number(double value) {
  std::ostringstream out;
  out << value;
  return out.str();
}

// [min, max] on the flag's text; text that is not a number is left to the
// conversion to the flag's type, which refuses it naming the flag.
inline CLI::Validator Bounds(double min, double max, const std::string& description) {
  return CLI::Validator(
      [min, max](std::string& text) -> std::string {
        char* end = nullptr;
        const double value = std::strtod(text.c_str(), &end);
        if (end == text.c_str() || *end != '\0') return "";
        if (value >= min && value <= max) return "";
        return "must be " +
               (max == HUGE_VAL ? ">= " + Number(min)
                                : "in [" + Number(min) + ", " + Number(max) + "]") +
               ", got " + text;
      },
      description);
}

}  // namespace flags_internal

// The flag's value must be >= min.
inline CLI::Validator AtLeast(double min) {
  return flags_internal::Bounds(min, HUGE_VAL, "at least " + flags_internal::Number(min));
}

// The flag's value must be in [min, max].
inline CLI::Validator InRange(double min, double max) {
  return flags_internal::Bounds(
      min, max, "in [" + flags_internal::Number(min) + ", " + flags_internal::Number(max) + "]");
}

// Parses the command line into `app` (argv[0] is the program). Returns
// nothing when the program should go on; otherwise the exit code: 0 after
// --help printed the help on stdout, 2 after a usage error (unknown flag,
// malformed or missing value) printed as one line on stderr, prefixed with
// the app's name.
inline std::optional<int> ParseFlags(CLI::App& app, int argc, const char* const* argv) {
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == static_cast<int>(CLI::ExitCodes::Success)) return app.exit(e);
    std::fprintf(stderr, "%s: %s (see --help)\n", app.get_name().c_str(), e.what());
    return 2;
  }
  return std::nullopt;
}

// argv split for a binary on Google Benchmark: `benchmark` holds argv[0] and
// every --benchmark_* argument, for benchmark::Initialize; `ours` holds
// argv[0] and everything else, for ParseFlags, so a flag neither knows is
// still an error.
struct BenchmarkFlagSplit {
  std::vector<char*> benchmark;
  std::vector<char*> ours;
};

inline BenchmarkFlagSplit SplitBenchmarkFlags(int argc, char** argv) {
  BenchmarkFlagSplit split;
  split.benchmark.push_back(argv[0]);
  split.ours.push_back(argv[0]);
  for (int i = 1; i < argc; ++i) {
    (std::string(argv[i]).rfind("--benchmark_", 0) == 0 ? split.benchmark : split.ours)
        .push_back(argv[i]);
  }
  return split;
}

// The --help footer of a benchmark on Google Benchmark.
inline constexpr char kGoogleBenchmarkFooter[] =
    "Google Benchmark's own flags pass through, e.g. --benchmark_filter=REGEX, "
    "--benchmark_format=console|json|csv (default here: json), --benchmark_repetitions=N.";

// The --help footer of the other benchmarks.
inline constexpr char kOwnJsonBenchmarkFooter[] =
    "Prints JSON; --benchmark_* flags (bench/run_all.sh passes every benchmark "
    "--benchmark_format=json) are accepted and ignored.";

// ParseFlags for a benchmark that prints its own JSON, without the
// --benchmark_* arguments of argv.
inline std::optional<int> ParseBenchFlags(CLI::App& app, int argc, char** argv) {
  BenchmarkFlagSplit split = SplitBenchmarkFlags(argc, argv);
  app.footer(kOwnJsonBenchmarkFooter);
  return ParseFlags(app, static_cast<int>(split.ours.size()), split.ours.data());
}

}  // namespace loopmap

#endif  // LOOPMAP_TOOLS_FLAGS_H_
