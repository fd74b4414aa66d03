#pragma once
// Declarative option tables.  One row per option of an options struct (or of a
// scenario section): its key, how to reach the member, how to parse it from text,
// its check and a one-line doc.  A table gives
//   - parsing from text (`--option key=value`, `planner.options`, a YAML scalar),
//     every error a ValidationError naming "<prefix>.<key>";
//   - is_valid() of a struct built in code, naming the first bad option;
//   - the list of known keys (the "unknown option" message);
//   - the canonical writer ("key: value" per row, values that read back exactly),
//     and so a hash that no option can be missing from;
//   - the Markdown rows of the docs (key, default, doc).
// Each enum has one EnumTable: canonical names, aliases, to_string.
#include <cstdint>
#include <functional>
#include <initializer_list>
#include <optional>
#include <string>
#include <string_view>
#include <type_traits>
#include <utility>
#include <vector>

#include "core/validation.hpp"

namespace ocplab::core {

/// A number: decimal or scientific, or inf / .inf / -inf / -.inf; NaN and trailing
/// text are errors naming `field`.
double parse_real(const std::string& field, std::string_view text);
/// An integer (a number without fractional part, |v| <= 1e9).
int parse_integer(const std::string& field, std::string_view text);
/// true / false (yes / no accepted).
bool parse_flag(const std::string& field, std::string_view text);
/// The shortest decimal text that parses back to exactly v; .inf / -.inf.
std::string format_real(double v);
/// FNV-1a 64 of the bytes of text.
std::uint64_t fnv1a(std::string_view text);
/// 16 lower-case hex digits.
std::string hex64(std::uint64_t value);
/// "a, b, c".
std::string join_names(const std::vector<std::string>& names);

/// The allowed interval of a real option (and its message).
struct RealRange {
  double lower = -1e308, upper = 1e308;
  bool lower_open = false, upper_open = false;
  bool finite = true;  // infinities are rejected (the bounds above are then finite too)

  static RealRange any() { return {}; }
  static RealRange any_or_inf() { return {-1e308, 1e308, false, false, false}; }
  static RealRange positive() { return {0.0, 1e308, true, false, true}; }
  static RealRange nonnegative() { return {0.0, 1e308, false, false, true}; }
  static RealRange at_least(double v) { return {v, 1e308, false, false, true}; }
  static RealRange greater_than(double v) { return {v, 1e308, true, false, true}; }
  static RealRange open(double lo, double hi) { return {lo, hi, true, true, true}; }
  static RealRange closed(double lo, double hi) { return {lo, hi, false, false, true}; }
  /// "" when v is allowed, else the reason ("must be positive (got -1)").
  [[nodiscard]] std::string check(double v) const;
  /// "> 0", ">= 0", "in (0, 0.5)", "any" (for the docs).
  [[nodiscard]] std::string describe() const;
};

/// One enum's names: the canonical name of every value (in order) and aliases.
template <class E>
class EnumTable {
 public:
  struct Name {
    E value;
    std::string name;
  };
  EnumTable(std::string what, std::vector<Name> names, std::vector<Name> aliases = {})
      : what_(std::move(what)), names_(std::move(names)), aliases_(std::move(aliases)) {}

  [[nodiscard]] const std::string& what() const { return what_; }
  /// The value of a canonical name or an alias.
  [[nodiscard]] std::optional<E> find(std::string_view text) const {
    for (const auto* list : {&names_, &aliases_}) {
      for (const Name& n : *list) {
        if (n.name == text) return n.value;
      }
    }
    return std::nullopt;
  }
  /// find() or ValidationError(field, "unknown value 'x' (expected one of: a, b, c)"), the
  /// wording of every enum and choice.
  [[nodiscard]] E parse(const std::string& field, std::string_view text) const {
    if (const auto v = find(text)) return *v;
    throw ValidationError(field, "unknown value '" + std::string(text) + "' (expected one of: " + expected() + ")");
  }
  [[nodiscard]] const std::string& name(E value) const {
    for (const Name& n : names_) {
      if (n.value == value) return n.name;
    }
    throw ValidationError(what_, "value without a name");
  }
  /// The canonical names, in order.
  [[nodiscard]] std::vector<std::string> names() const {
    std::vector<std::string> out;
    for (const Name& n : names_) out.push_back(n.name);
    return out;
  }
  /// The canonical name of a name or alias (throws like parse()).
  [[nodiscard]] std::string canonical(const std::string& field, std::string_view text) const {
    return name(parse(field, text));
  }
  /// "a, b, c".
  [[nodiscard]] std::string expected() const { return join_names(names()); }

