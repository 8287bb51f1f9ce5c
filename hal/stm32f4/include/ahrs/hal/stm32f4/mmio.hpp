// Memory-mapped register access for the STM32F405 backends: a typed 32-bit register, field
// helpers, bounded waits and interrupt masking. Written for this project; register addresses and
// bit positions live in regs.hpp, taken from RM0090 (STM32F405/415/407/417 reference manual) and
// the Cortex-M4 generic user guide.
#pragma once

#include <concepts>
#include <cstdint>
#include <type_traits>

namespace ahrs::hal::stm32f4 {

/// A bit or a set of bits of one register, as a typed enum (the enum's values are masks).
template <typename E>
concept BitEnum = std::is_enum_v<E> && std::is_same_v<std::underlying_type_t<E>, std::uint32_t>;

template <BitEnum E>
constexpr std::uint32_t mask(E e) {
  return static_cast<std::uint32_t>(e);
}
template <BitEnum E, BitEnum... Es>
constexpr std::uint32_t mask(E e, Es... es) {
  return (static_cast<std::uint32_t>(e) | ... | static_cast<std::uint32_t>(es));
}

/// A multi-bit field at `shift`, `width` bits wide: `Field<0, 6>::value(8)` -> 8 << 0.
template <unsigned kShift, unsigned kWidth>
struct Field {
  static_assert(kShift + kWidth <= 32);
  static constexpr std::uint32_t kMask = (kWidth == 32 ? 0xFFFF'FFFFu : ((1u << kWidth) - 1u))
                                         << kShift;
  static constexpr std::uint32_t value(std::uint32_t v) { return (v << kShift) & kMask; }
  static constexpr std::uint32_t get(std::uint32_t reg) { return (reg & kMask) >> kShift; }
};

/// Flags of a register that has no named single-bit flags.
enum class NoBits : std::uint32_t {};

/// One 32-bit memory-mapped register. `E` names its single-bit flags.
template <BitEnum E = NoBits>
class Reg {
 public:
  constexpr explicit Reg(std::uintptr_t address) : address_(address) {}

  [[nodiscard]] std::uint32_t read() const { return *ptr(); }
  void write(std::uint32_t v) const { *ptr() = v; }
  /// Read-modify-write: clears `clear_mask`, then sets `set_mask`.
  void modify(std::uint32_t clear_mask, std::uint32_t set_mask) const {
    *ptr() = (*ptr() & ~clear_mask) | set_mask;
  }
  template <std::same_as<E>... Es>
  void set(Es... bits) const {
    *ptr() = *ptr() | mask(bits...);
  }
  template <std::same_as<E>... Es>
  void clear(Es... bits) const {
    *ptr() = *ptr() & ~mask(bits...);
  }
  /// True when every bit in `bits` is set.
  template <std::same_as<E>... Es>
  [[nodiscard]] bool test(Es... bits) const {
    const std::uint32_t m = mask(bits...);
    return (*ptr() & m) == m;
  }
  /// Writes exactly these bits (every other bit 0), e.g. for write-1-to-clear or key registers.
  template <std::same_as<E>... Es>
  void write_bits(Es... bits) const {
    *ptr() = mask(bits...);
  }
  [[nodiscard]] constexpr std::uintptr_t address() const { return address_; }

 private:
  volatile std::uint32_t* ptr() const {
    // A peripheral register's documented address becomes a pointer: that is what MMIO is.
    // NOLINTNEXTLINE(performance-no-int-to-ptr)
    return reinterpret_cast<volatile std::uint32_t*>(address_);
  }
  std::uintptr_t address_;
};

/// Spins until `done()` is true or `max_polls` polls have passed. Every hardware flag the backends
/// wait on goes through here, so no missing or broken peripheral can hang the board.
template <typename Pred>
[[nodiscard]] bool wait_until(Pred done, std::uint32_t max_polls) {
  for (std::uint32_t i = 0; i < max_polls; ++i) {
    if (done()) return true;
  }
  return done();
}

/// Masks interrupts for its lifetime and restores the previous PRIMASK (nests safely).
class CriticalSection {
 public:
  CriticalSection() { asm volatile("mrs %0, primask\n\tcpsid i" : "=r"(primask_)::"memory"); }
  ~CriticalSection() { asm volatile("msr primask, %0" ::"r"(primask_) : "memory"); }
  CriticalSection(const CriticalSection&) = delete;
  CriticalSection& operator=(const CriticalSection&) = delete;

 private:
  std::uint32_t primask_ = 0;
};

/// Data memory barrier / data synchronisation barrier / instruction synchronisation barrier.
inline void dmb() { asm volatile("dmb" ::: "memory"); }
inline void dsb() { asm volatile("dsb" ::: "memory"); }
inline void isb() { asm volatile("isb" ::: "memory"); }

}  // namespace ahrs::hal::stm32f4
