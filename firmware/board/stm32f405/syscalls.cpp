// The C and C++ runtime hooks of a heap-less, exception-less image.
//
// No heap: _sbrk calls ahrs_heap_is_forbidden, which is deliberately defined nowhere. Nothing
// references _sbrk unless malloc (or new, or a stdio function that buffers) is linked in, and
// then the link fails with
//     undefined reference to `ahrs_heap_is_forbidden'
// (--gc-sections drops the unreferenced _sbrk, so a clean image links). This file must be linked
// as an object, not from an archive, so that it wins over libnosys' _sbrk.
// tests/firmware/board/stm32f405 proves both directions.
#include <cstddef>
#include <cstdint>

#include "fault_record.hpp"

extern "C" {

void* ahrs_heap_is_forbidden(std::ptrdiff_t increment);  // never defined: see above

void* _sbrk(std::ptrdiff_t increment) { return ahrs_heap_is_forbidden(increment); }

// A pure virtual call can only be a bug; the libsupc++ version drags in the verbose terminate
// handler (and with it the demangler and malloc).
void __cxa_pure_virtual() { ahrs::board::system_reset(); }

// memcpy and memset as plain byte loops: newlib-nano's are 308 and 162 bytes of flash; the image
// copies a few dozen bytes per sample (sample sets, frames), where the loop costs about a
// microsecond at 168 MHz. Compiled without LTO (see CMakeLists.txt) and without the loop-to-call
// transformation, so that neither can turn them back into calls to themselves.
[[gnu::optimize("no-tree-loop-distribute-patterns")]] void* memcpy(void* dst, const void* src,
                                                                   std::size_t n) {
  auto* d = static_cast<unsigned char*>(dst);
  const auto* s = static_cast<const unsigned char*>(src);
  while (n-- != 0) *d++ = *s++;
  return dst;
}
[[gnu::optimize("no-tree-loop-distribute-patterns")]] void* memset(void* dst, int value,
                                                                   std::size_t n) {
  auto* d = static_cast<unsigned char*>(dst);
  while (n-- != 0) *d++ = static_cast<unsigned char>(value);
  return dst;
}

// Static destructors are never run (main does not return), so registering them is a no-op. The
// newlib atexit would otherwise be linked for every global with a destructor.
int atexit(void (*)()) { return 0; }

}  // extern "C"

// The virtual destructors of the HAL interfaces emit deleting destructors that reference
// operator delete. Nothing is ever allocated, so nothing is ever deleted.
void operator delete(void*) noexcept { ahrs::board::system_reset(); }
void operator delete(void*, std::size_t) noexcept { ahrs::board::system_reset(); }
