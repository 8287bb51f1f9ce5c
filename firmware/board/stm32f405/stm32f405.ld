/* Linker script for the AHRS sensor board: STM32F405RG/VG (1 MiB flash, 128 KiB SRAM, 64 KiB CCM).
 *
 * Flash (RM0090 section 3.3, table 5): sectors 0-3 are 16 KiB, sector 4 is 64 KiB, sectors 5-11
 * are 128 KiB. Sector 3 (0x0800C000, 16 KiB) holds the calibration record: a small sector erases
 * quickly (typ. 0.5 s at x32), and the code keeps sectors 0-2 (48 KiB) right below it, so the image
 * needs no hole. Sectors 4-11 (0x08010000, 960 KiB) are free for later use (FLASH_HIGH); if the
 * image outgrows 48 KiB the link fails with "region `FLASH' overflowed".
 *
 * RAM: SRAM1+SRAM2 (112 + 16 KiB, contiguous at 0x20000000) hold the main stack (at the bottom),
 * .data, .bss and .noinit; DMA reaches them. CCM (64 KiB at 0x10000000, CPU data bus only, no DMA)
 * takes data explicitly placed in section .ccm (none yet).
 *
 * No heap: there is no heap section, and _sbrk (syscalls.cpp) references the undefined symbol
 * ahrs_heap_is_forbidden, so the link fails as soon as anything pulls in malloc.
 */

ENTRY(ahrs_reset_handler)

MEMORY
{
  FLASH      (rx)  : ORIGIN = 0x08000000, LENGTH = 48K   /* sectors 0-2: vectors, code, rodata */
  CALIB      (r)   : ORIGIN = 0x0800C000, LENGTH = 16K   /* sector 3: calibration record */
  FLASH_HIGH (rx)  : ORIGIN = 0x08010000, LENGTH = 960K  /* sectors 4-11: unused */
  SRAM       (rwx) : ORIGIN = 0x20000000, LENGTH = 128K
  CCM        (rw)  : ORIGIN = 0x10000000, LENGTH = 64K
}

/* Main stack at the bottom of SRAM, its lowest 128 bytes a guard region that the MPU makes
 * inaccessible (startup.cpp): an overflow raises a fault at once instead of corrupting data, and
 * what passes the guard runs into the reserved space below 0x20000000. The fault handlers switch
 * to their own small stack (.fault_stack) before they run any C code, so a fault on an overflowed
 * stack is recorded and ends in a reset, not in a lockup. (Not in CCM: QEMU's netduinoplus2 does
 * not model CCM, and the image must boot there for the emulator test.) */
ahrs_stack_size = 4K;
ahrs_stack_guard_size = 128;  /* MPU region: a power of two >= 32, aligned to its size */
ahrs_fault_stack_size = 256;

/* The calibration sector, for the flash backend (flash_sector.cpp). */
ahrs_calib_sector_start = ORIGIN(CALIB);
ahrs_calib_sector_size = LENGTH(CALIB);
ahrs_calib_sector_number = 3;

SECTIONS
{
  .isr_vector ORIGIN(FLASH) :
  {
    KEEP(*(.isr_vector))
  } > FLASH

  .text :
  {
    . = ALIGN(4);
    *(.text .text.* .gnu.linkonce.t.*)
    *(.glue_7 .glue_7t .vfp11_veneer .v4_bx)
    . = ALIGN(4);
  } > FLASH

  .rodata :
  {
    . = ALIGN(4);
    *(.rodata .rodata.* .gnu.linkonce.r.*)
    . = ALIGN(4);
  } > FLASH

  .ARM.extab : { *(.ARM.extab* .gnu.linkonce.armextab.*) } > FLASH
  .ARM.exidx :
  {
    __exidx_start = .;
    *(.ARM.exidx* .gnu.linkonce.armexidx.*)
    __exidx_end = .;
  } > FLASH

  /* Static constructors, run by the reset handler (startup.cpp) before main. */
  .preinit_array :
  {
    . = ALIGN(4);
    __preinit_array_start = .;
    KEEP(*(.preinit_array*))
    __preinit_array_end = .;
  } > FLASH
  .init_array :
  {
    . = ALIGN(4);
    __init_array_start = .;
    KEEP(*(SORT(.init_array.*)))
    KEEP(*(.init_array*))
    __init_array_end = .;
  } > FLASH
  /* Destructors never run (main does not return); discarded to save flash. */
  /DISCARD/ : { *(.fini_array*) *(.fini) }

  .stack ORIGIN(SRAM) (NOLOAD) :
  {
    ahrs_stack_guard = .;
    . = . + ahrs_stack_guard_size;
    ahrs_stack_limit = .;
    . = . + ahrs_stack_size - ahrs_stack_guard_size;
    . = ALIGN(8);
    ahrs_stack_top = .;
  } > SRAM

  .data :
  {
    . = ALIGN(4);
    ahrs_data_start = .;
    *(.ramfunc .ramfunc.*)          /* code that must run while flash is busy (flash erase) */
    *(.data .data.* .gnu.linkonce.d.*)
    . = ALIGN(4);
    ahrs_data_end = .;
  } > SRAM AT > FLASH
  ahrs_data_load = LOADADDR(.data);

  .bss (NOLOAD) :
  {
    . = ALIGN(4);
    ahrs_bss_start = .;
    *(.bss .bss.* .gnu.linkonce.b.*)
    *(COMMON)
    . = ALIGN(4);
    ahrs_bss_end = .;
  } > SRAM

  /* Not initialised at reset: the fault record and counters that survive a reset. */
  .noinit (NOLOAD) :
  {
    . = ALIGN(4);
    *(.noinit .noinit.*)
    . = ALIGN(4);
  } > SRAM

  /* The fault handlers' stack (startup.cpp): used only between a fault and the reset. */
  .fault_stack (NOLOAD) :
  {
    . = ALIGN(8);
    . = . + ahrs_fault_stack_size;
    ahrs_fault_stack_top = .;
  } > SRAM

  /* CCM data: zeroed by the reset handler like .bss; not reachable by DMA. */
  .ccm (NOLOAD) :
  {
    . = ALIGN(4);
    ahrs_ccm_start = .;
    *(.ccm .ccm.*)
    . = ALIGN(4);
    ahrs_ccm_end = .;
  } > CCM


  ASSERT(ahrs_stack_guard % ahrs_stack_guard_size == 0, "the stack guard must be size-aligned")
  /* Flash must not reach into the calibration sector. */
  ASSERT(ahrs_data_load + (ahrs_data_end - ahrs_data_start) <= ORIGIN(CALIB),
         "flash image reaches into the calibration sector")

  .ARM.attributes 0 : { *(.ARM.attributes) }
}
