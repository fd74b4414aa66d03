#pragma once
// Strict YAML reading for scenario files: every value is read through a
// YamlReader that knows its file, line and field path, unknown keys are errors,
// and every error is a core::ValidationError whose message reads
//   "step.yaml:12: vehicles[0].inertia: not positive definite".
#include <yaml-cpp/yaml.h>

#include <Eigen/Core>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "core/option_table.hpp"
#include "core/validation.hpp"

namespace ocplab::problems::io {

class YamlReader {
 public:
  /// Parses a file (throws ValidationError "<file>: ..." on I/O or syntax errors).
  static YamlReader from_file(const std::string& path);
  /// Parses text; `name` stands in for the file name in messages.
  static YamlReader from_string(const std::string& text, const std::string& name);

  /// The field path of this node ("" for the document root).
  [[nodiscard]] const std::string& path() const { return path_; }
  [[nodiscard]] const std::string& file() const { return *file_; }
  [[nodiscard]] bool is_map() const { return node_.IsMap(); }
  [[nodiscard]] bool is_sequence() const { return node_.IsSequence(); }
  [[nodiscard]] bool is_scalar() const { return node_.IsScalar(); }
  [[nodiscard]] bool has(const std::string& key) const;
  [[nodiscard]] std::size_t size() const { return node_.size(); }

  /// A child of a map (marks the key as known).  Throws if absent.
  [[nodiscard]] YamlReader operator[](const std::string& key) const;
  /// A child if present (marks the key as known either way).
  [[nodiscard]] std::optional<YamlReader> optional(const std::string& key) const;
  /// An element of a sequence.
  [[nodiscard]] YamlReader operator[](std::size_t index) const;
  /// Keys of a map, in file order.
  [[nodiscard]] std::vector<std::string> keys() const;

  [[nodiscard]] double as_double() const;
  [[nodiscard]] int as_int() const;
  [[nodiscard]] bool as_bool() const;
  [[nodiscard]] std::string as_string() const;
  /// One of `allowed` (the error lists them).
  [[nodiscard]] std::string as_enum(const std::vector<std::string>& allowed) const;
  /// A sequence of exactly n numbers (n < 0: any length).
  [[nodiscard]] Eigen::VectorXd as_vector(int n = -1) const;
  /// A sequence of rows, each of `cols` numbers.
  [[nodiscard]] Eigen::MatrixXd as_matrix(int rows, int cols) const;

  /// Convenience: value of an optional key or the default.
  [[nodiscard]] double get_double(const std::string& key, double fallback) const;
  [[nodiscard]] int get_int(const std::string& key, int fallback) const;
  [[nodiscard]] bool get_bool(const std::string& key, bool fallback) const;
  [[nodiscard]] std::string get_string(const std::string& key, const std::string& fallback) const;

  /// This node as YAML text (flow style where the file used it).
  [[nodiscard]] std::string dump() const;

  /// Throws for the first key of this map that no accessor asked for.
  void reject_unknown_keys() const;
  /// Throws ValidationError "<file>:<line>: <path>: <message>" located at this node.
  [[noreturn]] void fail(const std::string& message) const;
  /// "<file>:<line>: <path>" prefix of this node (for errors raised elsewhere).
  [[nodiscard]] std::string where() const;

 private:
  YamlReader(YAML::Node node, std::string path, std::shared_ptr<const std::string> file,
             std::shared_ptr<std::set<std::string>> seen, int line);
  [[nodiscard]] std::string child_path(const std::string& key) const;
  /// A key of this map as text; throws (located at the key) for a non-scalar key.
  [[nodiscard]] std::string key_text(const YAML::Node& key) const;

  YAML::Node node_;
  std::string path_;
  std::shared_ptr<const std::string> file_;
  std::shared_ptr<std::set<std::string>> seen_;  // paths of keys asked for, shared by the whole document
  int line_ = 0;                                // 1-based line of this node (0 = unknown)
};

/// Reads the rows of `table` present in the map `section` into s: each value one
/// scalar, parsed and checked by its row, errors located at its line.  Keys that are
/// neither rows nor in `others` (keys the caller reads itself) are rejected first,
/// so a misspelt key is reported as unknown.
template <class S>
void read_table(const YamlReader& section, const core::OptionTable<S>& table, S& s,
                const std::vector<std::string>& others = {}) {
  if (!section.is_map()) section.fail("must be a map");
  for (const std::string& key : table.keys()) (void)section.optional(key);
  for (const std::string& key : others) (void)section.optional(key);
  section.reject_unknown_keys();
  for (const auto& row : table.rows()) {
    if (const auto value = section.optional(row.key)) {
      if (!value->is_scalar()) value->fail("must be a single value");
      row.set(s, value->as_string(), value->where());
    }
  }
}

}  // namespace ocplab::problems::io
