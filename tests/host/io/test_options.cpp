// The option table of `ahrs run|record|replay`: every FilterConfig field can be set from the
// configuration file, the table is consistent, and docs/host.md and the shipped ahrs.toml agree
// with it.
#include <gtest/gtest.h>

#include <fstream>
#include <set>
#include <sstream>
#include <string>

#include "ahrs/est/filter_params.hpp"
#include "ahrs/io/config.hpp"
#include "ahrs/io/options.hpp"

namespace ahrs::io {
namespace {

std::string slurp(const std::string& path) {
  std::ifstream in(path);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

TEST(Options, EveryFilterConfigFieldIsSettableFromTheFile) {
  const est::FilterConfig defaults{};
  for (const est::FilterParam& p : est::kFilterParams) {
    const bool in_filter = p.key == "declination_deg";
    std::string text = in_filter ? "[filter]\n" : "[filter.params]\n";
    double expect = 0;
    if (p.number != nullptr) {
      const double v = p.lo + 0.25 * (p.hi - p.lo);  // in range, not the default
      ASSERT_NE(v * p.scale, defaults.*(p.number)) << p.key;
      std::ostringstream os;
      os.precision(17);
      os << p.key << " = " << v << "\n";
      text += os.str();
      expect = v * p.scale;
    } else {
      text += std::string(p.key) + " = " + (defaults.*(p.flag) ? "false" : "true") + "\n";
    }
    RunOptions o;
    auto s = apply_config_text(text, "ahrs.toml", "", o);
    ASSERT_TRUE(s.ok()) << s.error() << "\n" << text;
    const est::FilterConfig& got = o.session.pipeline.filter_config;
    if (p.number != nullptr) {
      EXPECT_EQ(got.*(p.number), expect) << p.key;
    } else {
      EXPECT_NE(got.*(p.flag), defaults.*(p.flag)) << p.key;
    }
  }
}

TEST(Options, KeysAndFlagsAreUniqueAndDefaultsInRange) {
  std::set<std::string> keys, flags;
  RunOptions defaults;
  for (const RunOption& o : run_option_table()) {
    EXPECT_TRUE(keys.insert(o.key()).second) << o.key();
    if (!o.flag.empty()) {
      EXPECT_TRUE(flags.insert(std::string(o.flag)).second) << o.flag;
    }
    EXPECT_FALSE(o.help.empty()) << o.key();
    if (const auto* d = std::get_if<OptionRef<double>>(&o.binding)) {
      const double v = (*d)(defaults) / o.scale;
      EXPECT_TRUE(o.range.contains(v)) << o.key() << " = " << v;
    }
  }
  // The filter's parameters come from the estimator, every one of them.
  std::size_t filter_options = 0;
  for (const RunOption& o : run_option_table()) {
    filter_options += o.section == "filter.params" || o.key() == "filter.declination_deg";
  }
  EXPECT_EQ(filter_options, est::kFilterParams.size());
}

TEST(Options, TheFileAndTheCommandLineShareTheStillTimeoutRange) {
  // One range for both (0 .. 86400, 0 = wait forever): the file used to take -1 as well.
  RunOptions o;
  auto neg = apply_config_text("[calibration]\nstill_timeout_s = -1\n", "ahrs.toml", "", o);
  ASSERT_FALSE(neg.ok());
  EXPECT_EQ(neg.message(),
            "ahrs.toml:2: calibration.still_timeout_s: value -1 out of range: expected 0 <= value "
            "<= 86400 s");
}

// docs/host.md holds config_reference() between two markers; regenerate it from the expected
// text below when an option changes.
TEST(Options, TheReferenceInDocsHostMdIsCurrent) {
  const std::string doc = slurp(std::string(AHRS_SOURCE_DIR) + "/docs/host.md");
  const std::string begin =
      "<!-- config-reference: begin (generated: io::config_reference()) -->\n```toml\n";
  const std::string end = "```\n<!-- config-reference: end -->";
  const auto b = doc.find(begin);
  const auto e = doc.find(end);
  ASSERT_NE(b, std::string::npos) << "docs/host.md: marker missing: " << begin;
  ASSERT_NE(e, std::string::npos) << "docs/host.md: marker missing: " << end;
  const std::string in_doc = doc.substr(b + begin.size(), e - b - begin.size());
  EXPECT_EQ(in_doc, config_reference())
      << "docs/host.md's configuration reference differs from the option table; the current "
         "text is:\n"
      << config_reference();
}

TEST(Options, TheShippedConfigurationLoads) {
  RunOptions o;
  const std::string path = std::string(AHRS_SOURCE_DIR) + "/packaging/systemd/ahrs.toml";
  auto s = load_config_file(path, o);
  ASSERT_TRUE(s.ok()) << s.error();
  EXPECT_EQ(o.serial, "/dev/ttyUSB0");
  EXPECT_TRUE(o.session.wait_for_device);
  EXPECT_EQ(o.session.udp_target, "127.0.0.1:5005");
}

}  // namespace
}  // namespace ahrs::io
