#pragma once
// The stage-wise QP as a JSON document, to dump the QP of a failing iteration
// and replay it offline:
//
//   {"format": "ocplab-ocp-qp", "version": 1, "horizon": N, "x0": [...],
//    "stages": [{"k": 0, "nx": .., "nu": .., "ng": ..,
//                "A": [[row], ...], "B": .., "b": [..],     (absent at k = N)
//                "Q": .., "S": .., "R": .., "q": .., "r": ..,
//                "lbx": .., "ubx": .., "lbu": .., "ubu": ..,
//                "C": .., "D": .., "lg": .., "ug": ..}, ...]}
//
// Matrices are row-major nested arrays (a matrix with zero rows is [], with
// zero columns [[], ...]).  JSON has no infinity: +-inf are the strings "inf"
// and "-inf" (allowed in the bounds only).  Doubles are written with
// round-trip precision, so write + read reproduces the QP bit for bit.  A NaN
// is written as the string "nan" (so the QP of a nan_detected failure can still
// be dumped and inspected) but rejected when read.
//
// Reading validates everything and throws core::ValidationError naming the
// offending field: "stages[3].B: expected 13 x 6, got 13 x 5",
// "stages[0].q[2]: expected a number, got string", "format", "version", ...
#include <iosfwd>
#include <nlohmann/json.hpp>
#include <string>

#include "backends/qp/ocp_qp.hpp"

namespace ocplab::qp {

nlohmann::json qp_to_json(const OcpQp& qp);
/// One number as the dump writes it: NaN and infinities as "nan", "inf", "-inf"
/// (JSON has neither); and a vector of them.
nlohmann::json number_json(double v);
nlohmann::json vector_json(const Eigen::VectorXd& v);
/// Throws core::ValidationError naming the offending field.
OcpQp qp_from_json(const nlohmann::json& j);

void write_qp_json(const OcpQp& qp, std::ostream& out);
/// Written whole: to path + ".tmp", then renamed.  Throws std::runtime_error
/// when the file cannot be written.
void write_qp_json_file(const OcpQp& qp, const std::string& path);
/// Throws core::ValidationError (field = path for an unreadable file or a JSON
/// syntax error; else the offending field).
OcpQp read_qp_json(const std::string& path);
/// The same from the document's text; `name` is the field of a JSON syntax error.
/// Every bad document -- malformed, a number out of a double's range, a
/// dimension the document's blocks do not have -- is a core::ValidationError;
/// nothing is allocated beyond what the document holds.
OcpQp read_qp_json_string(const std::string& text, const std::string& name);

}  // namespace ocplab::qp