 private:
  std::string what_;
  std::vector<Name> names_;
  std::vector<Name> aliases_;
};

/// One row of an OptionTable.
template <class S>
struct Option {
  std::string key;
  std::string doc;
  /// Parses text, checks and assigns; throws ValidationError(field, reason).
  std::function<void(S&, std::string_view, const std::string& field)> set;
  /// The value as canonical text (parses back to the same value).
  std::function<std::string(const S&)> text;
  /// "" when the value is valid, else the reason.
  std::function<std::string(const S&)> check;
  /// The allowed values for the docs ("> 0", "structured | condensed", "true | false").
  std::string allowed;
};

template <class S>
class OptionTable {
 public:
  using Row = Option<S>;

  /// `owner` names the table in messages ("backend altro", "controller").
  OptionTable(std::string owner, std::vector<Row> rows) : owner_(std::move(owner)), rows_(std::move(rows)) {}

  [[nodiscard]] const std::string& owner() const { return owner_; }
  [[nodiscard]] const std::vector<Row>& rows() const { return rows_; }
  [[nodiscard]] std::vector<std::string> keys() const {
    std::vector<std::string> out;
    for (const Row& r : rows_) out.push_back(r.key);
    return out;
  }
  [[nodiscard]] const Row* find(std::string_view key) const {
    for (const Row& r : rows_) {
      if (r.key == key) return &r;
    }
    return nullptr;
  }

  /// Sets option `key` from text; `prefix` (e.g. "planner.options") is prepended to the
  /// field of every error.  Unknown keys are errors that list the known ones.
  void set(S& s, const std::string& key, std::string_view value, const std::string& prefix = "") const {
    const std::string field = prefix.empty() ? key : prefix + "." + key;
    const Row* row = find(key);
    if (row == nullptr) throw ValidationError(field, "unknown option of " + owner_ + " (known: " + join_names(keys()) + ")");
    row->set(s, value, field);
  }
  void set_all(S& s, const std::vector<std::pair<std::string, std::string>>& values,
               const std::string& prefix = "") const {
    for (const auto& [k, v] : values) set(s, k, v, prefix);
  }

  /// Ceres-style: false and *error = "<key>: <reason>" for the first bad option.
  bool is_valid(const S& s, std::string* error) const {
    for (const Row& r : rows_) {
      const std::string why = r.check(s);
      if (!why.empty()) {
        if (error != nullptr) *error = r.key + ": " + why;
        return false;
      }
    }
    return true;
  }

  /// "key: value\n" for every row, in table order.
  [[nodiscard]] std::string canonical(const S& s) const {
    std::string out;
    for (const Row& r : rows_) out += r.key + ": " + r.text(s) + "\n";
    return out;
  }
  [[nodiscard]] std::uint64_t hash(const S& s) const { return fnv1a(canonical(s)); }

  /// Markdown rows "| `key` | `default` | allowed | doc |" of the defaults `d`.
  [[nodiscard]] std::string markdown(const S& d = S{}) const {
    std::string out = "| key | default | allowed | meaning |\n|---|---|---|---|\n";
    for (const Row& r : rows_) {
      const std::string value = r.text(d);
      out += "| `" + r.key + "` | " + (value.empty() ? std::string("—") : "`" + value + "`") + " | " + r.allowed +
             " | " + r.doc + " |\n";
    }
    return out;
  }

  // Row builders.  `access` is a member pointer or a callable `(auto& s) -> auto&`
  // (for nested members: [](auto& o) -> auto& { return o.rk4.substeps; }).

  template <class Access>
  static Row real(std::string key, Access access, RealRange range, std::string doc) {
    return {std::move(key), std::move(doc),
            [access, range](S& s, std::string_view text, const std::string& field) {
              const double v = parse_real(field, text);
              if (const std::string why = range.check(v); !why.empty()) throw ValidationError(field, why);
              get(s, access) = v;
            },
            [access](const S& s) { return format_real(get(s, access)); },
            [access, range](const S& s) { return range.check(get(s, access)); }, range.describe()};
  }

