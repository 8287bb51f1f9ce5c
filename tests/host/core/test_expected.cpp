// The host's result type and its one message format.
#include <gtest/gtest.h>

#include <array>
#include <string>

#include "ahrs/host/expected.hpp"

namespace ahrs::host {
namespace {

TEST(Expected, MessageFormatLeavesOutWhatIsNotKnown) {
  EXPECT_EQ(format_message("ahrs.toml", 12, "output.format", "bad"),
            "ahrs.toml:12: output.format: bad");
  EXPECT_EQ(format_message("imu.csv", 7, "", "11 fields"), "imu.csv:7: 11 fields");
  EXPECT_EQ(format_message("cal.toml", 0, "g_mps2", "too big"), "cal.toml: g_mps2: too big");
  EXPECT_EQ(format_message("/dev/ttyUSB0", 0, "", "no such device"),
            "/dev/ttyUSB0: no such device");
  EXPECT_EQ(format_message("", 0, "", "unknown filter"), "unknown filter");
  EXPECT_EQ(format_message("", 3, "key", "what"), "key: what");  // a line needs a file
}

TEST(Expected, UnknownNameListsTheValidOnes) {
  const std::array<std::string_view, 3> names = {"mekf", "paper", "gyro"};
  EXPECT_EQ(unknown_name_message("filter", "kalman", names),
            "unknown filter 'kalman' (valid: mekf, paper, gyro)");
}

TEST(Expected, ValueOrErrorWithCode) {
  Expected<int> v = 5;
  ASSERT_TRUE(v.ok());
  EXPECT_EQ(*v, 5);
  EXPECT_EQ(v.code(), StatusCode::kOk);
  Expected<int> e = Error{StatusCode::kNotFound, "x: cannot open"};
  ASSERT_FALSE(e.ok());
  EXPECT_EQ(e.code(), StatusCode::kNotFound);
  EXPECT_EQ(e.status(), Status(StatusCode::kNotFound));
  EXPECT_EQ(e.message(), "x: cannot open");
  // An Error passes from one Expected to another.
  const Expected<std::string> passed = e.error();
  EXPECT_EQ(passed.message(), "x: cannot open");
  EXPECT_EQ(Error{"bad"}.code, StatusCode::kInvalidArgument);  // bad input: the default code
}

TEST(Expected, VoidChainsStopAtTheFirstError) {
  int calls = 0;
  auto ok = [&] {
    ++calls;
    return Expected<void>{};
  };
  auto fail = [&] {
    ++calls;
    return Expected<void>{Error{"second"}};
  };
  const Expected<void> r = ok().and_then(fail).and_then(ok);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.message(), "second");
  EXPECT_EQ(calls, 2);  // the third step did not run
  EXPECT_TRUE(Expected<void>{}.ok());
  EXPECT_EQ(Expected<void>{}.code(), StatusCode::kOk);
}

}  // namespace
}  // namespace ahrs::host
