#include "tools/cli_args.h"

#include "gtest/gtest.h"

namespace loopmap {
namespace {

TEST(CliArgsTest, SeparatesFlagsSwitchesAndWords) {
  auto args = CliArgs::Parse({"closure", "show", "--map", "lab", "3", "--json"}, {"json"});
  ASSERT_TRUE(args.ok()) << args.status();
  EXPECT_EQ(args->positional(), (std::vector<std::string>{"closure", "show", "3"}));
  EXPECT_EQ(args->get("map"), "lab");
  EXPECT_TRUE(args->has("json"));
  EXPECT_EQ(args->Shift(2).positional(), (std::vector<std::string>{"3"}));
  EXPECT_EQ(args->Shift(2).get("map"), "lab");
}

TEST(CliArgsTest, MissingValueAndUnknownFlagsAreErrors) {
  EXPECT_FALSE(CliArgs::Parse({"graph", "--map"}, {}).ok());
  auto args = CliArgs::Parse({"graph", "--mpa", "x"}, {});
  ASSERT_TRUE(args.ok());
  const absl::Status status = args->OnlyKnown({"map"});
  EXPECT_EQ(status.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(status.message().find("--mpa"), std::string::npos);
}

TEST(CliArgsTest, IntegerFlagsAreChecked) {
  auto args = CliArgs::Parse({"--version", "12", "--seed", "x"}, {});
  ASSERT_TRUE(args.ok());
  EXPECT_EQ(*args->integer("version", 0), 12);
  EXPECT_EQ(*args->integer("missing", 7), 7);
  EXPECT_FALSE(args->integer("seed", 0).ok());
}

}  // namespace
}  // namespace loopmap
