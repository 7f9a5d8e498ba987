#include "tools/cli_args.h"

#include <algorithm>

#include "absl/strings/numbers.h"
#include "absl/strings/str_format.h"

namespace loopmap {

absl::StatusOr<CliArgs> CliArgs::Parse(const std::vector<std::string>& argv,
                                       const std::set<std::string>& switches) {
  CliArgs args;
  for (size_t i = 0; i < argv.size(); ++i) {
    const std::string& arg = argv[i];
    if (arg.rfind("--", 0) != 0 || arg.size() == 2) {
      args.positional_.push_back(arg);
      continue;
    }
    std::string name = arg.substr(2);
    if (const size_t eq = name.find('='); eq != std::string::npos) {
      args.flags_[name.substr(0, eq)] = name.substr(eq + 1);
    } else if (switches.contains(name)) {
      args.flags_[name] = "true";
    } else if (i + 1 < argv.size()) {
      args.flags_[name] = argv[++i];
    } else {
      return absl::InvalidArgumentError(absl::StrFormat("--%s needs a value", name));
    }
  }
  return args;
}

CliArgs CliArgs::Shift(size_t n) const {
  CliArgs out = *this;
  out.positional_.erase(out.positional_.begin(),
                        out.positional_.begin() + static_cast<long>(std::min(n, positional_.size())));
  return out;
}

std::optional<std::string> CliArgs::get(const std::string& flag) const {
  auto it = flags_.find(flag);
  if (it == flags_.end()) return std::nullopt;
  return it->second;
}

absl::StatusOr<std::string> CliArgs::required(const std::string& flag) const {
  std::optional<std::string> value = get(flag);
  if (!value || value->empty()) {
    return absl::InvalidArgumentError(absl::StrFormat("--%s is required", flag));
  }
  return *value;
}

absl::StatusOr<int64_t> CliArgs::integer(const std::string& flag, int64_t fallback) const {
  std::optional<std::string> value = get(flag);
  if (!value) return fallback;
  int64_t out = 0;
  if (!absl::SimpleAtoi(*value, &out)) {
    return absl::InvalidArgumentError(
        absl::StrFormat("--%s must be an integer, got \"%s\"", flag, *value));
  }
  return out;
}

absl::Status CliArgs::OnlyKnown(const std::set<std::string>& known) const {
  for (const auto& [name, value] : flags_) {
    if (!known.contains(name)) {
      return absl::InvalidArgumentError(absl::StrFormat("unknown flag --%s", name));
    }
  }
  return absl::OkStatus();
}

}  // namespace loopmap
