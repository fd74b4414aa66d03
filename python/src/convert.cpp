#include <Python.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <exception>

#include "bindings.hpp"
#include "core/validation.hpp"

namespace ocplab::python {

py::object to_python(const nlohmann::json& j) {
  switch (j.type()) {
    case nlohmann::json::value_t::null:
    case nlohmann::json::value_t::discarded: return py::none();
    case nlohmann::json::value_t::boolean: return py::bool_(j.get<bool>());
    case nlohmann::json::value_t::number_integer: return py::int_(j.get<long long>());
    case nlohmann::json::value_t::number_unsigned: return py::int_(j.get<unsigned long long>());
    case nlohmann::json::value_t::number_float: return py::float_(j.get<double>());
    case nlohmann::json::value_t::string: return py::str(j.get_ref<const std::string&>());
    case nlohmann::json::value_t::array: {
      py::list out;
      for (const nlohmann::json& e : j) out.append(to_python(e));
      return out;
    }
    case nlohmann::json::value_t::object: {
      py::dict out;
      for (const auto& [k, v] : j.items()) out[py::str(k)] = to_python(v);
      return out;
    }
    case nlohmann::json::value_t::binary: break;
  }
  throw std::runtime_error("to_python: binary JSON is not supported");
}

nlohmann::json to_json(const py::handle& value, const std::string& field) {
  if (value.is_none()) return nullptr;
  if (py::isinstance<py::bool_>(value)) return value.cast<bool>();
  if (py::isinstance<py::int_>(value)) return value.cast<long long>();
  if (py::isinstance<py::float_>(value)) return value.cast<double>();
  if (py::isinstance<py::str>(value)) return value.cast<std::string>();
  if (py::isinstance<py::array>(value)) return to_json(value.attr("tolist")(), field);
  // numpy scalars (float64, int64, bool_) have item()
  if (py::hasattr(value, "dtype") && py::hasattr(value, "item")) return to_json(value.attr("item")(), field);
  if (py::isinstance<py::dict>(value)) {
    nlohmann::json out = nlohmann::json::object();
    for (const auto& [k, v] : value.cast<py::dict>()) {
      const std::string key = py::str(k).cast<std::string>();
      out[key] = to_json(v, field + "." + key);
    }
    return out;
  }
  if (py::isinstance<py::list>(value) || py::isinstance<py::tuple>(value)) {
    nlohmann::json out = nlohmann::json::array();
    std::size_t i = 0;
    for (const py::handle& v : value) out.push_back(to_json(v, field + "[" + std::to_string(i++) + "]"));
    return out;
  }
  throw py::type_error(field + ": cannot be written as YAML (a " +
                       py::str(value.get_type().attr("__name__")).cast<std::string>() +
                       "; expected a number, string, bool, None, list, dict or numpy array)");
}

py::array take_vector(std::vector<double>&& values) {
  auto* owner = new std::vector<double>(std::move(values));
  py::capsule free_when_done(owner, [](void* p) { delete static_cast<std::vector<double>*>(p); });
  return py::array(py::dtype::of<double>(), {static_cast<py::ssize_t>(owner->size())}, owner->data(), free_when_done);
}

py::array take_transposed(Eigen::MatrixXd&& m) {
  auto* owner = new Eigen::MatrixXd(std::move(m));
  py::capsule free_when_done(owner, [](void* p) { delete static_cast<Eigen::MatrixXd*>(p); });
  const py::ssize_t rows = owner->rows(), cols = owner->cols();
  return py::array(py::dtype::of<double>(), {cols, rows},
                   {static_cast<py::ssize_t>(rows * sizeof(double)), static_cast<py::ssize_t>(sizeof(double))},
                   owner->data(), free_when_done);
}

namespace {

// Called by core::interruption_point() on the thread doing the work (the GIL released):
// takes the GIL at most every 20 ms and lets Python run its signal handlers; a Ctrl-C
// leaves KeyboardInterrupt set and stops the work.
void check_signals() {
  using Clock = std::chrono::steady_clock;
  static std::atomic<Clock::rep> last{0};
  const Clock::rep now = Clock::now().time_since_epoch().count();
  if (now - last.load(std::memory_order_relaxed) <
      std::chrono::duration_cast<Clock::duration>(std::chrono::milliseconds(20)).count()) {
    return;
  }
  last.store(now, std::memory_order_relaxed);
  py::gil_scoped_acquire gil;
  if (PyErr_CheckSignals() != 0) throw core::Interrupted{};
}

}  // namespace

Progress::Progress(const py::object& arg) : callback(py::none()) {
  if (arg.is_none()) return;
  if (py::isinstance<py::bool_>(arg)) {
    print = arg.cast<bool>();
  } else if (PyCallable_Check(arg.ptr())) {
    callback = arg;
  } else {
    throw py::type_error("progress: expected True, False, None or a callable taking a dict");
  }
}

void Progress::operator()(const nlohmann::json& record, const std::string& line) const {
  if (print) {
    std::printf("%s\n", line.c_str());
    std::fflush(stdout);
  }
  if (!callback.is_none()) {
    py::gil_scoped_acquire gil;
    try {
      callback(to_python(record));
    } catch (py::error_already_set& e) {
      // An exception in the callback stops the work and reaches the caller.
      e.restore();
      throw core::Interrupted{};
    }
  }
}

InterruptScope::InterruptScope() : previous_(core::set_interrupt_check(&check_signals)) {}
InterruptScope::~InterruptScope() { core::set_interrupt_check(previous_); }

void bind_errors(py::module_& m) {
  // ocplab.ValidationError(ValueError): bad input; .field names the offending field.
  static PyObject* type = PyErr_NewExceptionWithDoc(
      "ocplab.ValidationError",
      "Bad input: a scenario key, option or value was rejected; `field` names it (e.g. 'controller.N').",
      PyExc_ValueError, nullptr);
  m.attr("ValidationError") = py::handle(type);
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const core::ValidationError& e) {
      py::object error = py::reinterpret_borrow<py::object>(type)(e.what());
      error.attr("field") = e.field();
      PyErr_SetObject(type, error.ptr());
    }
  });
}

}  // namespace ocplab::python
