// AnyFilter: a causal filter chosen by name at run time. Holds the concrete filter by value in a
// std::variant: the per-sample call is a switch, not a virtual call, and allocates nothing.
//
//   auto f = ahrs::est::AnyFilter::make("mekf", ahrs::est::FilterConfig{});
//   if (!f) { /* unknown name: AnyFilter::names() lists the valid ones */ }
//   for (const ImuSample& s : samples) { const Estimate& e = f->update(s); ... }
//
// The names, make() and name() all come from the variant's type list (each filter's kName), so
// adding a filter is one entry in `Filters` below. The offline smoother (`mekf-smooth`,
// mekf_smoother.hpp) is not a per-sample filter and is not in this list.
#pragma once

#include <array>
#include <optional>
#include <span>
#include <string_view>
#include <type_traits>
#include <utility>
#include <variant>

#include "ahrs/est/gyro_filter.hpp"
#include "ahrs/est/mekf_filter.hpp"
#include "ahrs/est/paper_filter.hpp"
#include "ahrs/est/types.hpp"

namespace ahrs::est {

/// The selectable filters, the default first.
template <typename... F>
struct FilterList {
  using Variant = std::variant<F...>;
  static constexpr std::array<std::string_view, sizeof...(F)> kNames{F::kName...};
};
using Filters = FilterList<MekfFilter, PaperFilter, GyroFilter>;

namespace detail {
template <std::size_t N>
constexpr bool names_unique(const std::array<std::string_view, N>& names) {
  for (std::size_t i = 0; i < N; ++i) {
    if (names[i].empty()) return false;
    for (std::size_t j = i + 1; j < N; ++j) {
      if (names[i] == names[j]) return false;
    }
  }
  return true;
}
}  // namespace detail

class AnyFilter {
 public:
  using Variant = Filters::Variant;

  /// The default filter's name ("mekf"): the first of the list.
  static constexpr std::string_view kDefaultName = Filters::kNames.front();
  /// Valid names, the default first: "mekf", "paper", "gyro".
  static std::span<const std::string_view> names() { return Filters::kNames; }
  /// A filter by name; nullopt for an unknown name.
  static std::optional<AnyFilter> make(std::string_view name, const FilterConfig& cfg = {}) {
    return make_at(name, cfg, std::make_index_sequence<std::variant_size_v<Variant>>{});
  }

  const Estimate& update(const ImuSample& s) {
    return std::visit([&](auto& f) -> const Estimate& { return f.update(s); }, v_);
  }
  void reset() {
    std::visit([](auto& f) { f.reset(); }, v_);
  }
  [[nodiscard]] const Estimate& estimate() const {
    return std::visit([](const auto& f) -> const Estimate& { return f.estimate(); }, v_);
  }
  [[nodiscard]] const Counters& counters() const {
    return std::visit([](const auto& f) -> const Counters& { return f.counters(); }, v_);
  }
  /// The name this filter was made with (its type's kName).
  [[nodiscard]] std::string_view name() const {
    return std::visit([](const auto& f) { return std::decay_t<decltype(f)>::kName; }, v_);
  }
  [[nodiscard]] const Variant& variant() const { return v_; }

 private:
  explicit AnyFilter(Variant v) : v_(std::move(v)) {}
  template <std::size_t... I>
  static std::optional<AnyFilter> make_at(std::string_view name, const FilterConfig& cfg,
                                          std::index_sequence<I...>) {
    std::optional<AnyFilter> out;
    (void)((name == std::variant_alternative_t<I, Variant>::kName
                ? (out = AnyFilter(Variant(std::in_place_index<I>, cfg)), true)
                : false) ||
           ...);
    return out;
  }
  Variant v_;
};

static_assert(detail::names_unique(Filters::kNames), "filter names must be unique and non-empty");
static_assert(AnyFilter::kDefaultName == MekfFilter::kName, "the default filter is listed first");

}  // namespace ahrs::est
