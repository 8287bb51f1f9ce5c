// The attitude filters, one header each (gyro_filter.hpp, paper_filter.hpp, mekf_filter.hpp),
// AnyFilter (any_filter.hpp: one of them chosen by name at run time) and the offline smoother
// (mekf_smoother.hpp). Each concrete filter has the same non-virtual interface:
//   static constexpr std::string_view kName;      // the name AnyFilter::make() takes
//   const Estimate& update(const ImuSample&);      // one sample; no allocation
//   void reset();                                  // back to the uninitialised state
//   const Estimate& estimate() const;  const Counters& counters() const;
// Sample handling common to all filters: sample_gate.hpp.
#pragma once

#include "ahrs/est/any_filter.hpp"
#include "ahrs/est/gyro_filter.hpp"
#include "ahrs/est/mekf_filter.hpp"
#include "ahrs/est/paper_filter.hpp"
#include "ahrs/est/sample_gate.hpp"
