// The host's TOML configuration file: values applied, and every kind of error names the key.
#include <gtest/gtest.h>

#include <string>

#include "ahrs/io/config.hpp"

namespace ahrs::io {
namespace {

bool apply(const std::string& text, RunOptions& o, std::string& e) {
  const auto r = apply_config_text(text, "ahrs.toml", "/etc/ahrs", o);
  e = r.ok() ? "" : r.message();
  return r.ok();
}

TEST(Config, FullFileIsApplied) {
  RunOptions o;
  std::string e;
  ASSERT_TRUE(apply(R"(
[input]
serial = "/dev/ttyUSB0"
baud = 460800
can_base_id = 0x200
rate_hz = 200
adopt_board_rate = false
wait_for_device = true
[calibration]
file = "board.toml"
still_s = 3.5
still_timeout_s = 0
[filter]
name = "paper"
frame = "enu"
declination_deg = 2.5
[filter.params]
accel_std_mps2 = 0.8
mag_enabled = false
[output]
file = "/run/ahrs/attitude.csv"
format = "jsonl"
udp = "5005"
udp_format = "jsonl"
status_interval_s = 1
[record]
file = "/var/log/ahrs/raw.log"
)",
                    o, e))
      << e;
  EXPECT_EQ(o.serial, "/dev/ttyUSB0");
  const SessionConfig& s = o.session;
  EXPECT_EQ(s.baud, 460800u);
  EXPECT_EQ(s.pipeline.can_layout.base_id, 0x200);
  EXPECT_EQ(s.pipeline.rate_hz, 200.0);
  EXPECT_FALSE(s.pipeline.adopt_board_rate);
  EXPECT_TRUE(s.wait_for_device);
  EXPECT_EQ(o.calibration_file, "/etc/ahrs/board.toml");  // relative to the config's folder
  EXPECT_EQ(s.pipeline.still_s, 3.5);
  EXPECT_EQ(s.pipeline.still_timeout_s, 0.0);
  EXPECT_EQ(s.pipeline.filter, "paper");
  EXPECT_EQ(s.pipeline.frame, NavFrame::kEnu);
  EXPECT_NEAR(s.pipeline.filter_config.declination_rad, 2.5 * 3.14159265358979 / 180.0, 1e-12);
  EXPECT_EQ(s.pipeline.filter_config.accel_std_mps2, 0.8);
  EXPECT_FALSE(s.pipeline.filter_config.mag_enabled);
  EXPECT_EQ(s.out_path, "/run/ahrs/attitude.csv");
  EXPECT_EQ(s.out_format, OutputFormat{JsonlFormat{}});
  EXPECT_EQ(s.udp_target, "5005");
  EXPECT_EQ(s.udp_format, UdpFormat{JsonlFormat{}});
  EXPECT_EQ(s.status_interval_s, 1.0);
  EXPECT_EQ(s.record_path, "/var/log/ahrs/raw.log");
}

struct BadCase {
  const char* text;
  const char* must_contain;
};

TEST(Config, ErrorsNameTheKeyAndLeaveTheOptionsUntouched) {
  const BadCase cases[] = {
      {"[input]\nserail = \"/dev/ttyUSB0\"\n", "input.serail: unknown key"},
      {"[ouput]\nfile = \"-\"\n", "ouput: unknown key"},
      {"[input]\nbaud = \"fast\"\n", "input.baud: expected an integer, got a string"},
      {"[input]\nbaud = 12\n", "input.baud: value 12 out of range"},
      {"[input]\nserial = \"/dev/a\"\ncan = \"can0\"\n", "not both"},
      {"[input]\nrate_hz = -5\n", "input.rate_hz: value -5 out of range"},
      {"[input]\ncan_base_id = 0x7FF\n", "input.can_base_id"},
      {"[filter]\nname = \"kalman\"\n",
       "filter.name: expected \"mekf\", \"paper\" or \"gyro\", got \"kalman\""},
      {"[filter]\nframe = \"xyz\"\n", "filter.frame: expected \"ned\" or \"enu\", got \"xyz\""},
      {"[filter.params]\naccel_std = 1\n", "filter.params.accel_std: unknown key"},
      {"[filter.params]\nmag_enabled = 1\n", "filter.params.mag_enabled: expected true or false"},
      {"[output]\nformat = \"xml\"\n", "output.format: expected \"csv\" or \"jsonl\", got \"xml\""},
      {"[output]\nudp = \"localhost:99999\"\n", "output.udp: bad UDP target"},
      {"[output]\nudp_format = \"text\"\n", "output.udp_format"},
      {"[record]\npath = \"x\"\n", "record.path: unknown key"},
      {"input = 5\n", "input: expected a table"},
      {"[input\nserial = 1\n", "TOML syntax error"},
  };
  for (const auto& c : cases) {
    RunOptions o;
    o.serial = "unchanged";
    std::string e;
    EXPECT_FALSE(apply(c.text, o, e)) << c.text;
    EXPECT_NE(e.find(c.must_contain), std::string::npos) << "error: " << e << "\nfor: " << c.text;
    EXPECT_EQ(e.rfind("ahrs.toml", 0), 0u) << e;  // the file name comes first
    EXPECT_EQ(o.serial, "unchanged");
  }
}

TEST(Config, ErrorsCarryTheLineNumber) {
  RunOptions o;
  std::string e;
  EXPECT_FALSE(apply("[input]\nbaud = 115200\n\n[output]\nformat = \"xml\"\n", o, e));
  EXPECT_NE(e.find("ahrs.toml:5:"), std::string::npos) << e;
}

TEST(Config, MissingFileIsAnError) {
  RunOptions o;
  std::string e;
  const auto r = load_config_file("/nonexistent/ahrs.toml", o);
  EXPECT_FALSE(r.ok());
  EXPECT_NE(r.message().find("/nonexistent/ahrs.toml"), std::string::npos);
}

}  // namespace
}  // namespace ahrs::io
