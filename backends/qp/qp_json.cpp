#include "backends/qp/qp_json.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <ostream>
#include <sstream>
#include <stdexcept>
#include <system_error>

#include "core/validation.hpp"

namespace ocplab::qp {
namespace {

using nlohmann::json;

constexpr const char* kFormat = "ocplab-ocp-qp";
constexpr int kVersion = 1;

std::size_t idx(int k) { return static_cast<std::size_t>(k); }

// ---- writing ---------------------------------------------------------------

json matrix_json(const Eigen::MatrixXd& m) {
  json a = json::array();
  for (Eigen::Index r = 0; r < m.rows(); ++r) {
    json row = json::array();
    for (Eigen::Index c = 0; c < m.cols(); ++c) row.push_back(number_json(m(r, c)));
    a.push_back(std::move(row));
  }
  return a;
}

// Key order of a stage in the written file (json objects sort their keys).
constexpr std::initializer_list<const char*> kStageKeys = {
    "k",   "nx",  "nu", "ng", "A",  "B",  "b",    "Q",  "S",  "R",  "q",  "r", "lbx",
    "ubx", "lbu", "ubu", "C", "D",  "lg", "ug",   "ns", "idxs", "zl", "zu", "Zl", "Zu"};

// ---- reading ---------------------------------------------------------------

std::string at(const std::string& field, Eigen::Index i) { return field + "[" + std::to_string(i) + "]"; }

std::string stage_field(int k, const char* key) { return "stages[" + std::to_string(k) + "]." + key; }

/// A number; "inf"/"-inf" only when infinities are allowed (bounds).
double read_number(const json& v, const std::string& field, bool allow_inf) {
  if (v.is_string()) {
    const auto& s = v.get_ref<const std::string&>();
    if (s == "nan" || s == "NaN") throw core::ValidationError(field, "NaN is not allowed");
    if (s == "inf" || s == "-inf") {
      if (!allow_inf) throw core::ValidationError(field, "must be finite (got \"" + s + "\")");
      return s == "inf" ? kInf : -kInf;
    }
    throw core::ValidationError(field, "expected a number, got the string \"" + s + "\"");
  }
  if (!v.is_number()) throw core::ValidationError(field, std::string("expected a number, got ") + v.type_name());
  const double d = v.get<double>();
  if (std::isnan(d)) throw core::ValidationError(field, "NaN is not allowed");
  if (std::isinf(d)) {
    if (!allow_inf) throw core::ValidationError(field, "must be finite (got " + core::format_number(d) + ")");
    // A literal overflowing a double (1e999) is not the documented spelling.
    throw core::ValidationError(field, "out of the range of a double; write infinities as \"inf\" or \"-inf\"");
  }
  return d;
}

int read_int(const json& obj, const std::string& key, const std::string& field, int min_value) {
  if (!obj.contains(key)) throw core::ValidationError(field, "missing");
  const json& v = obj.at(key);
  if (!v.is_number_integer()) throw core::ValidationError(field, std::string("expected an integer, got ") + v.type_name());
  const auto i = v.get<long long>();
  if (i < min_value || i > 1'000'000'000)
    throw core::ValidationError(field, "must be >= " + std::to_string(min_value) + " (got " + std::to_string(i) + ")");
  return static_cast<int>(i);
}

Eigen::VectorXd read_vector(const json& v, const std::string& field, int n, bool allow_inf) {
  if (!v.is_array()) throw core::ValidationError(field, std::string("expected an array, got ") + v.type_name());
  if (static_cast<int>(v.size()) != n)
    throw core::ValidationError(field,
                                "expected " + std::to_string(n) + " entries, got " + std::to_string(v.size()));
  Eigen::VectorXd out(n);
  for (int i = 0; i < n; ++i) out[i] = read_number(v[idx(i)], at(field, i), allow_inf);
  return out;
}

Eigen::MatrixXd read_matrix(const json& v, const std::string& field, int rows, int cols) {
  const std::string expected = "expected " + std::to_string(rows) + " x " + std::to_string(cols);
  if (!v.is_array()) throw core::ValidationError(field, expected + " (an array of rows), got " + v.type_name());
  for (std::size_t r = 0; r < v.size(); ++r) {
    if (!v[r].is_array())
      throw core::ValidationError(at(field, static_cast<Eigen::Index>(r)),
                                  std::string("expected a row (an array), got ") + v[r].type_name());
  }
  const int got_rows = static_cast<int>(v.size());
  const int got_cols = got_rows > 0 ? static_cast<int>(v[0].size()) : 0;
  for (std::size_t r = 1; r < v.size(); ++r) {
    if (static_cast<int>(v[r].size()) != got_cols)
      throw core::ValidationError(field, expected + ", got rows of different lengths (row 0 has " +
                                             std::to_string(got_cols) + " entries, row " + std::to_string(r) +
                                             " has " + std::to_string(v[r].size()) + ")");
  }
  // A matrix without rows is [] whatever its column count.
  if (got_rows != rows || (rows > 0 && got_cols != cols))
    throw core::ValidationError(field, expected + ", got " + std::to_string(got_rows) + " x " + std::to_string(got_cols));
  Eigen::MatrixXd out(rows, cols);
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < cols; ++c)
      out(r, c) = read_number(v[idx(r)][idx(c)], at(at(field, r), c), false);
  }
  return out;
}

const json& require_key(const json& obj, const std::string& key, const std::string& field) {
  if (!obj.contains(key)) throw core::ValidationError(field, "missing");
  return obj.at(key);
}

void check_bounds(const Eigen::VectorXd& lb, const Eigen::VectorXd& ub, const std::string& lb_field,
                  const std::string& ub_field) {
  for (Eigen::Index i = 0; i < lb.size(); ++i) {
    if (lb[i] == kInf) throw core::ValidationError(at(lb_field, i), "a lower bound cannot be +inf");
    if (ub[i] == -kInf) throw core::ValidationError(at(ub_field, i), "an upper bound cannot be -inf");
    if (lb[i] > ub[i])
      throw core::ValidationError(at(lb_field, i), "lower bound " + core::format_number(lb[i]) + " exceeds " +
                                                       at(ub_field, i) + " = " + core::format_number(ub[i]));
  }
}

void reject_unknown_keys(const json& obj, std::initializer_list<const char*> known, const std::string& prefix) {
  for (auto it = obj.begin(); it != obj.end(); ++it) {
    bool found = false;
    for (const char* k : known) found = found || it.key() == k;
    // An empty key still gets a field name a reader can see.
    if (!found) throw core::ValidationError(prefix + (it.key().empty() ? std::string("\"\"") : it.key()), "unknown key");
  }
}

}  // namespace

