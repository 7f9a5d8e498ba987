// AddChoice: a CLI11 flag whose words map onto a typed value (an enum, a
// bool spelled on|off), shared by loopmapd and the tools' flags (tools/
// flags.h). Header-only; the binary links CLI11::CLI11.
#ifndef LOOPMAP_BASE_CLI_CHOICE_H_
#define LOOPMAP_BASE_CLI_CHOICE_H_

#include <map>
#include <string>

#include "CLI/CLI.hpp"

namespace loopmap {

// --help shows the word of the value `target` holds now (the first in
// alphabetical order when several words mean it, nothing when it holds none
// of them); any other word is an error naming the flag.
template <typename T>
CLI::Option* AddChoice(CLI::App& app, const std::string& name, T& target,
                       const std::map<std::string, T>& words, const std::string& help) {
  std::string current;
  for (const auto& [word, value] : words) {
    if (value == target) {
      current = word;
      break;
    }
  }
  return app
      .add_option_function<std::string>(
          name, [&target, words](const std::string& word) { target = words.at(word); }, help)
      ->check(CLI::IsMember(words))
      ->default_str(current);
}

}  // namespace loopmap

#endif  // LOOPMAP_BASE_CLI_CHOICE_H_
