// Status has no out-of-line code; this unit keeps the library non-empty and checks the header
// compiles on its own in freestanding mode.
#include "ahrs/status.hpp"

namespace ahrs {
static_assert(Status{}.ok());
static_assert(!Result<int>(StatusCode::kDataLoss).ok());
static_assert(*Result<int>(7) == 7);
}  // namespace ahrs
