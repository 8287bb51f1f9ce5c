// Umbrella header of the estimator library (pure maths, no I/O): types, frame helpers, filters.
#pragma once

#include "ahrs/est/filters.hpp"
#include "ahrs/est/frames.hpp"
#include "ahrs/est/types.hpp"
