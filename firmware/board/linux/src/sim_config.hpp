// Configuration of the simulated board: scenario, sensor errors, outputs; the scenario TOML
// file and the nominal calibration TOML (schema v1, docs/simulated-board.md).
#pragma once

#include <cstdint>
#include <optional>
#include <string>

#include "ahrs/fw/app.hpp"
#include "ahrs/host/expected.hpp"
#include "ahrs/sim/scenario.hpp"
#include "ahrs/sim/sensor_model.hpp"
#include "ahrs/status.hpp"

namespace ahrs::board {

/// A fault injected into the emulated ADC from a given time on.
struct FaultSpec {
  enum class Kind : std::uint8_t {
    kNone,
    kMisoStuckLow,
    kMisoStuckHigh,
    kMisoFloating,
    kDead,
    kSaturated
  };
  Kind kind = Kind::kNone;
  int chip = 0;       ///< chip select (MISO faults)
  int channel = 0;    ///< sample channel 0..8 (dead / saturated)
  double at_s = 0.0;  ///< from this simulated time on
};

struct SimOptions {
  sim::ScenarioConfig scenario{};
  sim::SensorModelConfig sensors{};
  std::uint32_t rate_hz = 100;
  fw::UartForm form = fw::UartForm::kChecked;
  std::uint32_t baud = 115200;        ///< 0: no line limit
  std::size_t uart_fifo_bytes = 512;  ///< the board's TX ring
  std::string out;                    ///< "", "pty", "stdout", a file or a tty path
  std::string can_iface;              ///< "" = no CAN
  std::uint16_t can_base_id = 0x100;
  std::optional<double> duration_s;  ///< unset: the scenario's length; 0: forever
  bool fast = false;
  std::string truth_path;
  std::string flash_path;             ///< file-backed calibration flash ("" = RAM, erased)
  bool calibration_in_flash = false;  ///< program the nominal calibration record at start
  bool status_on_uart = true;
  bool pty_hold = false;  ///< keep the pty slave open: peers may come and go
  std::string pty_link;   ///< "": none; else a symlink to the pty slave, removed at exit
  FaultSpec fault{};
  std::uint32_t spi_clock_hz = 1'312'500;  ///< SPI1 at 84 MHz / 64
};

/// Reads a scenario TOML file over `opt` (only the keys present change anything; all or
/// nothing). Errors name the file, line and key: kNotFound (cannot open), kInvalidArgument
/// (syntax, an unknown key, a wrong type or value).
host::Expected<void> load_scenario_file(const std::string& path, SimOptions& opt);

/// The calibration TOML (schema v1) of the model's nominal calibration, as text.
std::string calibration_toml(const SimOptions& opt);

/// Parses "dead:CH", "saturated:CH", "miso-low:CHIP", "miso-high:CHIP", "miso-float:CHIP",
/// optionally "@T" (seconds) appended. false on a bad spec.
bool parse_fault(const std::string& text, FaultSpec& out);

}  // namespace ahrs::board
