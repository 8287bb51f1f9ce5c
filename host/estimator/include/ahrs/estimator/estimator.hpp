// Umbrella header of the estimator library (pure maths, no I/O): types, frame helpers, filters.
#pragma once

#include "ahrs/estimator/filters.hpp"
#include "ahrs/estimator/frames.hpp"
#include "ahrs/estimator/types.hpp"