  template <class Access>
  static Row integer(std::string key, Access access, int lower, int upper, std::string doc) {
    const auto check = [lower, upper](int v) -> std::string {
      if (v < lower) return "must be at least " + std::to_string(lower) + " (got " + std::to_string(v) + ")";
      if (v > upper) return "must be at most " + std::to_string(upper) + " (got " + std::to_string(v) + ")";
      return "";
    };
    std::string allowed = upper >= 1000000000 ? ">= " + std::to_string(lower)
                                               : std::to_string(lower) + " .. " + std::to_string(upper);
    return {std::move(key), std::move(doc),
            [access, check](S& s, std::string_view text, const std::string& field) {
              const int v = parse_integer(field, text);
              if (const std::string why = check(v); !why.empty()) throw ValidationError(field, why);
              get(s, access) = v;
            },
            [access](const S& s) { return std::to_string(get(s, access)); },
            [access, check](const S& s) { return check(get(s, access)); }, std::move(allowed)};
  }

  template <class Access>
  static Row flag(std::string key, Access access, std::string doc) {
    return {std::move(key), std::move(doc),
            [access](S& s, std::string_view text, const std::string& field) {
              get(s, access) = parse_flag(field, text);
            },
            [access](const S& s) { return std::string(get(s, access) ? "true" : "false"); },
            [](const S&) { return std::string(); }, "true \\| false"};
  }

  /// A string member restricted to `names`.
  template <class Access>
  static Row choice(std::string key, Access access, std::vector<std::string> names, std::string doc) {
    const auto check = [names](const std::string& v) -> std::string {
      for (const std::string& n : names) {
        if (n == v) return "";
      }
      return "unknown value '" + v + "' (expected one of: " + join_names(names) + ")";
    };
    std::string allowed;
    for (const std::string& n : names) allowed += (allowed.empty() ? "" : " \\| ") + n;
    return {std::move(key), std::move(doc),
            [access, check](S& s, std::string_view text, const std::string& field) {
              const std::string v(text);
              if (const std::string why = check(v); !why.empty()) throw ValidationError(field, why);
              get(s, access) = v;
            },
            [access](const S& s) { return std::string(get(s, access)); },
            [access, check](const S& s) { return check(get(s, access)); }, std::move(allowed)};
  }

  /// An enum member named by `table` (aliases accepted, the canonical name written).
  template <class E, class Access>
  static Row enumeration(std::string key, Access access, const EnumTable<E>& table, std::string doc) {
    std::string allowed;
    for (const std::string& n : table.names()) allowed += (allowed.empty() ? "" : " \\| ") + n;
    return {std::move(key), std::move(doc),
            [access, &table](S& s, std::string_view text, const std::string& field) {
              get(s, access) = table.parse(field, text);
            },
            [access, &table](const S& s) { return table.name(get(s, access)); },
            [](const S&) { return std::string(); }, std::move(allowed)};
  }

  /// A string member holding the canonical name of `table` (aliases accepted on input).
  template <class E, class Access>
  static Row name_in(std::string key, Access access, const EnumTable<E>& table, std::string doc) {
    std::string allowed;
    for (const std::string& n : table.names()) allowed += (allowed.empty() ? "" : " \\| ") + n;
    return {std::move(key), std::move(doc),
            [access, &table](S& s, std::string_view text, const std::string& field) {
              get(s, access) = table.canonical(field, text);
            },
            [access](const S& s) { return std::string(get(s, access)); },
            [access, &table](const S& s) -> std::string {
              const std::string& v = get(s, access);
              return table.find(v) ? "" : "unknown value '" + v + "' (expected one of: " + table.expected() + ")";
            },
            std::move(allowed)};
  }

  /// A row of its own: parse-and-assign, canonical text and check.
  static Row custom(std::string key, std::function<void(S&, std::string_view, const std::string&)> set,
                    std::function<std::string(const S&)> text, std::function<std::string(const S&)> check,
                    std::string allowed, std::string doc) {
    return {std::move(key), std::move(doc), std::move(set), std::move(text), std::move(check), std::move(allowed)};
  }

  /// Free text (any scalar).
  template <class Access>
  static Row text(std::string key, Access access, std::string doc) {
    return {std::move(key), std::move(doc),
            [access](S& s, std::string_view value, const std::string&) { get(s, access) = std::string(value); },
            [access](const S& s) { return std::string(get(s, access)); }, [](const S&) { return std::string(); },
            "text"};
  }

 private:
  template <class T, class Access>
  static decltype(auto) get(T& s, const Access& access) {
    if constexpr (std::is_member_object_pointer_v<Access>) {
      return (s.*access);
    } else {
      return access(s);
    }
  }

  std::string owner_;
  std::vector<Row> rows_;
};

}  // namespace ocplab::core
