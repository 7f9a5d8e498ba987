// loopmapd: the loopmap map server. `loopmapd --help` lists every flag with
// its default; see server/loopmapd.h for what the process does.
#include "CLI/CLI.hpp"
#include "server/loopmapd.h"

int main(int argc, char** argv) {
  loopmap::LoopmapdConfig config;
  CLI::App app("loopmapd: the loopmap map server", "loopmapd");
  loopmap::AddLoopmapdFlags(app, config);
  CLI11_PARSE(app, argc, argv);
  return loopmap::RunLoopmapd(config, nullptr);
}
