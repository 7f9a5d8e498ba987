#include "core/appearance/bow/bow_bag.h"

#include "gtest/gtest.h"

namespace loopmap {
namespace {

TEST(BowBagTest, CountsWordsAndSkipsUnmatchedDescriptors) {
  const BowBag bag = MakeBowBag({7, 3, kNoBowWord, 7, 7, 0});
  const BowBag expected{{{0, 1}, {3, 1}, {7, 3}}};
  EXPECT_EQ(bag, expected);
  EXPECT_TRUE(ValidateBowBag(bag).ok());
}

TEST(BowBagTest, EncodeDecodeRoundTrips) {
  for (const BowBag& bag :
       {BowBag{}, BowBag{{{0, 1}}}, BowBag{{{5, 2}, {300, 1}, {70000, 900}, {0xFFFFFFFEu, 1}}}}) {
    auto decoded = DecodeBowBag(EncodeBowBag(bag));
    ASSERT_TRUE(decoded.ok()) << decoded.status();
    EXPECT_EQ(*decoded, bag);
  }
}

TEST(BowBagTest, DecodeRejectsCorruptBytes) {
  const std::string good = EncodeBowBag(BowBag{{{5, 2}, {300, 1}}});
  EXPECT_EQ(DecodeBowBag(good.substr(0, good.size() - 1)).status().code(),
            absl::StatusCode::kDataLoss);
  EXPECT_EQ(DecodeBowBag(good + "x").status().code(), absl::StatusCode::kDataLoss);
  EXPECT_EQ(DecodeBowBag(std::string("\x01\x05\x00", 3)).status().code(),
            absl::StatusCode::kDataLoss);  // Zero count.
  EXPECT_EQ(DecodeBowBag(std::string("\x02\x05\x01\x00\x01", 5)).status().code(),
            absl::StatusCode::kDataLoss);  // Repeated word.
  EXPECT_EQ(DecodeBowBag(std::string("\xff\xff\xff\xff\x0f", 5)).status().code(),
            absl::StatusCode::kDataLoss);  // Entry count beyond the bytes.
}

TEST(BowBagTest, ValidateRejectsUnsortedBags) {
  EXPECT_FALSE(ValidateBowBag(BowBag{{{3, 1}, {2, 1}}}).ok());
  EXPECT_FALSE(ValidateBowBag(BowBag{{{3, 0}}}).ok());
}

}  // namespace
}  // namespace loopmap
