// The filter's parameters for the board's data (io::board_filter_config) against the board's
// sensor model: the gyro bias random walk the host assumes is the one the board has, and no
// gyro delay.
#include <gtest/gtest.h>

#include <numbers>

#include "ahrs/est/filter_params.hpp"
#include "ahrs/io/pipeline.hpp"
#include "ahrs/sim/sensor_model.hpp"

namespace ahrs::io {
namespace {

TEST(BoardProfile, TheFilterAssumesTheBoardsGyroBiasWalk) {
  const double board_radps_rts =
      sim::SensorModelConfig{}.gyro_bias_walk_dps_per_sqrt_s * std::numbers::pi / 180.0;
  EXPECT_NEAR(kBoardGyroBiasWalkRadpsRts, board_radps_rts, 0.001 * board_radps_rts);
  EXPECT_EQ(board_filter_config().gyro_bias_rw_radps2_rthz, kBoardGyroBiasWalkRadpsRts);
  EXPECT_EQ(PipelineConfig{}.filter_config.gyro_bias_rw_radps2_rthz, kBoardGyroBiasWalkRadpsRts);
}

TEST(BoardProfile, TheBoardsGyroHasNoDelay) {
  // The board's sensor model has no gyro filter and takes every channel of a sample at one
  // instant; BROAD's IMU lags its truth (est::FilterConfig's default, docs/estimator.md).
  EXPECT_EQ(board_filter_config().gyro_delay_s, 0.0);
  EXPECT_GT(est::FilterConfig{}.gyro_delay_s, 0.0);
}

TEST(BoardProfile, OnlyTheBiasWalkAndTheGyroDelayDifferFromTheEstimatorsDefaults) {
  est::FilterConfig board = board_filter_config();
  const est::FilterConfig generic{};
  EXPECT_NE(board.gyro_bias_rw_radps2_rthz, generic.gyro_bias_rw_radps2_rthz);
  board.gyro_bias_rw_radps2_rthz = generic.gyro_bias_rw_radps2_rthz;
  board.gyro_delay_s = generic.gyro_delay_s;
  for (const est::FilterParam& p : est::kFilterParams) {
    if (p.number != nullptr) {
      EXPECT_EQ(board.*(p.number), generic.*(p.number)) << p.key;
    } else {
      EXPECT_EQ(board.*(p.flag), generic.*(p.flag)) << p.key;
    }
  }
}

}  // namespace
}  // namespace ahrs::io