nlohmann::json number_json(double v) {
  if (std::isnan(v)) return "nan";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  return v;
}

nlohmann::json vector_json(const Eigen::VectorXd& v) {
  nlohmann::json a = nlohmann::json::array();
  for (Eigen::Index i = 0; i < v.size(); ++i) a.push_back(number_json(v[i]));
  return a;
}

json qp_to_json(const OcpQp& qp) {
  const int n = qp.horizon();
  json j;
  j["format"] = kFormat;
  j["version"] = kVersion;
  j["horizon"] = n;
  j["x0"] = vector_json(qp.x0);
  json stages = json::array();
  for (int k = 0; k <= n; ++k) {
    const std::size_t s = idx(k);
    json st;
    st["k"] = k;
    st["nx"] = qp.dims.nx[s];
    st["nu"] = qp.dims.nu[s];
    st["ng"] = qp.dims.ng[s];
    if (k < n) {
      st["A"] = matrix_json(qp.A[s]);
      st["B"] = matrix_json(qp.B[s]);
      st["b"] = vector_json(qp.b[s]);
    }
    st["Q"] = matrix_json(qp.Q[s]);
    st["S"] = matrix_json(qp.S[s]);
    st["R"] = matrix_json(qp.R[s]);
    st["q"] = vector_json(qp.q[s]);
    st["r"] = vector_json(qp.r[s]);
    st["lbx"] = vector_json(qp.lbx[s]);
    st["ubx"] = vector_json(qp.ubx[s]);
    st["lbu"] = vector_json(qp.lbu[s]);
    st["ubu"] = vector_json(qp.ubu[s]);
    st["C"] = matrix_json(qp.C[s]);
    st["D"] = matrix_json(qp.D[s]);
    st["lg"] = vector_json(qp.lg[s]);
    st["ug"] = vector_json(qp.ug[s]);
    if (qp.dims.soft(k) > 0) {  // soft rows: only where a stage has them (older dumps have none)
      st["ns"] = qp.dims.soft(k);
      st["idxs"] = qp.idxs[s];
      st["zl"] = vector_json(qp.zl[s]);
      st["zu"] = vector_json(qp.zu[s]);
      st["Zl"] = vector_json(qp.Zl[s]);
      st["Zu"] = vector_json(qp.Zu[s]);
    }
    stages.push_back(std::move(st));
  }
  j["stages"] = std::move(stages);
  return j;
}

