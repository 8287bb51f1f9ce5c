// Start-up of the STM32F405 image: the vector table, the reset handler (FPU on, .data copied,
// .bss and .ccm zeroed, static constructors, main), and the fault handlers.
//
// Faults and unexpected interrupts store a FaultRecord in .noinit RAM (kept across the reset),
// then request a system reset; the board prints the record at the next boot.
//
// Stack overflow: the MPU makes the lowest 128 bytes of the main stack inaccessible (a guard
// region, set up before main), so an overflow faults at once. The exception frame of that fault
// cannot be stacked (the SP is in the guard or below SRAM): the core still enters the handler
// (a stacking fault does not escalate, ARMv7-M B1.5.6), and the handler must then not touch the
// main stack. So the fault handler's first instructions move SP to its own stack (.fault_stack)
// before any C code runs, and the C part reads the frame only when it lies inside the main stack.
// Without that, the handler's first push faults inside the HardFault handler: lockup, no record,
// and no reset until a watchdog that may not be running yet.
#include <cstddef>
#include <cstdint>

#include "ahrs/hal/stm32f4/clock_tree.hpp"
#include "ahrs/hal/stm32f4/regs.hpp"
#include "fault_record.hpp"

namespace hw = ahrs::hal::stm32f4;

// Linker script symbols (stm32f405.ld).
extern "C" {
extern std::uint32_t ahrs_data_start[];
extern std::uint32_t ahrs_data_end[];
extern const std::uint32_t ahrs_data_load[];
extern std::uint32_t ahrs_bss_start[];
extern std::uint32_t ahrs_bss_end[];
extern std::uint32_t ahrs_ccm_start[];
extern std::uint32_t ahrs_ccm_end[];
extern const char ahrs_stack_top[];
extern const char ahrs_stack_limit[];
extern const char ahrs_stack_guard[];
extern const char ahrs_stack_guard_size[];
extern const char ahrs_fault_stack_top[];
using InitFunction = void (*)();
extern InitFunction __preinit_array_start[];
extern InitFunction __preinit_array_end[];
extern InitFunction __init_array_start[];
extern InitFunction __init_array_end[];

int main();
[[noreturn]] void ahrs_reset_handler();
void ahrs_default_handler();
void NMI_Handler();
void HardFault_Handler();
void ahrs_fault_entry(const std::uint32_t* frame, std::uint32_t exc_return);
}

namespace {
struct VectorTable;
}
extern "C" const VectorTable ahrs_vector_table;

namespace ahrs::board {

[[gnu::section(".noinit")]] FaultRecord g_fault_record;

[[noreturn]] void system_reset() {
  hw::dsb();
  hw::scb::kAircr.write(hw::scb::kAircrVectKey | hw::scb::kAircrSysResetReq);
  hw::dsb();
  for (;;) asm volatile("nop");
}

}  // namespace ahrs::board

namespace {

// Plain word loops (no memcpy/memset: they would run before .data exists, and the compiler must
// not turn these loops into calls either).
[[gnu::optimize("no-tree-loop-distribute-patterns")]] void copy_words(std::uint32_t* dst,
                                                                      std::uint32_t* end,
                                                                      const std::uint32_t* src) {
  while (dst < end) *dst++ = *src++;
}
[[gnu::optimize("no-tree-loop-distribute-patterns")]] void zero_words(std::uint32_t* dst,
                                                                      std::uint32_t* end) {
  while (dst < end) *dst++ = 0;
}

std::uintptr_t address_of(const void* p) { return reinterpret_cast<std::uintptr_t>(p); }

/// The basic exception frame: r0 r1 r2 r3 r12 lr pc xpsr.
constexpr std::uintptr_t kFrameBytes = 8 * 4;

void record_fault(std::uint32_t ipsr, const std::uint32_t* frame) {
  auto& r = ahrs::board::g_fault_record;
  const std::uintptr_t at = address_of(frame);
  // Read the frame only where it can be: inside the main stack, above its guard.
  const bool readable = frame != nullptr && at >= address_of(ahrs_stack_limit) &&
                        at + kFrameBytes <= address_of(ahrs_stack_top);
  const std::uint32_t cfsr = hw::scb::kCfsr.read();
  r.magic = ahrs::board::FaultRecord::kMagic;
  r.ipsr = ipsr;
  r.cfsr = cfsr;
  r.hfsr = hw::scb::kHfsr.read();
  r.pc = readable ? frame[6] : 0;
  r.lr = readable ? frame[5] : 0;
  r.sp = static_cast<std::uint32_t>(at);
  r.address = (cfsr & hw::scb::kCfsrMmarValid) != 0   ? hw::scb::kMmfar.read()
              : (cfsr & hw::scb::kCfsrBfarValid) != 0 ? hw::scb::kBfar.read()
                                                      : 0;
  r.stack_overflow = frame != nullptr && at < address_of(ahrs_stack_limit) ? 1 : 0;
  ++r.count;
}

/// MPU region 0: the stack guard (a frame larger than the guard can jump it and then faults in the
/// reserved space below SRAM instead: recorded the same way), no access, no execution; the default
/// map everywhere else for privileged code (all of ours). Left off in HardFault and NMI handlers
/// (HFNMIENA = 0), so the handlers can never fault on it.
void enable_stack_guard() {
  if (((hw::mpu::kType.read() >> 8) & 0xFF) == 0) return;  // no MPU
  const auto size = address_of(ahrs_stack_guard_size);     // a power of two >= 32
  const std::uint32_t size_code = 31u - static_cast<std::uint32_t>(__builtin_clz(size)) - 1u;
  hw::mpu::kRnr.write(0);
  hw::mpu::kRbar.write(static_cast<std::uint32_t>(address_of(ahrs_stack_guard)));
  hw::mpu::kRasr.write(hw::mpu::RasrAp::value(0) | hw::mpu::kRasrXn |
                       hw::mpu::RasrSize::value(size_code) | hw::mpu::kRasrEnable);
  hw::mpu::kCtrl.write_bits(hw::mpu::Ctrl::kEnable, hw::mpu::Ctrl::kPrivDefEna);
  hw::dsb();
  hw::isb();
}

std::uint32_t read_ipsr() {
  std::uint32_t v = 0;
  asm volatile("mrs %0, ipsr" : "=r"(v));
  return v;
}

}  // namespace

