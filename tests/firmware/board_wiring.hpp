// The sensor board's wiring as the schematic states it, written out here as literal data so that
// the tests do not take it from the code they test (fw::kBoardChannelMap). A wrong entry in the
// firmware's map (two gyro axes swapped, say) then makes the driver and app tests read the wrong
// input and fail, instead of following the map.
//
// Schematic (docs/simulated-board.md, "Channel map"): two ADS8344 on SPI1,
//   chip 0 (CS0): CH0 accel X, CH1 accel Y, CH2 accel Z, CH3 gyro X, CH4 gyro Y, CH5 gyro Z
//   chip 1 (CS1): CH0 mag X,   CH1 mag Y,   CH2 mag Z
//   spare: chip 0 CH6-7, chip 1 CH3-7.
#pragma once

#include <array>

#include "ahrs/sample.hpp"

namespace ahrs::test {

struct SchematicPin {
  int chip;   ///< chip select
  int input;  ///< ADS8344 input CH0..CH7
};

/// Sample channel (ahrs::RawSample order: accel X Y Z, gyro X Y Z, mag X Y Z) -> pin.
inline constexpr std::array<SchematicPin, kChannelCount> kSchematicWiring{{
    {0, 0},  // accel X
    {0, 1},  // accel Y
    {0, 2},  // accel Z
    {0, 3},  // gyro X
    {0, 4},  // gyro Y
    {0, 5},  // gyro Z
    {1, 0},  // mag X
    {1, 1},  // mag Y
    {1, 2},  // mag Z
}};

}  // namespace ahrs::test
