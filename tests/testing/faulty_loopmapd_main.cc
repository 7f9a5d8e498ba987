// faulty_loopmapd: loopmapd (every flag of it) with a fault injector, for
// integration tests of crashes at points a plain kill -9 cannot aim at.
//
//   faulty_loopmapd --crash-at POINT [--crash-after N] LOOPMAPD_FLAGS...
//
// SIGKILLs itself the (N+1)-th time the store or a map's writer reaches POINT
// (base/fault_injection.h: before_commit, after_commit, restoration_computed),
// so the test sees exactly the process death a power cut or OOM kill would
// give at that instant.
#include <signal.h>

#include <atomic>
#include <map>
#include <string>

#include "CLI/CLI.hpp"
#include "base/fault_injection.h"
#include "server/loopmapd.h"

namespace {

class KillAt final : public loopmap::FaultInjector {
 public:
  KillAt(loopmap::FaultPoint point, int after) : point_(point), remaining_(after) {}
  absl::Status At(loopmap::FaultPoint point) override {
    if (point == point_ && remaining_.fetch_sub(1) <= 0) raise(SIGKILL);
    return absl::OkStatus();
  }

 private:
  const loopmap::FaultPoint point_;
  std::atomic<int> remaining_;
};

}  // namespace

int main(int argc, char** argv) {
  loopmap::LoopmapdConfig config;
  CLI::App app("faulty_loopmapd: loopmapd that kills itself at a fault point (tests only)",
               "faulty_loopmapd");
  loopmap::AddLoopmapdFlags(app, config);
  std::map<std::string, loopmap::FaultPoint> points;
  for (const loopmap::FaultPoint p :
       {loopmap::FaultPoint::kBeforeCommit, loopmap::FaultPoint::kAfterCommit,
        loopmap::FaultPoint::kRestorationComputed}) {
    points.emplace(std::string(loopmap::FaultPointName(p)), p);
  }
  std::string crash_at;
  int crash_after = 0;
  app.add_option("--crash-at", crash_at, "fault point to die at")
      ->required()
      ->check(CLI::IsMember(points));
  app.add_option("--crash-after", crash_after, "reach the point this many times first")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  KillAt faults(points.at(crash_at), crash_after);
  return loopmap::RunLoopmapd(config, &faults);
}