extern "C" [[noreturn]] void ahrs_reset_handler() {
  // CP10 and CP11 full access before the first floating-point instruction (ARM DUI 0553 4.6.1).
  hw::scb::kCpacr.write(hw::scb::kCpacr.read() | (0xFu << 20));
  hw::dsb();
  hw::isb();
  // The table at 0x08000000 (also right when entered from a bootloader that left VTOR elsewhere).
  hw::scb::kVtor.write(reinterpret_cast<std::uintptr_t>(&ahrs_vector_table));
  copy_words(ahrs_data_start, ahrs_data_end, ahrs_data_load);
  zero_words(ahrs_bss_start, ahrs_bss_end);
  zero_words(ahrs_ccm_start, ahrs_ccm_end);
  enable_stack_guard();
  for (InitFunction* f = __preinit_array_start; f < __preinit_array_end; ++f) (*f)();
  for (InitFunction* f = __init_array_start; f < __init_array_end; ++f) (*f)();
  (void)main();
  ahrs::board::system_reset();  // main does not return; if it does, start over
}

extern "C" void ahrs_default_handler() {
  record_fault(read_ipsr(), nullptr);
  ahrs::board::system_reset();
}

// Used: referenced only from the HardFault_Handler assembly (kept under LTO too).
extern "C" [[gnu::used]] void ahrs_fault_entry(const std::uint32_t* frame,
                                               std::uint32_t /*exc_return*/) {
  record_fault(read_ipsr(), frame);
  ahrs::board::system_reset();
}

// Hard fault, memory management, bus and usage faults: find the stacked frame (MSP or PSP by
// EXC_RETURN bit 2), move SP to the fault stack (the main stack may be the reason we are here;
// nothing returns from this handler), and hand the frame to ahrs_fault_entry.
extern "C" [[gnu::naked]] void HardFault_Handler() {
  asm volatile(
      "tst lr, #4\n\t"
      "ite eq\n\t"
      "mrseq r0, msp\n\t"
      "mrsne r0, psp\n\t"
      "mov r1, lr\n\t"
      "ldr r2, =ahrs_fault_stack_top\n\t"
      "mov sp, r2\n\t"
      "b ahrs_fault_entry\n\t"
      ".ltorg\n\t");
}

// The probe of probe_read(): 0 idle, 1 a read in progress, 2 that read faulted (C linkage: the
// BusFault handler's assembly reads it).
extern "C" {
// NOLINTNEXTLINE(cppcoreguidelines-avoid-non-const-global-variables)
[[gnu::used]] volatile std::uint32_t ahrs_bus_probe = 0;
}

// A precise bus fault during probe_read(): the stacked PC moves past the faulting load (a 16- or
// 32-bit Thumb instruction: ARMv7-M ARM A5.1) and the fault's status bits are cleared.
extern "C" [[gnu::used]] void ahrs_bus_probe_skip(std::uint32_t* frame) {
  // Only the probe's own load can be skipped: an imprecise fault (a buffered write from before)
  // has no instruction to step over, and is a fault like any other.
  if ((hw::scb::kCfsr.read() & hw::scb::kCfsrPreciseErr) == 0) ahrs_fault_entry(frame, 0);
  const std::uint32_t pc = frame[6];
  const auto first = *reinterpret_cast<const volatile std::uint16_t*>(pc);  // NOLINT
  const bool wide = (first & 0xE000u) == 0xE000u && (first & 0x1800u) != 0;
  frame[6] = pc + (wide ? 4u : 2u);
  hw::scb::kCfsr.write(hw::scb::kCfsrPreciseErr | hw::scb::kCfsrBfarValid);  // write 1 to clear
}

