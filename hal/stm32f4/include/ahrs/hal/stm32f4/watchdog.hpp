// Independent watchdog (IWDG, clocked by the ~32 kHz LSI) and the reset cause.
//
//   ahrs::hal::stm32f4::ResetCause cause = ahrs::hal::stm32f4::capture_reset_cause();  // once,
//   early Iwdg wdg(cause); ahrs::Status s = wdg.start(500);   // never fires before 500 ms, even
//   with the fastest LSI wdg.kick();
#pragma once

#include <cstdint>

#include "ahrs/hal/watchdog.hpp"

namespace ahrs::hal::stm32f4 {

/// RCC_CSR reset flags as found at boot.
struct ResetCause {
  std::uint32_t csr = 0;
  [[nodiscard]] bool watchdog() const { return (csr & (1u << 29)) != 0; }   ///< IWDGRSTF
  [[nodiscard]] bool software() const { return (csr & (1u << 28)) != 0; }   ///< SFTRSTF
  [[nodiscard]] bool power_on() const { return (csr & (1u << 27)) != 0; }   ///< PORRSTF
  [[nodiscard]] bool pin() const { return (csr & (1u << 26)) != 0; }        ///< PINRSTF
  [[nodiscard]] bool brown_out() const { return (csr & (1u << 25)) != 0; }  ///< BORRSTF
};

/// Reads the reset flags and clears them (RMVF) so the next reset reports only its own cause.
ResetCause capture_reset_cause();

class Iwdg final : public hal::Watchdog {
 public:
  /// LSI range from the datasheet (DS8626 table 37): 17..47 kHz. Timeouts are computed with the
  /// fastest LSI so the watchdog never fires early; with the slowest it fires up to 2.8x later.
  static constexpr std::uint32_t kLsiMaxHz = 47'000;
  static constexpr std::uint32_t kUpdatePolls = 100'000;  ///< PVU/RVU take up to 5 LSI periods

  explicit Iwdg(ResetCause cause) : cause_(cause) {}

  /// Prescaler code (0: /4 .. 6: /256) and reload for a timeout; reload > 4095 means impossible.
  struct Setting {
    std::uint32_t prescaler_code;
    std::uint32_t reload;
  };
  static constexpr Setting setting_for(std::uint32_t timeout_ms) {
    // The longest timeout is 4096 * 256 / 17 kHz = 62 s; beyond 60 s nothing fits, and the
    // 32-bit products below cannot overflow (no 64-bit division on the target).
    if (timeout_ms > 60'000) return {6, 4096};
    for (std::uint32_t pr = 0; pr <= 6; ++pr) {
      const std::uint32_t div = 4u << pr;
      const std::uint32_t counts = (timeout_ms * kLsiMaxHz + div * 1000 - 1) / (div * 1000);
      if (counts <= 4096) return {pr, counts == 0 ? 0u : counts - 1};
    }
    return {6, 4096};
  }

 private:
  Status DoStart(std::uint32_t timeout_ms) override;
  void DoKick() override;
  [[nodiscard]] bool DoCausedLastReset() const override { return cause_.watchdog(); }

  ResetCause cause_;
};

static_assert(Iwdg::setting_for(500).prescaler_code == 1 &&  // /8: 2938 counts at 5.875 kHz
              Iwdg::setting_for(500).reload == 2937);

}  // namespace ahrs::hal::stm32f4
