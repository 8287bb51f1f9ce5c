// ARM semihosting (ARM IHI 0064, the "Semihosting for AArch32 and AArch64" specification): a
// `bkpt 0xAB` with the operation in r0 and its parameter block in r1; the debugger or emulator
// (QEMU with -semihosting-config enable=on,target=native) performs it on the host and returns
// in r0. Test images only: on a board without a debugger attached the breakpoint is a fault.
//
//   const int fd = semihosting::open("codes.bin");   // -1: no such file
//   semihosting::read(fd, buf);                       // bytes NOT read (0: all read)
//   semihosting::write0("digest 0x1234ABCD\n");       // to the emulator's console
//   semihosting::exit(0);                              // QEMU exits with this status
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <string_view>

namespace ahrs::board::semihosting {

enum class Op : std::uint32_t {
  kOpen = 0x01,
  kClose = 0x02,
  kWrite0 = 0x04,
  kRead = 0x06,
  kExit = 0x18,
};

/// `arg` is the parameter block's address, or for a few operations the parameter itself.
inline std::int32_t call(Op op, std::uintptr_t arg) {
  register std::uint32_t r0 asm("r0") = static_cast<std::uint32_t>(op);
  register std::uintptr_t r1 asm("r1") = arg;
  asm volatile("bkpt 0xAB" : "+r"(r0) : "r"(r1) : "memory");
  return static_cast<std::int32_t>(r0);
}

/// Opens a host file for reading in binary mode; -1 when it cannot be opened.
inline int open(std::string_view path) {
  const std::uint32_t args[3] = {
      static_cast<std::uint32_t>(reinterpret_cast<std::uintptr_t>(path.data())),
      1,  // "rb"
      static_cast<std::uint32_t>(path.size())};
  return call(Op::kOpen, reinterpret_cast<std::uintptr_t>(args));
}

/// Reads up to out.size() bytes; returns the number of bytes NOT read (0: all of them).
inline std::size_t read(int fd, std::span<std::byte> out) {
  const std::uint32_t args[3] = {
      static_cast<std::uint32_t>(fd),
      static_cast<std::uint32_t>(reinterpret_cast<std::uintptr_t>(out.data())),
      static_cast<std::uint32_t>(out.size())};
  return static_cast<std::size_t>(call(Op::kRead, reinterpret_cast<std::uintptr_t>(args)));
}

/// Writes a NUL-terminated string to the console.
inline void write0(const char* text) {
  (void)call(Op::kWrite0, reinterpret_cast<std::uintptr_t>(text));
}

/// Ends the emulation: status 0 as ADP_Stopped_ApplicationExit, anything else as a run-time
/// error (QEMU exits with 0 or 1).
[[noreturn]] inline void exit(int status) {
  constexpr std::uint32_t kApplicationExit = 0x20026;
  constexpr std::uint32_t kRunTimeErrorUnknown = 0x20023;
  // AArch32: the reason code itself is the parameter.
  (void)call(Op::kExit, status == 0 ? kApplicationExit : kRunTimeErrorUnknown);
  for (;;) asm volatile("nop");
}

}  // namespace ahrs::board::semihosting
