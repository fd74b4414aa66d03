// core::OptionTable and core::EnumTable: parsing, checks naming the option, unknown
// keys listing the known ones, the canonical writer reading back, the docs rows.
#include "core/option_table.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace ocplab::core {
namespace {

enum class Color { red, green };

const EnumTable<Color>& colors() {
  static const EnumTable<Color> t("color", {{Color::red, "red"}, {Color::green, "green"}}, {{Color::green, "g"}});
  return t;
}

struct Inner {
  int steps = 1;
};

struct Opts {
  double tol = 1e-6;
  int iterations = 10;
  bool verbose = false;
  std::string solver = "a";
  Color color = Color::red;
  Inner inner;
};

const OptionTable<Opts>& table() {
  using T = OptionTable<Opts>;
  static const T t("thing", {T::real("tol", &Opts::tol, RealRange::positive(), "tolerance"),
                             T::integer("iterations", &Opts::iterations, 1, 100, "iterations"),
                             T::flag("verbose", &Opts::verbose, "talk"),
                             T::choice("solver", &Opts::solver, {"a", "b"}, "which"),
                             T::enumeration("color", &Opts::color, colors(), "paint"),
                             T::integer("steps", [](auto& o) -> auto& { return o.inner.steps; }, 1, 5, "nested")});
  return t;
}

std::string error_of(const std::string& key, const std::string& value) {
  Opts o;
  try {
    table().set(o, key, value, "planner.options");
  } catch (const ValidationError& e) {
    return e.what();
  }
  return "";
}

TEST(OptionTable, ParsesEveryKindIntoItsMember) {
  Opts o;
  table().set_all(o, {{"tol", "1e-9"}, {"iterations", "42"}, {"verbose", "yes"}, {"solver", "b"}, {"color", "g"},
                      {"steps", "3"}});
  EXPECT_EQ(o.tol, 1e-9);
  EXPECT_EQ(o.iterations, 42);
  EXPECT_TRUE(o.verbose);
  EXPECT_EQ(o.solver, "b");
  EXPECT_EQ(o.color, Color::green);
  EXPECT_EQ(o.inner.steps, 3);
}

TEST(OptionTable, BadValuesNameTheOptionAndTheReason) {
  EXPECT_EQ(error_of("tol", "-1"), "planner.options.tol: must be positive (got -1)");
  EXPECT_EQ(error_of("tol", "abc"), "planner.options.tol: must be a number (got 'abc')");
  EXPECT_EQ(error_of("tol", "nan"), "planner.options.tol: must not be NaN");
  EXPECT_EQ(error_of("tol", ".inf"), "planner.options.tol: must be finite (got inf)");
  EXPECT_EQ(error_of("iterations", "2.5"), "planner.options.iterations: must be an integer (got 2.5)");
  EXPECT_EQ(error_of("iterations", "101"), "planner.options.iterations: must be at most 100 (got 101)");
  EXPECT_EQ(error_of("verbose", "maybe"), "planner.options.verbose: must be true or false (got 'maybe')");
  EXPECT_EQ(error_of("solver", "c"), "planner.options.solver: unknown value 'c' (expected one of: a, b)");
  EXPECT_EQ(error_of("color", "blue"), "planner.options.color: unknown value 'blue' (expected one of: red, green)");
  EXPECT_EQ(error_of("colour", "red"),
            "planner.options.colour: unknown option of thing (known: tol, iterations, verbose, solver, color, steps)");
  EXPECT_EQ(error_of("tol", "1e-3"), "");
}

TEST(OptionTable, IsValidNamesTheFirstBadOption) {
  Opts o;
  std::string error;
  EXPECT_TRUE(table().is_valid(o, &error));
  o.inner.steps = 9;
  EXPECT_FALSE(table().is_valid(o, &error));
  EXPECT_EQ(error, "steps: must be at most 5 (got 9)");
  o.inner.steps = 1;
  o.tol = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(table().is_valid(o, &error));
  EXPECT_EQ(error, "tol: must not be NaN");
  o.tol = 1.0;
  o.solver = "z";
  EXPECT_FALSE(table().is_valid(o, &error));
  EXPECT_EQ(error.rfind("solver: ", 0), 0u) << error;
}

TEST(OptionTable, CanonicalTextReadsBackAndEveryRowOwnsItsLine) {
  Opts o;
  o.tol = 0.1 + 0.2;  // not a short decimal: the writer must round-trip it exactly
  o.iterations = 7;
  o.color = Color::green;
  const std::string text = table().canonical(o);
  EXPECT_NE(text.find("color: green\n"), std::string::npos) << text;
  Opts back;
  for (const auto& row : table().rows()) table().set(back, row.key, row.text(o));
  EXPECT_EQ(table().canonical(back), text);
  EXPECT_EQ(back.tol, o.tol);
  // Changing one member changes exactly its row: no two rows share a member and
  // every row is in the hash.
  const Opts d;
  const std::vector<std::pair<std::string, std::string>> other = {
      {"tol", "0.5"}, {"iterations", "3"}, {"verbose", "true"}, {"solver", "b"}, {"color", "green"}, {"steps", "2"}};
  for (const auto& [key, value] : other) {
    Opts m;
    table().set(m, key, value);
    EXPECT_NE(table().hash(m), table().hash(d)) << key;
    for (const auto& row : table().rows()) EXPECT_EQ(row.text(m) != row.text(d), row.key == key) << key << " " << row.key;
  }
}

TEST(OptionTable, MarkdownListsEveryKeyWithItsDefault) {
  const std::string md = table().markdown();
  EXPECT_NE(md.find("| `tol` | `1e-06` | > 0 | tolerance |"), std::string::npos) << md;
  EXPECT_NE(md.find("| `color` | `red` | red \\| green | paint |"), std::string::npos) << md;
  EXPECT_NE(md.find("| `steps` | `1` | 1 .. 5 | nested |"), std::string::npos) << md;
}

TEST(EnumTable, AliasesParseToTheCanonicalName) {
  EXPECT_EQ(colors().parse("f", "g"), Color::green);
  EXPECT_EQ(colors().canonical("f", "g"), "green");
  EXPECT_EQ(colors().name(Color::red), "red");
  EXPECT_EQ(colors().names(), (std::vector<std::string>{"red", "green"}));
  EXPECT_FALSE(colors().find("blue").has_value());
}

TEST(OptionText, RealsRoundTripAndInfinitiesAreYamls) {
  for (double v : {0.1, 1.0 / 3.0, 1e-300, -2.5e17, 0.0}) EXPECT_EQ(parse_real("x", format_real(v)), v);
  EXPECT_EQ(format_real(std::numeric_limits<double>::infinity()), ".inf");
  EXPECT_EQ(parse_real("x", "-.inf"), -std::numeric_limits<double>::infinity());
  EXPECT_THROW((void)parse_real("x", "1.0abc"), ValidationError);
  EXPECT_THROW((void)parse_real("x", ""), ValidationError);
  EXPECT_EQ(RealRange::open(0.0, 0.5).check(0.5), "must be in (0, 0.5) (got 0.5)");
  EXPECT_EQ(RealRange::greater_than(1.0).check(1.0), "must be > 1 (got 1)");
  EXPECT_EQ(RealRange::nonnegative().check(-0.1), "must be non-negative (got -0.1)");
  EXPECT_EQ(hex64(fnv1a("")), "cbf29ce484222325");  // FNV-1a 64 offset basis
}

}  // namespace
}  // namespace ocplab::core
