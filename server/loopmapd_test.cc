// loopmapd's flags bind to its typed configuration: what each flag sets, and
// what an unset optional flag leaves to the engine. (tests/flags_test.cc runs
// the binaries themselves: --help, bad values, unknown flags.)
#include "server/loopmapd.h"

#include <gtest/gtest.h>

#include <CLI/CLI.hpp>
#include <string>
#include <vector>

namespace loopmap {
namespace {

// Parses `args` into a fresh config; the CLI11 error text, if any, in `error`.
LoopmapdConfig Parse(std::vector<std::string> args, std::string* error) {
  LoopmapdConfig config;
  CLI::App app;
  AddLoopmapdFlags(app, config);
  args.insert(args.begin(), "loopmapd");
  std::vector<const char*> argv;
  for (const std::string& arg : args) argv.push_back(arg.c_str());
  error->clear();
  try {
    app.parse(static_cast<int>(argv.size()), argv.data());
  } catch (const CLI::ParseError& e) {
    *error = e.what();
  }
  return config;
}

TEST(LoopmapdFlagsTest, ValidatingMinInliersIsTheBandsEdgeUnlessSet) {
  std::string error;
  LoopmapdConfig config = Parse({"--db", "x.db"}, &error);
  ASSERT_EQ(error, "");
  const ValidationOptions& unset = config.session.engine.validation;
  EXPECT_FALSE(unset.validating_min_inliers.has_value());
  EXPECT_EQ(unset.ValidatingMinInliers(), unset.uncertain_below_inliers);

  config = Parse({"--db", "x.db", "--validating-min-inliers", "0"}, &error);
  ASSERT_EQ(error, "");
  EXPECT_EQ(config.session.engine.validation.validating_min_inliers, 0);
  EXPECT_EQ(config.session.engine.validation.ValidatingMinInliers(), 0);

  Parse({"--db", "x.db", "--validating-min-inliers", "-1"}, &error);
  EXPECT_NE(error.find("--validating-min-inliers"), std::string::npos) << error;
}

TEST(LoopmapdFlagsTest, BatchBackendSolvesOnGaussNewtonUnlessCeresIsAsked) {
  std::string error;
  LoopmapdConfig config = Parse({"--db", "x.db"}, &error);
  ASSERT_EQ(error, "");
  EXPECT_EQ(config.session.engine.backend, GraphBackend::kBatch);
  EXPECT_EQ(config.session.engine.optimizer.backend, Se2OptimizerOptions::Backend::kGaussNewton);
  // The warm start the engine relies on survives the flag.
  config = Parse({"--db", "x.db", "--batch-solver", "ceres"}, &error);
  ASSERT_EQ(error, "");
  EXPECT_EQ(config.session.engine.optimizer.backend, Se2OptimizerOptions::Backend::kCeres);
  EXPECT_EQ(config.session.engine.optimizer.initialization, Se2Initialization::kFromProblem);
  // "ceres" stays a name of the batch backend, as before the rename.
  config = Parse({"--db", "x.db", "--backend", "ceres"}, &error);
  ASSERT_EQ(error, "");
  EXPECT_EQ(config.session.engine.backend, GraphBackend::kBatch);
  EXPECT_FALSE(config.session.engine.validation.reregister_validated);
  config = Parse({"--db", "x.db", "--reregister-validated", "on"}, &error);
  ASSERT_EQ(error, "");
  EXPECT_TRUE(config.session.engine.validation.reregister_validated);
  Parse({"--db", "x.db", "--batch-solver", "dogleg"}, &error);
  EXPECT_NE(error.find("--batch-solver"), std::string::npos) << error;
}

TEST(LoopmapdFlagsTest, AuthIsOnUnlessNoAuthAndANetworkAddressNeedsTlsOrInsecure) {
  std::string error;
  LoopmapdConfig config = Parse({"--db", "x.db"}, &error);
  ASSERT_EQ(error, "");
  EXPECT_TRUE(config.auth);
  EXPECT_FALSE(config.insecure);
  EXPECT_TRUE(CheckListenPolicy(config).ok());
  config = Parse({"--db", "x.db", "--no-auth"}, &error);
  ASSERT_EQ(error, "");
  EXPECT_FALSE(config.auth);
  EXPECT_TRUE(CheckListenPolicy(config).ok());  // Loopback.

  for (const char* address :
       {"127.0.0.1:1", "127.1.2.3:0", "localhost:5", "[::1]:7", "unix:/tmp/loopmapd.sock"}) {
    EXPECT_TRUE(IsLoopbackAddress(address)) << address;
  }
  for (const char* address : {"0.0.0.0:50051", "[::]:1", "10.0.0.2:1", "robots.lan:1", ":1"}) {
    EXPECT_FALSE(IsLoopbackAddress(address)) << address;
  }
  config.listen = "0.0.0.0:50051";
  absl::Status status = CheckListenPolicy(config);
  EXPECT_TRUE(absl::IsInvalidArgument(status));
  EXPECT_NE(status.message().find("--no-auth"), absl::string_view::npos) << status;
  config.auth = true;
  status = CheckListenPolicy(config);
  EXPECT_NE(status.message().find("--tls-cert"), absl::string_view::npos) << status;
  config.tls_cert = "c.pem";
  status = CheckListenPolicy(config);
  EXPECT_NE(status.message().find("--tls-cert needs --tls-key"), absl::string_view::npos) << status;
  config.tls_key = "k.pem";
  EXPECT_TRUE(CheckListenPolicy(config).ok());
  // The HTTP surface obeys the same rule, named by its own flag.
  config = LoopmapdConfig{};
  config.http = "0.0.0.0:8080";
  status = CheckListenPolicy(config);
  EXPECT_TRUE(absl::IsInvalidArgument(status));
  EXPECT_NE(status.message().find("--http 0.0.0.0:8080"), absl::string_view::npos) << status;
  config.http = "127.0.0.1:8080";
  EXPECT_TRUE(CheckListenPolicy(config).ok());
  config = LoopmapdConfig{};
  config.listen = "0.0.0.0:1";
  config.auth = false;
  config.insecure = true;
  EXPECT_TRUE(CheckListenPolicy(config).ok());
}

}  // namespace
}  // namespace loopmap
