// Link probe for the no-heap rule (heap_forbidden.cmake). Built three ways with the firmware's
// own flags, start-up code, syscalls and linker script:
//   (no define)         uses no heap                  -> must link
//   AHRS_PROBE_MALLOC   calls malloc                  -> must fail: ahrs_heap_is_forbidden
//   AHRS_PROBE_NEW      uses operator new             -> must fail: ahrs_heap_is_forbidden
#include <cstddef>
#include <cstdlib>
#include <new>

volatile int g_sink = 0;
int* volatile g_escape = nullptr;  // the allocation escapes, so it cannot be optimised away

int main() {
#if defined(AHRS_PROBE_MALLOC)
  g_escape = static_cast<int*>(std::malloc(static_cast<std::size_t>(g_sink) + 16));
#elif defined(AHRS_PROBE_NEW)
  g_escape = new int(g_sink);
#else
  g_sink = g_sink + 1;
#endif
  for (;;) {
  }
}
