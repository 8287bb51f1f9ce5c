#include "ahrs/status.hpp"

#include <gtest/gtest.h>

namespace ahrs {
namespace {

Result<int> parse_digit(char c) {
  if (c < '0' || c > '9') return StatusCode::kInvalidArgument;
  return c - '0';
}

TEST(Result, CarriesValueOrStatus) {
  auto good = parse_digit('7');
  ASSERT_TRUE(good.ok());
  EXPECT_EQ(*good, 7);
  auto bad = parse_digit('x');
  EXPECT_FALSE(bad.ok());
  EXPECT_EQ(bad.status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(bad.value_or(-1), -1);
}

TEST(Result, OkStatusWithoutValueIsAnError) {
  Result<int> r{Status::Ok()};
  EXPECT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), StatusCode::kInternal);
}

TEST(Status, NamesEveryCode) {
  EXPECT_STREQ(Status{StatusCode::kDataLoss}.str(), "data loss");
  EXPECT_STREQ(Status{}.str(), "ok");
}

}  // namespace
}  // namespace ahrs