OcpQp qp_from_json(const json& j) {
  if (!j.is_object()) throw core::ValidationError("qp", std::string("expected a JSON object, got ") + j.type_name());
  reject_unknown_keys(j, {"format", "version", "horizon", "x0", "stages"}, "");
  const json& format = require_key(j, "format", "format");
  if (!format.is_string() || format.get_ref<const std::string&>() != kFormat)
    throw core::ValidationError("format", std::string("expected \"") + kFormat + "\", got " + format.dump());
  const int version = read_int(j, "version", "version", 0);
  if (version != kVersion)
    throw core::ValidationError("version", "unsupported version " + std::to_string(version) + " (this reader knows " +
                                               std::to_string(kVersion) + ")");
  const int n = read_int(j, "horizon", "horizon", 1);
  const json& stages = require_key(j, "stages", "stages");
  if (!stages.is_array()) throw core::ValidationError("stages", std::string("expected an array, got ") + stages.type_name());
  if (static_cast<int>(stages.size()) != n + 1)
    throw core::ValidationError("stages", "expected horizon + 1 = " + std::to_string(n + 1) + " stages, got " +
                                              std::to_string(stages.size()));

  // Dimensions first: every block's expected shape depends on them.
  OcpQpDims dims;
  for (int k = 0; k <= n; ++k) {
    const json& st = stages[idx(k)];
    const std::string prefix = "stages[" + std::to_string(k) + "]";
    if (!st.is_object()) throw core::ValidationError(prefix, std::string("expected an object, got ") + st.type_name());
    reject_unknown_keys(st, kStageKeys, prefix + ".");
    const int kk = read_int(st, "k", stage_field(k, "k"), 0);
    if (kk != k) throw core::ValidationError(stage_field(k, "k"), "expected " + std::to_string(k) + ", got " + std::to_string(kk));
    dims.nx.push_back(read_int(st, "nx", stage_field(k, "nx"), 0));
    dims.nu.push_back(read_int(st, "nu", stage_field(k, "nu"), 0));
    dims.ng.push_back(read_int(st, "ng", stage_field(k, "ng"), 0));
    dims.ns.push_back(st.contains("ns") ? read_int(st, "ns", stage_field(k, "ns"), 0) : 0);
    const int rows = dims.nx.back() + dims.nu.back() + dims.ng.back();
    if (dims.ns.back() > rows)
      throw core::ValidationError(stage_field(k, "ns"), "must be <= nx + nu + ng = " + std::to_string(rows) + " (got " +
                                                            std::to_string(dims.ns.back()) + ")");
  }
  if (std::all_of(dims.ns.begin(), dims.ns.end(), [](int v) { return v == 0; })) dims.ns.clear();
  if (dims.nu.back() != 0)
    throw core::ValidationError(stage_field(n, "nu"), "the last stage has no input (must be 0, got " +
                                                          std::to_string(dims.nu.back()) + ")");

  // Not OcpQp(dims): that would allocate every block from the declared dimensions
  // alone (a stage with nx: 1000000000 asks for 8e18 bytes).  Each block is
  // allocated by read_matrix/read_vector after its shape has been checked against
  // the document, so the QP is never larger than the text it came from.
  OcpQp qp;
  qp.dims = dims;
  for (auto* v : {&qp.A, &qp.B}) v->resize(idx(n));
  qp.b.resize(idx(n));
  for (auto* v : {&qp.Q, &qp.S, &qp.R, &qp.C, &qp.D}) v->resize(idx(n + 1));
  for (auto* v : {&qp.q, &qp.r, &qp.lbx, &qp.ubx, &qp.lbu, &qp.ubu, &qp.lg, &qp.ug, &qp.zl, &qp.zu, &qp.Zl, &qp.Zu})
    v->resize(idx(n + 1));
  qp.idxs.resize(idx(n + 1));
  qp.x0 = read_vector(require_key(j, "x0", "x0"), "x0", dims.nx[0], false);
  for (int k = 0; k <= n; ++k) {
    const std::size_t s = idx(k);
    const json& st = stages[s];
    const int nx = dims.nx[s], nu = dims.nu[s], ng = dims.ng[s];
    auto matrix = [&](const char* key, int rows, int cols) {
      const std::string f = stage_field(k, key);
      return read_matrix(require_key(st, key, f), f, rows, cols);
    };
    auto vector = [&](const char* key, int size, bool allow_inf) {
      const std::string f = stage_field(k, key);
      return read_vector(require_key(st, key, f), f, size, allow_inf);
    };
    if (k < n) {
      const int nx1 = dims.nx[s + 1];
      qp.A[s] = matrix("A", nx1, nx);
      qp.B[s] = matrix("B", nx1, nu);
      qp.b[s] = vector("b", nx1, false);
    } else {
      for (const char* key : {"A", "B", "b"}) {
        if (st.contains(key)) throw core::ValidationError(stage_field(k, key), "not allowed at the last stage (no dynamics)");
      }
    }
    qp.Q[s] = matrix("Q", nx, nx);
    qp.S[s] = matrix("S", nu, nx);
    qp.R[s] = matrix("R", nu, nu);
    qp.q[s] = vector("q", nx, false);
    qp.r[s] = vector("r", nu, false);
    qp.lbx[s] = vector("lbx", nx, true);
    qp.ubx[s] = vector("ubx", nx, true);
    qp.lbu[s] = vector("lbu", nu, true);
    qp.ubu[s] = vector("ubu", nu, true);
    qp.C[s] = matrix("C", ng, nx);
    qp.D[s] = matrix("D", ng, nu);
    qp.lg[s] = vector("lg", ng, true);
    qp.ug[s] = vector("ug", ng, true);
    check_bounds(qp.lbx[s], qp.ubx[s], stage_field(k, "lbx"), stage_field(k, "ubx"));
    check_bounds(qp.lbu[s], qp.ubu[s], stage_field(k, "lbu"), stage_field(k, "ubu"));
    check_bounds(qp.lg[s], qp.ug[s], stage_field(k, "lg"), stage_field(k, "ug"));
    const int ns = dims.soft(k);
    for (const char* key : {"idxs", "zl", "zu", "Zl", "Zu"}) {
      if (ns == 0 && st.contains(key)) throw core::ValidationError(stage_field(k, key), "needs ns > 0");
    }
    if (ns > 0) {
      const json& list = require_key(st, "idxs", stage_field(k, "idxs"));
      if (!list.is_array() || static_cast<int>(list.size()) != ns)
        throw core::ValidationError(stage_field(k, "idxs"), "expected an array of ns = " + std::to_string(ns) + " rows");
      for (std::size_t i = 0; i < list.size(); ++i) {
        const std::string f = stage_field(k, "idxs") + "[" + std::to_string(i) + "]";
        if (!list[i].is_number_integer()) throw core::ValidationError(f, "expected an integer row index");
        const auto row = list[i].get<long long>();
        const int rows = nx + nu + ng;
        if (row < (k == 0 ? nx : 0) || row >= rows)
          throw core::ValidationError(f, "row " + std::to_string(row) + " out of range [" +
                                             std::to_string(k == 0 ? nx : 0) + ", " + std::to_string(rows) + ")");
        if (i > 0 && row <= qp.idxs[s].back()) throw core::ValidationError(f, "rows must be strictly increasing");
        qp.idxs[s].push_back(static_cast<int>(row));
      }
      for (auto [key, target] : {std::pair{"zl", &qp.zl[s]}, std::pair{"zu", &qp.zu[s]}, std::pair{"Zl", &qp.Zl[s]},
                                 std::pair{"Zu", &qp.Zu[s]}}) {
        *target = vector(key, ns, false);
        if ((target->array() < 0.0).any()) throw core::ValidationError(stage_field(k, key), "weights must be >= 0");
      }
    } else {
      qp.zl[s] = qp.zu[s] = qp.Zl[s] = qp.Zu[s] = Eigen::VectorXd();
    }
  }
  if (const std::string error = qp.soft_rows_error(); !error.empty()) throw core::ValidationError("stages", error);
  return qp;
}

