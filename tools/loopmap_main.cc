// loopmap: one CLI for robots, tools and operators.
//
//   loopmap [--server HOST:PORT] [--token T | --token-file F] [--tls-ca PEM]
//           COMMAND [SUBCOMMAND] [FLAGS] [ARGS]
//
// The token comes from --token, else --token-file, else $LOOPMAP_TOKEN; none
// is sent when none is given (a --no-auth server).
// `loopmap --help` lists the commands, `loopmap COMMAND --help` a command's
// flags with their defaults (tools/commands.h declares them). Exit code 0 on
// success; 1 with a one-line message on stderr on failure; 2 on a usage
// error (unknown command or flag, malformed or missing value).
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>

#include "client/map_client.h"
#include "tools/commands.h"
#include "tools/flags.h"

namespace {

int Fail(const absl::Status& status) {
  // A server too old for a call answers UNIMPLEMENTED with no message.
  const std::string message =
      status.message().empty() ? status.ToString() : std::string(status.message());
  std::fprintf(stderr, "loopmap: %s\n", message.c_str());
  return status.code() == absl::StatusCode::kInvalidArgument ? 2 : 1;
}

// The help of the innermost command the line named, e.g. "loopmap map".
std::string InnermostHelp(CLI::App& app, const std::string& outer = "") {
  for (CLI::App* sub : app.get_subcommands()) {
    return InnermostHelp(*sub, outer.empty() ? app.get_name() : outer + " " + app.get_name());
  }
  return app.help(outer);
}

// The file's first line, without surrounding whitespace.
absl::StatusOr<std::string> ReadTokenFile(const std::string& path) {
  std::ifstream in(path);
  if (!in) return absl::NotFoundError("--token-file: cannot read " + path);
  std::string line;
  std::getline(in, line);
  const size_t begin = line.find_first_not_of(" \t\r");
  const size_t end = line.find_last_not_of(" \t\r");
  if (begin == std::string::npos) {
    return absl::InvalidArgumentError("--token-file: " + path + " holds no token");
  }
  return line.substr(begin, end - begin + 1);
}

absl::StatusOr<loopmap::ClientOptions> ClientOptionsFrom(const std::string& token,
                                                         const std::string& token_file,
                                                         const std::string& tls_ca) {
  loopmap::ClientOptions options;
  if (!token.empty()) {
    options.token = token;
  } else if (!token_file.empty()) {
    absl::StatusOr<std::string> read = ReadTokenFile(token_file);
    if (!read.ok()) return read.status();
    options.token = *read;
  } else if (const char* env = std::getenv("LOOPMAP_TOKEN"); env != nullptr) {
    options.token = env;
  }
  if (!tls_ca.empty()) {
    std::ifstream in(tls_ca);
    if (!in) return absl::NotFoundError("--tls-ca: cannot read " + tls_ca);
    std::ostringstream pem;
    pem << in.rdbuf();
    options.tls_ca = pem.str();
  }
  return options;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app("loopmap: one CLI for robots, tools and operators of loopmapd", "loopmap");
  // Flags of an outer command (--server) may also follow an inner one.
  app.fallthrough();
  app.require_subcommand(0, 1);
  std::string server = "127.0.0.1:50051";
  app.add_option("--server", server, "HOST:PORT of loopmapd")->capture_default_str();
  std::string token;
  std::string token_file;
  std::string tls_ca;
  CLI::Option* token_option =
      app.add_option("--token", token, "bearer token (default: --token-file, else $LOOPMAP_TOKEN)");
  app.add_option("--token-file", token_file, "file whose first line is the token")
      ->excludes(token_option);
  app.add_option("--tls-ca", tls_ca, "PEM CA certificate: talk TLS to a loopmapd serving it");

  loopmap::ChosenCommand chosen;
  CLI::App* map = app.add_subcommand("map", "create, list and render maps");
  map->require_subcommand(0, 1);
  loopmap::AddMapCreateCommand(*map, chosen);
  loopmap::AddMapListCommand(*map, chosen);
  loopmap::AddMapDeleteCommand(*map, chosen);
  loopmap::AddMapRenderCommand(*map, chosen);
  loopmap::AddReplayCommand(app, chosen);
  loopmap::AddImportCommand(app, chosen);
  loopmap::AddGraphCommand(app, chosen);
  loopmap::AddVersionsCommand(app, chosen);
  loopmap::AddDiffCommand(app, chosen);
  loopmap::AddRollbackCommand(app, chosen);
  loopmap::AddApproveCommand(app, chosen);
  loopmap::AddClosuresCommand(app, chosen);
  CLI::App* closure = app.add_subcommand("closure", "one closure");
  closure->require_subcommand(0, 1);
  loopmap::AddClosureShowCommand(*closure, chosen);
  loopmap::AddNavigationCommand(app, chosen);
  loopmap::AddSimCommand(app, chosen);
  loopmap::AddSimulateCommand(app, chosen);
  loopmap::AddOptimizeCommand(app, chosen);
  CLI::App* token_command = app.add_subcommand("token", "create, list and revoke tokens (admin)");
  token_command->require_subcommand(0, 1);
  loopmap::AddTokenCommands(*token_command, chosen);
  // After the commands, which would inherit it.
  app.footer("`loopmap COMMAND --help` lists a command's flags and their defaults.");

  if (std::optional<int> exit_code = loopmap::ParseFlags(app, argc, argv)) return *exit_code;
  if (chosen.offline) {
    const absl::Status status = chosen.offline();
    return status.ok() ? 0 : Fail(status);
  }
  if (!chosen.online) {
    // No command, or `map` / `closure` without theirs: the usage, as an error.
    std::fputs(InnermostHelp(app).c_str(), stderr);
    return 2;
  }
  absl::StatusOr<loopmap::ClientOptions> client_options =
      ClientOptionsFrom(token, token_file, tls_ca);
  if (!client_options.ok()) return Fail(client_options.status());
  std::unique_ptr<loopmap::MapClient> client = loopmap::MapClient::Connect(server, *client_options);
  const absl::Status status = chosen.online(*client);
  if (!status.ok()) {
    if (status.code() == absl::StatusCode::kUnavailable) {
      std::fprintf(stderr, "loopmap: server %s: %s\n", server.c_str(),
                   std::string(status.message()).c_str());
      return 1;
    }
    return Fail(status);
  }
  return 0;
}
