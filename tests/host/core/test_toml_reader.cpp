// The TOML reader: the getters, and that every error is "FILE:LINE: KEY: WHAT".
#include <gtest/gtest.h>

#include <array>
#include <cstdio>
#include <fstream>
#include <string>

#include "ahrs/host/toml_reader.hpp"

namespace ahrs::host {
namespace {

// Parses `text` as "t.toml" or fails the test.
TomlDocument doc(const std::string& text) {
  auto d = TomlDocument::parse(text, "t.toml");
  EXPECT_TRUE(d.ok()) << d.error();
  return d.ok() ? std::move(*d) : TomlDocument{};
}

TEST(TomlReader, GettersReadValuesAndLeaveAbsentKeysAlone) {
  const TomlDocument d =
      doc("name = \"x\"\nflag = true\nrate = 200\nratio = 0.5\ncount = 7\n"
          "v = [1, 2.5, 3]\ncodes = [1, 2, 65535]\nm = [[1, 0, 0], [0, 1, 0], [0, 0, 1]]\n");
  const TomlTable t = d.root();
  std::string name;
  bool flag = false;
  double rate = 0, ratio = 0, absent = 42;
  std::uint32_t count = 0;
  std::array<double, 3> v{};
  std::array<std::uint16_t, 3> codes{};
  std::array<std::array<int, 3>, 3> m{};
  EXPECT_TRUE(t.get("name", name).ok());
  EXPECT_TRUE(t.get("flag", flag).ok());
  EXPECT_TRUE(t.get("rate", rate, {0.1, 1000}).ok());  // an integer is a number too
  EXPECT_TRUE(t.get("ratio", ratio).ok());
  EXPECT_TRUE(t.get("count", count, {0, 10}).ok());
  EXPECT_TRUE(t.get("v", v).ok());
  EXPECT_TRUE(t.get("codes", codes, {0, 65535}).ok());
  EXPECT_TRUE(t.get("m", m, {-1, 1}).ok());
  EXPECT_TRUE(t.get("nothing", absent).ok());
  EXPECT_EQ(name, "x");
  EXPECT_TRUE(flag);
  EXPECT_EQ(rate, 200);
  EXPECT_EQ(ratio, 0.5);
  EXPECT_EQ(count, 7u);
  EXPECT_EQ(v[1], 2.5);
  EXPECT_EQ(codes[2], 65535);
  EXPECT_EQ(m[2][2], 1);
  EXPECT_EQ(absent, 42);  // untouched
}

struct Bad {
  const char* text;
  const char* expect;  // the whole message
};

TEST(TomlReader, EveryErrorNamesFileLineAndKey) {
  const Bad cases[] = {
      {"[a]\nx = 1\n[a.b]\ny = \"s\"\n", "t.toml:4: a.b.y: expected a number, got a string"},
      {"x = 1\n\nz = 2\n", "t.toml:3: z: unknown key (known here: a, x, y)"},
      {"x = 20\n", "t.toml:1: x: value 20 out of range: expected 0 <= value <= 10 Hz"},
      {"x = 0\n", "t.toml:1: x: value 0 out of range: expected 0 < value <= 10 Hz"},
      {"x = nan\n", "t.toml:1: x: expected a finite number, got nan"},
      {"y = [1, 2]\n", "t.toml:1: y: expected an array of 3 numbers, got an array of 2"},
      {"y = [1, \"a\", 3]\n", "t.toml:1: y[1]: expected a number, got a string"},
      {"y = 5\n", "t.toml:1: y: expected an array of 3 numbers, got an integer"},
  };
  for (const auto& c : cases) {
    const TomlDocument d = doc(c.text);
    const TomlTable root = d.root();
    Expected<void> r = root.only({"a", "x", "y"}).and_then([&]() -> Expected<void> {
      double x = 1;
      std::array<double, 3> y{};
      const bool open = std::string(c.text) == "x = 0\n";
      return root.get("x", x, Range{0, 10, open, false, "Hz"}).and_then([&] {
        return root.get("y", y);
      });
    });
    if (r.ok() && std::string(c.text).rfind("[a]", 0) == 0) {
      auto a = root.table("a");
      ASSERT_TRUE(a.ok() && *a);
      auto b = (*a)->table("b");
      ASSERT_TRUE(b.ok() && *b);
      double y = 0;
      r = (*b)->get("y", y);
    }
    ASSERT_FALSE(r.ok()) << c.text;
    EXPECT_EQ(r.message(), c.expect);
    EXPECT_EQ(r.code(), StatusCode::kInvalidArgument);
  }
}

TEST(TomlReader, RequiredKeysTablesAndChoices) {
  const TomlDocument d = doc("frame = \"xyz\"\n[t]\nz = 1\n");
  const TomlTable root = d.root();
  double v = 0;
  auto missing = root.get_required("v", v);
  ASSERT_FALSE(missing.ok());
  EXPECT_EQ(missing.message(), "t.toml: v: missing (required)");
  auto t = root.required_table("t");
  ASSERT_TRUE(t.ok()) << t.error();
  auto in_t = t->get_required("w", v);
  EXPECT_EQ(in_t.message(), "t.toml:2: t.w: missing (required)");  // the line of its table
  EXPECT_EQ(root.required_table("u").message(), "t.toml: u: missing (required)");
  EXPECT_EQ(root.table("frame").message(),
            "t.toml:1: frame: expected a table ([frame]), got a string");
  const std::array<std::string_view, 2> frames = {"ned", "enu"};
  std::size_t i = 7;
  auto choice = root.get_choice("frame", frames, i);
  EXPECT_EQ(choice.message(), "t.toml:1: frame: expected \"ned\" or \"enu\", got \"xyz\"");
  EXPECT_EQ(i, 7u);
}

TEST(TomlReader, SyntaxErrorsAndMissingFiles) {
  auto bad = TomlDocument::parse("a = 1\n[b\n", "s.toml");
  ASSERT_FALSE(bad.ok());
  EXPECT_EQ(bad.message().rfind("s.toml:2: TOML syntax error: ", 0), 0u) << bad.error();
  auto none = TomlDocument::load("/nonexistent/dir/x.toml");
  ASSERT_FALSE(none.ok());
  EXPECT_EQ(none.code(), StatusCode::kNotFound);
  EXPECT_EQ(none.message().rfind("/nonexistent/dir/x.toml: cannot open: ", 0), 0u);
  const std::string path = ::testing::TempDir() + "/toml_reader_test.toml";
  {
    std::ofstream f(path);
    f << "k = 3\n";
  }
  auto loaded = TomlDocument::load(path);
  ASSERT_TRUE(loaded.ok()) << loaded.error();
  std::int64_t k = 0;
  EXPECT_TRUE(loaded->root().get("k", k).ok());
  EXPECT_EQ(k, 3);
  EXPECT_EQ(loaded->source(), path);
  std::remove(path.c_str());
}

}  // namespace
}  // namespace ahrs::host
