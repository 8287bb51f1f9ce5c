// libFuzzer target for the simulated board's scenario file (`ahrs-board-sim --scenario-file`,
// firmware/board/linux sim_config.hpp).
//
// The input is the file. When load_scenario_file accepts it, the scenario and the sensor model
// it configures are built and evaluated at a few times (start, middle, past the end), and the
// nominal calibration text is made: none of that may crash or trip a sanitizer (a value the
// loader lets through must be one the simulator can take). A refusal carries a message.
#include <cstddef>
#include <cstdint>
#include <string>

#include "ahrs/sim/scenario.hpp"
#include "ahrs/sim/sensor_model.hpp"
#include "fuzz_support.hpp"
#include "sim_config.hpp"

// NOLINTNEXTLINE(readability-identifier-naming): the name libFuzzer calls
extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static ahrs::fuzz::MemFile file("fuzz-scenario");
  file.set(ahrs::fuzz::as_text(data, size));
  ahrs::board::SimOptions opt;
  const ahrs::host::Expected<void> loaded = ahrs::board::load_scenario_file(file.path(), opt);
  if (!loaded) {
    FUZZ_CHECK(!loaded.message().empty(), "a refusal without a message");
    return 0;
  }
  const ahrs::sim::Scenario scenario(opt.scenario);
  ahrs::sim::SensorModel model(opt.sensors, opt.rate_hz, opt.scenario.g_mps2);
  const double end_s = scenario.duration_s();
  for (const double t : {0.0, 0.5 * end_s, end_s + 1.0}) {
    (void)model.volts(scenario.at(t));
  }
  (void)ahrs::board::calibration_toml(opt);
  return 0;
}
