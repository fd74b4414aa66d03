// libFuzzer target: the bytes are a QP dump (backends/qp/qp_json.hpp).  A
// core::ValidationError is the expected answer to bad input; any other
// exception, a crash or undefined behaviour is a bug.  An accepted QP must write
// and read back bit for bit.
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <sstream>
#include <string>
#include <typeinfo>

#include "backends/qp/qp_json.hpp"
#include "core/validation.hpp"

namespace {

[[noreturn]] void bug(const char* stage, const std::exception& e) {
  std::fprintf(stderr, "fuzz_qp_json: %s threw %s: %s\n", stage, typeid(e).name(), e.what());
  std::abort();
}

bool same_bits(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  return a.rows() == b.rows() && a.cols() == b.cols() &&
         (a.size() == 0 || std::memcmp(a.data(), b.data(), sizeof(double) * static_cast<std::size_t>(a.size())) == 0);
}

bool identical(const ocplab::qp::OcpQp& a, const ocplab::qp::OcpQp& b) {
  using ocplab::qp::OcpQp;
  if (!(a.dims == b.dims) || !same_bits(a.x0, b.x0)) return false;
  for (auto m : {&OcpQp::A, &OcpQp::B, &OcpQp::Q, &OcpQp::S, &OcpQp::R, &OcpQp::C, &OcpQp::D}) {
    if ((a.*m).size() != (b.*m).size()) return false;
    for (std::size_t k = 0; k < (a.*m).size(); ++k)
      if (!same_bits((a.*m)[k], (b.*m)[k])) return false;
  }
  for (auto v : {&OcpQp::b, &OcpQp::q, &OcpQp::r, &OcpQp::lbx, &OcpQp::ubx, &OcpQp::lbu, &OcpQp::ubu, &OcpQp::lg,
                 &OcpQp::ug}) {
    if ((a.*v).size() != (b.*v).size()) return false;
    for (std::size_t k = 0; k < (a.*v).size(); ++k)
      if (!same_bits((a.*v)[k], (b.*v)[k])) return false;
  }
  return true;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  ocplab::qp::OcpQp qp;
  try {
    qp = ocplab::qp::read_qp_json_string(text, "fuzz.json");
  } catch (const ocplab::core::ValidationError& e) {
    if (e.field().empty()) bug("read_qp_json_string (a ValidationError without a field)", e);
    return 0;
  } catch (const std::exception& e) {
    bug("read_qp_json_string", e);
  }
  try {
    std::ostringstream out;
    ocplab::qp::write_qp_json(qp, out);
    if (!identical(qp, ocplab::qp::read_qp_json_string(out.str(), "fuzz.json"))) {
      std::fprintf(stderr, "fuzz_qp_json: write + read changed the QP\n");
      std::abort();
    }
  } catch (const std::exception& e) {
    bug("the write + read round trip", e);
  }
  return 0;
}