// BusFault (enabled only inside probe_read()): a probe's fault is skipped; any other goes to the
// hard-fault path (recorded, reset).
extern "C" [[gnu::naked]] void BusFault_Handler() {
  asm volatile(
      "ldr r0, =ahrs_bus_probe\n\t"
      "ldr r1, [r0]\n\t"
      "cmp r1, #1\n\t"
      "bne.w HardFault_Handler\n\t"
      "movs r1, #2\n\t"
      "str r1, [r0]\n\t"
      "tst lr, #4\n\t"
      "ite eq\n\t"
      "mrseq r0, msp\n\t"
      "mrsne r0, psp\n\t"
      "b ahrs_bus_probe_skip\n\t"
      ".ltorg\n\t");
}

bool ahrs::board::probe_read(std::uintptr_t address, std::uint32_t& value) {
  const std::uint32_t shcsr = hw::scb::kShcsr.read();
  hw::scb::kShcsr.write(shcsr | hw::scb::kShcsrBusFaultEna);
  hw::dsb();
  hw::isb();
  ahrs_bus_probe = 1;
  value = *reinterpret_cast<const volatile std::uint32_t*>(
      address);  // NOLINT(performance-no-int-to-ptr)
  const bool ok = ahrs_bus_probe == 1;
  ahrs_bus_probe = 0;
  hw::scb::kShcsr.write(shcsr);
  hw::dsb();
  hw::isb();
  if (!ok) value = 0;
  return ok;
}

extern "C" void NMI_Handler() {
  // The clock security system is the only NMI source this board enables.
  if (!hw::handle_clock_security_nmi()) ahrs_default_handler();
}

// Handlers the backends define (hal/stm32f4/src); weak so the table links without them.
#define AHRS_WEAK_HANDLER(name) \
  extern "C" void name() __attribute__((weak, alias("ahrs_default_handler")))
AHRS_WEAK_HANDLER(SVC_Handler);
AHRS_WEAK_HANDLER(DebugMon_Handler);
AHRS_WEAK_HANDLER(PendSV_Handler);
AHRS_WEAK_HANDLER(SysTick_Handler);
AHRS_WEAK_HANDLER(CAN1_TX_IRQHandler);
AHRS_WEAK_HANDLER(CAN1_RX0_IRQHandler);
AHRS_WEAK_HANDLER(CAN1_SCE_IRQHandler);
AHRS_WEAK_HANDLER(TIM2_IRQHandler);
AHRS_WEAK_HANDLER(SPI1_IRQHandler);
AHRS_WEAK_HANDLER(USART2_IRQHandler);
AHRS_WEAK_HANDLER(DMA1_Stream6_IRQHandler);
AHRS_WEAK_HANDLER(DMA2_Stream0_IRQHandler);
#undef AHRS_WEAK_HANDLER

namespace {

using Handler = void (*)();

/// The Cortex-M4 vector table: initial stack pointer, 15 system exceptions, 82 F405 interrupts
/// (RM0090 table 61). Interrupts this board does not use go to ahrs_default_handler.
struct VectorTable {
  const void* initial_sp;
  Handler system[15];
  Handler irq[hw::kIrqCount];
};

constexpr VectorTable make_vector_table() {
  VectorTable t{};
  t.initial_sp = ahrs_stack_top;
  t.system[0] = ahrs_reset_handler;
  t.system[1] = NMI_Handler;
  t.system[2] = HardFault_Handler;
  t.system[3] = HardFault_Handler;  // MemManage: same frame capture
  t.system[4] = BusFault_Handler;   // a probe_read() fault skipped, any other as a hard fault
  t.system[5] = HardFault_Handler;  // UsageFault
  // 6..9 reserved
  t.system[10] = SVC_Handler;
  t.system[11] = DebugMon_Handler;
  // 12 reserved
  t.system[13] = PendSV_Handler;
  t.system[14] = SysTick_Handler;
  for (auto& h : t.irq) h = ahrs_default_handler;
  t.irq[static_cast<unsigned>(hw::Irq::kCan1Tx)] = CAN1_TX_IRQHandler;
  t.irq[static_cast<unsigned>(hw::Irq::kCan1Rx0)] = CAN1_RX0_IRQHandler;
  t.irq[static_cast<unsigned>(hw::Irq::kCan1Sce)] = CAN1_SCE_IRQHandler;
  t.irq[static_cast<unsigned>(hw::Irq::kTim2)] = TIM2_IRQHandler;
  t.irq[static_cast<unsigned>(hw::Irq::kSpi1)] = SPI1_IRQHandler;
  t.irq[static_cast<unsigned>(hw::Irq::kUsart2)] = USART2_IRQHandler;
  t.irq[static_cast<unsigned>(hw::Irq::kDma1Stream6)] = DMA1_Stream6_IRQHandler;
  t.irq[static_cast<unsigned>(hw::Irq::kDma2Stream0)] = DMA2_Stream0_IRQHandler;
  return t;
}

}  // namespace

extern "C"
    [[gnu::section(".isr_vector"), gnu::used]] constinit const VectorTable ahrs_vector_table =
        make_vector_table();
static_assert(sizeof(VectorTable) == 4 * (16 + 82), "F405 vector table: 98 words");
