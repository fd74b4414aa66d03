#pragma once
// The CSV text of the result tables (sweep.csv, compare.csv): RFC 4180 quoting.
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace ocplab::control {

/// `s` as one CSV field: quoted (with doubled quotes) when it holds a comma, a quote or a newline.
std::string csv_field(const std::string& s);
/// A JSON value as the text of a CSV cell: "" for null, a string as is, anything else as JSON.
std::string csv_cell(const nlohmann::json& v);
/// The fields of one CSV line (quotes undone).
std::vector<std::string> parse_csv_line(const std::string& line);

}  // namespace ocplab::control
