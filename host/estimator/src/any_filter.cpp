#include <array>

#include "ahrs/est/filters.hpp"

namespace ahrs::est {

namespace {
constexpr std::array<std::string_view, 3> kNames = {"mekf", "paper", "gyro"};
}

std::span<const std::string_view> AnyFilter::names() { return kNames; }

std::optional<AnyFilter> AnyFilter::make(std::string_view name, const FilterConfig& cfg) {
  if (name == "mekf") return AnyFilter(Variant(std::in_place_type<MekfFilter>, cfg));
  if (name == "paper") return AnyFilter(Variant(std::in_place_type<PaperFilter>, cfg));
  if (name == "gyro") return AnyFilter(Variant(std::in_place_type<GyroFilter>, cfg));
  return std::nullopt;
}

std::string_view AnyFilter::name() const { return kNames[v_.index()]; }

}  // namespace ahrs::est
