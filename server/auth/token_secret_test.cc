#include "server/auth/token_secret.h"

#include <gtest/gtest.h>

#include <set>

namespace loopmap {
namespace {

TEST(TokenSecretTest, Sha256MatchesTheStandardsTestVectors) {
  // FIPS 180-2 examples.
  EXPECT_EQ(Sha256Hex(""), "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
  EXPECT_EQ(Sha256Hex("abc"), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
}

TEST(TokenSecretTest, SecretsAreLongHexAndNeverRepeat) {
  std::set<std::string> seen;
  for (int i = 0; i < 200; ++i) {
    absl::StatusOr<std::string> secret = NewTokenSecret();
    ASSERT_TRUE(secret.ok()) << secret.status();
    ASSERT_EQ(secret->size(), 67u);
    EXPECT_EQ(secret->substr(0, 3), "lm_");
    EXPECT_EQ(secret->find_first_not_of("0123456789abcdef", 3), std::string::npos) << *secret;
    EXPECT_TRUE(seen.insert(*secret).second) << "repeated " << *secret;
  }
}

}  // namespace
}  // namespace loopmap
