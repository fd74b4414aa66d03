#include "problems/io/yaml_reader.hpp"

#include <cmath>
#include <fstream>
#include <limits>
#include <sstream>

namespace ocplab::problems::io {
namespace {

int line_of(const YAML::Node& n, int fallback) {
  const YAML::Mark m = n.Mark();
  return m.line >= 0 && !n.IsNull() ? m.line + 1 : fallback;
}

std::string file_name_only(const std::string& path) {
  const auto slash = path.find_last_of('/');
  return slash == std::string::npos ? path : path.substr(slash + 1);
}

}  // namespace

YamlReader::YamlReader(YAML::Node node, std::string path, std::shared_ptr<const std::string> file,
                       std::shared_ptr<std::set<std::string>> seen, int line)
    : node_(std::move(node)), path_(std::move(path)), file_(std::move(file)), seen_(std::move(seen)), line_(line) {}

YamlReader YamlReader::from_string(const std::string& text, const std::string& name) {
  auto file = std::make_shared<const std::string>(name);
  try {
    YAML::Node root = YAML::Load(text);
    if (!root.IsMap()) throw core::ValidationError(name, "the document must be a map of sections");
    return YamlReader(root, "", file, std::make_shared<std::set<std::string>>(), 1);
  } catch (const YAML::ParserException& e) {
    throw core::ValidationError(name + ":" + std::to_string(e.mark.line + 1), "YAML syntax error: " + e.msg);
  } catch (const YAML::Exception& e) {  // any other failure of the parser is bad input too
    throw core::ValidationError(name + (e.mark.is_null() ? "" : ":" + std::to_string(e.mark.line + 1)),
                                "YAML error: " + e.msg);
  }
}

YamlReader YamlReader::from_file(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw core::ValidationError(path, "cannot open the file");
  std::stringstream buffer;
  buffer << in.rdbuf();
  return from_string(buffer.str(), file_name_only(path));
}

std::string YamlReader::child_path(const std::string& key) const { return path_.empty() ? key : path_ + "." + key; }

std::string YamlReader::dump() const { return YAML::Dump(node_); }

std::string YamlReader::where() const {
  std::string w = *file_;
  if (line_ > 0) w += ":" + std::to_string(line_);
  if (!path_.empty()) w += ": " + path_;
  return w;
}

void YamlReader::fail(const std::string& message) const { throw core::ValidationError(where(), message); }

bool YamlReader::has(const std::string& key) const { return node_.IsMap() && node_[key].IsDefined(); }

YamlReader YamlReader::operator[](const std::string& key) const {
  if (!node_.IsMap()) fail("must be a map (with key '" + key + "')");
  seen_->insert(child_path(key));
  const YAML::Node child = node_[key];
  if (!child.IsDefined()) fail("missing required key '" + key + "'");
  return YamlReader(child, child_path(key), file_, seen_, line_of(child, line_));
}

std::optional<YamlReader> YamlReader::optional(const std::string& key) const {
  if (!node_.IsMap()) fail("must be a map");
  seen_->insert(child_path(key));
  const YAML::Node child = node_[key];
  if (!child.IsDefined() || child.IsNull()) return std::nullopt;
  return YamlReader(child, child_path(key), file_, seen_, line_of(child, line_));
}

YamlReader YamlReader::operator[](std::size_t index) const {
  if (!node_.IsSequence()) fail("must be a list");
  if (index >= node_.size()) fail("has no element " + std::to_string(index));
  const YAML::Node child = node_[index];
  return YamlReader(child, path_ + "[" + std::to_string(index) + "]", file_, seen_, line_of(child, line_));
}

std::string YamlReader::key_text(const YAML::Node& key) const {
  // A list, a map or null as a key ({[0, 1]: 2}, "? : 1") is valid YAML but names
  // no field; YAML's own conversion would throw YAML::TypedBadConversion here.
  if (key.IsScalar()) return key.Scalar();
  const int line = key.Mark().line >= 0 ? key.Mark().line + 1 : line_;
  const char* what = key.IsSequence() ? "a list" : key.IsMap() ? "a map" : "null";
  throw core::ValidationError(*file_ + ":" + std::to_string(line) + (path_.empty() ? "" : ": " + path_),
                              std::string("map keys must be names, not ") + what);
}

std::vector<std::string> YamlReader::keys() const {
  if (!node_.IsMap()) fail("must be a map");
  std::vector<std::string> out;
  for (const auto& kv : node_) out.push_back(key_text(kv.first));
  return out;
}

double YamlReader::as_double() const {
  if (!node_.IsScalar()) fail("must be a number");
  return core::parse_real(where(), node_.Scalar());
}

int YamlReader::as_int() const {
  if (!node_.IsScalar()) fail("must be a number");
  return core::parse_integer(where(), node_.Scalar());
}

bool YamlReader::as_bool() const {
  if (!node_.IsScalar()) fail("must be true or false");
  return core::parse_flag(where(), node_.Scalar());
}

std::string YamlReader::as_string() const {
  if (!node_.IsScalar()) fail("must be a string");
  return node_.Scalar();
}

std::string YamlReader::as_enum(const std::vector<std::string>& allowed) const {
  const std::string s = as_string();
  std::string list;
  for (const std::string& a : allowed) {
    if (a == s) return s;
    list += (list.empty() ? "" : ", ") + a;
  }
  fail("unknown value '" + s + "' (expected one of: " + list + ")");
}

Eigen::VectorXd YamlReader::as_vector(int n) const {
  if (!node_.IsSequence()) fail("must be a list of numbers");
  if (n >= 0 && static_cast<int>(node_.size()) != n) {
    fail("must have " + std::to_string(n) + " entries (got " + std::to_string(node_.size()) + ")");
  }
  Eigen::VectorXd v(static_cast<Eigen::Index>(node_.size()));
  for (std::size_t i = 0; i < node_.size(); ++i) v[static_cast<Eigen::Index>(i)] = (*this)[i].as_double();
  return v;
}

Eigen::MatrixXd YamlReader::as_matrix(int rows, int cols) const {
  if (!node_.IsSequence() || static_cast<int>(node_.size()) != rows) {
    fail("must be a list of " + std::to_string(rows) + " rows");
  }
  Eigen::MatrixXd m(rows, cols);
  for (int r = 0; r < rows; ++r) m.row(r) = (*this)[static_cast<std::size_t>(r)].as_vector(cols).transpose();
  return m;
}

double YamlReader::get_double(const std::string& key, double fallback) const {
  const auto c = optional(key);
  return c ? c->as_double() : fallback;
}
int YamlReader::get_int(const std::string& key, int fallback) const {
  const auto c = optional(key);
  return c ? c->as_int() : fallback;
}
bool YamlReader::get_bool(const std::string& key, bool fallback) const {
  const auto c = optional(key);
  return c ? c->as_bool() : fallback;
}
std::string YamlReader::get_string(const std::string& key, const std::string& fallback) const {
  const auto c = optional(key);
  return c ? c->as_string() : fallback;
}

void YamlReader::reject_unknown_keys() const {
  if (!node_.IsMap()) return;
  for (const auto& kv : node_) {
    const std::string key = key_text(kv.first);
    if (!seen_->count(child_path(key))) {
      const int line = kv.first.Mark().line + 1;
      throw core::ValidationError(*file_ + ":" + std::to_string(line) + ": " + child_path(key), "unknown key");
    }
  }
}

}  // namespace ocplab::problems::io
