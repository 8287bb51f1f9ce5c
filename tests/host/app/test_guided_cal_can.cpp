// `ahrs calibrate gyro --can IFACE --write-board` against the simulated board on a real vcan0
// (label can: run inside user-mode Linux by can_tests_on_vcan): the guided session's CAN path,
// samples from the board's CAN frames and the record written, read back and compared over the
// command channel's CAN frames (docs/calibration.md, "Guided calibration").
#include <gtest/gtest.h>
#include <signal.h>

#include <string>

#include "../../integration/vcan_env.hpp"
#include "ahrs/cal/calibration_file.hpp"
#include "ahrs/sim/sensor_model.hpp"
#include "cli_util.hpp"
#include "sim_config.hpp"

namespace ahrs::test {
namespace {

using namespace ::ahrs_cli_test;  // NOLINT(google-build-using-namespace)

TEST(GuidedCalCan, GyroNullFromAStillBoardWrittenToTheBoardOverCan) {
  AHRS_REQUIRE_VCAN();
  const std::string iface = can_test_iface();
  const std::string d = dir() + "/guided-can";
  std::filesystem::create_directories(d);
  // The board still and level for a minute, its gyro nulls those of the sensor model.
  spit(d + "/still.toml",
       "scenario = \"positions\"\nseed = 7\n[positions]\nsteps = \"level\"\nlead_in_s = 1\n"
       "lead_out_s = 60\n");
  spit(d + "/gyro.script", "still\n");
  board::SimOptions opt;
  ASSERT_TRUE(board::load_scenario_file(d + "/still.toml", opt).ok());
  const sim::SensorModel model(opt.sensors, 100.0, opt.scenario.g_mps2);
  const auto truth = model.nominal_calibration(opt.scenario.field.strength_gauss).gyro_null;
  ASSERT_EQ(run("'" + kSim + "' --write-calibration '" + d + "/base.toml'").code, 0);
  const pid_t sim = spawn(
      {kSim, "--scenario-file", d + "/still.toml", "--can", iface, "--flash", d + "/flash.bin"},
      d + "/sim.err");
  const ahrs_cli_test::Result r =
      run("'" + kAhrs + "' calibrate gyro --can " + iface + " --script '" + d +
          "/gyro.script' --base '" + d + "/base.toml' --out '" + d + "/c.toml' --write-board");
  ::kill(sim, SIGTERM);
  (void)wait_exit(sim);
  ASSERT_EQ(r.code, 0) << r.out << r.err << slurp(d + "/sim.err");
  EXPECT_NE((r.out + r.err).find("read it back: identical"), std::string::npos) << r.out << r.err;
  auto f = cal::load_calibration_file(d + "/c.toml");
  ASSERT_TRUE(f.ok() && f->gyro_null_codes.has_value());
  for (std::size_t i = 0; i < 3; ++i) EXPECT_NEAR((*f->gyro_null_codes)[i], truth[i], 8.0) << i;
}

}  // namespace
}  // namespace ahrs::test