void write_qp_json(const OcpQp& qp, std::ostream& out) {
  // One line per stage, keys in the documented order: valid JSON, and a diff
  // of two dumps shows which stage changed.
  const json j = qp_to_json(qp);
  out << "{\"format\":" << j["format"].dump() << ",\"version\":" << j["version"].dump()
      << ",\"horizon\":" << j["horizon"].dump() << ",\"x0\":" << j["x0"].dump() << ",\"stages\":[";
  const json& stages = j["stages"];
  for (std::size_t k = 0; k < stages.size(); ++k) {
    const json& st = stages[k];
    out << (k == 0 ? "\n{" : ",\n{");
    bool first = true;
    for (const char* key : kStageKeys) {
      if (!st.contains(key)) continue;
      out << (first ? "" : ",") << json(key).dump() << ":" << st[key].dump();
      first = false;
    }
    out << "}";
  }
  out << "\n]}\n";
}

void write_qp_json_file(const OcpQp& qp, const std::string& path) {
  const std::string tmp = path + ".tmp";
  {
    std::ofstream file(tmp, std::ios::binary | std::ios::trunc);
    if (!file) throw std::runtime_error("cannot write '" + path + "': cannot open '" + tmp + "'");
    write_qp_json(qp, file);
    file.close();
    if (!file) {
      std::remove(tmp.c_str());
      throw std::runtime_error("cannot write '" + path + "': write failed");
    }
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    std::remove(tmp.c_str());
    throw std::runtime_error("cannot write '" + path + "': " + ec.message());
  }
}

OcpQp read_qp_json(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw core::ValidationError(path, "cannot open the file");
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) throw core::ValidationError(path, "cannot read the file");
  return read_qp_json_string(text.str(), path);
}

OcpQp read_qp_json_string(const std::string& text, const std::string& name) {
  json j;
  try {
    j = json::parse(text);
  } catch (const json::parse_error& e) {
    throw core::ValidationError(name, std::string("JSON syntax error: ") + e.what());
  } catch (const json::out_of_range& e) {
    // A number literal beyond a double's range (1e999) fails the parse as
    // out_of_range (406), not parse_error.
    throw core::ValidationError(name, std::string("JSON number out of range: ") + e.what());
  } catch (const json::exception& e) {
    throw core::ValidationError(name, std::string("JSON error: ") + e.what());
  }
  return qp_from_json(j);
}

}  // namespace ocplab::qp
