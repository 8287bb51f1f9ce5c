#include "ahrs/status.hpp"

#include <gtest/gtest.h>

#include <iterator>
#include <set>
#include <string>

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

// Every code with its name, written out here (not taken from the code under test). The loop
// below walks the codes by value until the first one without a name, so a code added to the enum
// without a name here fails the count, and two codes with one name fail the uniqueness check.
TEST(Status, NamesEveryCode) {
  struct Named {
    StatusCode code;
    const char* name;
  };
  constexpr Named kNames[] = {
      {StatusCode::kOk, "ok"},
      {StatusCode::kInvalidArgument, "invalid argument"},
      {StatusCode::kOutOfRange, "out of range"},
      {StatusCode::kDataLoss, "data loss"},
      {StatusCode::kUnavailable, "unavailable"},
      {StatusCode::kDeadlineExceeded, "deadline exceeded"},
      {StatusCode::kResourceExhausted, "resource exhausted"},
      {StatusCode::kFailedPrecondition, "failed precondition"},
      {StatusCode::kNotFound, "not found"},
      {StatusCode::kInternal, "internal"},
  };
  for (std::size_t i = 0; i < std::size(kNames); ++i) {
    EXPECT_EQ(static_cast<std::size_t>(kNames[i].code), i) << kNames[i].name;
    EXPECT_STREQ(Status{kNames[i].code}.str(), kNames[i].name);
    EXPECT_STREQ(to_string(kNames[i].code), kNames[i].name);
  }
  std::set<std::string> seen;
  std::size_t named = 0;
  for (unsigned v = 0; v <= 255; ++v) {
    const std::string name = to_string(static_cast<StatusCode>(v));
    if (name == "unknown") break;
    EXPECT_TRUE(seen.insert(name).second) << "two codes named '" << name << "'";
    ++named;
  }
  EXPECT_EQ(named, std::size(kNames)) << "a code without a name, or one missing above";
  EXPECT_STREQ(to_string(static_cast<StatusCode>(std::size(kNames))), "unknown");
  EXPECT_STREQ(Status{}.str(), "ok");
}

}  // namespace
}  // namespace ahrs
