// The STM32F405 sensor board image: wires the board (board.hpp) to the firmware app
// (firmware/app) and runs the main loop. The app samples in the timer interrupt and transmits
// here; between interrupts the core sleeps (WFI).
//
// Build-time settings (CMake cache variables in CMakeLists.txt): AHRS_FW_BAUD,
// AHRS_FW_SAMPLE_RATE_HZ, AHRS_FW_UART_FORM (0 checked, 1 paper), AHRS_FW_CAN (0/1). The test
// images add one AHRS_FW_TEST_* define each (test_hooks.hpp).
#include "ahrs/fw/app.hpp"
#include "board.hpp"
#include "test_hooks.hpp"

#ifndef AHRS_FW_BAUD
#define AHRS_FW_BAUD 115200
#endif
#ifndef AHRS_FW_SAMPLE_RATE_HZ
#define AHRS_FW_SAMPLE_RATE_HZ 100
#endif
#ifndef AHRS_FW_UART_FORM
#define AHRS_FW_UART_FORM 0
#endif
#ifndef AHRS_FW_CAN
#define AHRS_FW_CAN 1
#endif

namespace {

constexpr ahrs::board::BoardSettings kSettings{
    .baud = AHRS_FW_BAUD,
    .sample_rate_hz = AHRS_FW_SAMPLE_RATE_HZ,
    .uart_form = AHRS_FW_UART_FORM == 1 ? ahrs::fw::UartForm::kPaper : ahrs::fw::UartForm::kChecked,
    .can = AHRS_FW_CAN != 0,
    .clock = ahrs::board::test_clock_config(),
};

}  // namespace

int main() {
  // Static storage, constructed here in order (not on the stack, not before main).
  static ahrs::board::Board board(kSettings);
  board.initialize();
  ahrs::board::prepare_test_hooks(board);
  static ahrs::fw::App app(board.app_hal(), board.app_config());
  board.report_start(app, app.start());
  for (;;) {
    (void)app.poll();
    if (app.reboot_requested()) board.reboot();  // the REBOOT command, its reply sent first
    ahrs::board::run_test_hooks(board, app);
    board.idle();
  }
}
