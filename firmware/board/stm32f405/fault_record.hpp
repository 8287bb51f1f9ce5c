// What the fault handlers leave in .noinit RAM for the next boot to report.
#pragma once

#include <cstdint>

namespace ahrs::board {

struct FaultRecord {
  static constexpr std::uint32_t kMagic = 0xFA017ED0;
  std::uint32_t magic;    ///< kMagic when the fields below are meaningful
  std::uint32_t ipsr;     ///< exception number: 3 hard fault, 4 mem, 5 bus, 6 usage, 16+n IRQ n
  std::uint32_t cfsr;     ///< configurable fault status (SCB_CFSR)
  std::uint32_t hfsr;     ///< hard fault status (SCB_HFSR)
  std::uint32_t pc;       ///< stacked PC of the faulting code (0: unexpected interrupt, or no
                          ///< valid exception frame)
  std::uint32_t lr;       ///< stacked LR (0 like pc)
  std::uint32_t count;    ///< faults since the record was last cleared
  std::uint32_t sp;       ///< where the exception frame was stacked (the SP at the fault)
  std::uint32_t address;  ///< the faulting data address: MMFAR or BFAR when valid, else 0
  std::uint32_t stack_overflow;  ///< 1: the frame lies below the main stack (in its guard region
                                 ///< or beyond): the stack overflowed, pc and lr are unknown
};

/// In .noinit: survives a system or watchdog reset, garbage after power-up (check magic).
extern FaultRecord g_fault_record;

/// Board state kept across resets (in .noinit, validated by a magic).
struct PersistentCounters {
  static constexpr std::uint32_t kMagic = 0xB0A7C0DE;
  std::uint32_t magic;
  std::uint32_t boots;
  std::uint16_t watchdog_resets;
  std::uint16_t check;  ///< ~watchdog_resets: guards against a half-written or random value
};
extern PersistentCounters g_persistent;

/// Reads a word at an address that may not exist on this part or emulator: BusFault is enabled for
/// the read, and its handler skips a load that faults precisely and flags it. Returns false (and
/// value 0) when the read faulted. Thread mode, at start-up.
bool probe_read(std::uintptr_t address, std::uint32_t& value);

/// Requests a system reset (SCB AIRCR.SYSRESETREQ) and waits for it.
[[noreturn]] void system_reset();

}  // namespace ahrs::board
