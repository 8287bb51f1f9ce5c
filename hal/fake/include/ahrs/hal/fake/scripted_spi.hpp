// A SPI bus that expects an exact script of transactions (Pigweed initiator_mock style).
//
//   ScriptedSpi spi(2);
//   spi.expect(0, bytes({0x87, 0, 0, 0}), bytes({0x00, 0x40, 0x00, 0x00}));
//   driver.do_something();
//   EXPECT_TRUE(spi.finalize().ok()) << spi.failure();
#pragma once

#include <cstddef>
#include <cstdint>
#include <initializer_list>
#include <span>
#include <string>
#include <vector>

#include "ahrs/hal/spi.hpp"
#include "ahrs/status.hpp"

namespace ahrs::hal::fake {

/// Builds a byte vector from integers (test convenience).
std::vector<std::byte> bytes(std::initializer_list<int> values);

class ScriptedSpi final : public SpiBus {
 public:
  struct Transaction {
    std::uint8_t chip = 0;
    std::vector<std::byte> tx;     ///< what the master must send
    std::vector<std::byte> rx;     ///< what the slave answers (same length, or empty)
    Status result = Status::Ok();  ///< what transfer() returns (fault injection)
  };

  explicit ScriptedSpi(std::uint8_t chips = 2, std::uint32_t clock_hz = 1'312'500)
      : chips_(chips), clock_hz_(clock_hz) {}

  void expect(std::uint8_t chip, std::vector<std::byte> tx, std::vector<std::byte> rx,
              Status result = Status::Ok());

  /// ok when every expected transaction happened, in order, with the expected bytes, and nothing
  /// else. Otherwise kFailedPrecondition and failure() says what went wrong first.
  Status finalize() const;
  [[nodiscard]] const std::string& failure() const { return failure_; }
  [[nodiscard]] std::size_t transfers() const { return done_; }

 private:
  Status DoTransfer(std::uint8_t chip, std::span<const std::byte> tx,
                    std::span<std::byte> rx) override;
  [[nodiscard]] std::uint8_t DoChipCount() const override { return chips_; }
  [[nodiscard]] std::uint32_t DoClockHz() const override { return clock_hz_; }

  void fail(std::string what);

  std::uint8_t chips_;
  std::uint32_t clock_hz_;
  std::vector<Transaction> script_;
  std::size_t done_ = 0;
  std::string failure_;
};

}  // namespace ahrs::hal::fake
