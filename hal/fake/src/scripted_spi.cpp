#include "ahrs/hal/fake/scripted_spi.hpp"

#include <algorithm>
#include <cstdio>

namespace ahrs::hal::fake {
namespace {

std::string hex(std::span<const std::byte> b) {
  std::string s;
  char buf[4];
  for (std::byte x : b) {
    std::snprintf(buf, sizeof buf, "%02X ", static_cast<unsigned>(x));
    s += buf;
  }
  return s;
}

}  // namespace

std::vector<std::byte> bytes(std::initializer_list<int> values) {
  std::vector<std::byte> v;
  v.reserve(values.size());
  for (int x : values) v.push_back(static_cast<std::byte>(x & 0xFF));
  return v;
}

void ScriptedSpi::expect(std::uint8_t chip, std::vector<std::byte> tx, std::vector<std::byte> rx,
                         Status result) {
  script_.push_back(Transaction{chip, std::move(tx), std::move(rx), result});
}

void ScriptedSpi::fail(std::string what) {
  if (failure_.empty()) failure_ = std::move(what);
}

Status ScriptedSpi::DoTransfer(std::uint8_t chip, std::span<const std::byte> tx,
                               std::span<std::byte> rx) {
  const std::size_t i = done_++;
  if (i >= script_.size()) {
    fail("unexpected transaction #" + std::to_string(i) + " on chip " + std::to_string(chip) +
         ": " + hex(tx));
    return StatusCode::kFailedPrecondition;
  }
  const Transaction& t = script_[i];
  if (t.chip != chip) {
    fail("transaction #" + std::to_string(i) + ": chip " + std::to_string(chip) + ", expected " +
         std::to_string(t.chip));
  }
  if (!std::equal(tx.begin(), tx.end(), t.tx.begin(), t.tx.end())) {
    fail("transaction #" + std::to_string(i) + ": sent " + hex(tx) + "expected " + hex(t.tx));
  }
  if (!rx.empty()) {
    std::fill(rx.begin(), rx.end(), std::byte{0});
    std::copy_n(t.rx.begin(), std::min(rx.size(), t.rx.size()), rx.begin());
  }
  return t.result;
}

Status ScriptedSpi::finalize() const {
  if (!failure_.empty()) return StatusCode::kFailedPrecondition;
  if (done_ != script_.size()) return StatusCode::kFailedPrecondition;
  return Status::Ok();
}

}  // namespace ahrs::hal::fake
