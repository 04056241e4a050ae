// liftmpc._core: Python bindings of liftmpc::client (pybind11). The Python-facing
// API (dicts, JSON files, numpy arrays, exceptions with the field) is completed
// in liftmpc/__init__.py; docs/python.md.
//
// GIL: every blocking call (define, solve, remove, wait_for_service, cancel, the
// Client's destruction) releases the GIL, so subscription callbacks, which run on
// a Fast DDS listener thread and take the GIL, cannot deadlock against them.
#include <pybind11/functional.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <chrono>
#include <memory>
#include <string>
#include <type_traits>
#include <vector>

#include "liftmpc/client.hpp"
#include "liftmpc/json.hpp"
#include "liftmpc/version.hpp"

namespace py = pybind11;
namespace lc = liftmpc::client;

namespace {

lc::Milliseconds to_ms(double seconds) {
  if (!(seconds >= 0) || seconds > 1e7) throw py::value_error("timeout: must be in 0..1e7 s, got " + std::to_string(seconds));
  return lc::Milliseconds(static_cast<long long>(seconds * 1000.0 + 0.5));
}

std::vector<double> to_vector(const py::handle& obj, const char* field) {
  py::array_t<double, py::array::c_style | py::array::forcecast> a;
  try {
    a = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(obj);
  } catch (const py::error_already_set&) {
  }
  if (!a) throw py::value_error(std::string(field) + ": expected a sequence of numbers");
  if (a.ndim() > 1) throw py::value_error(std::string(field) + ": expected a 1-D array, got " + std::to_string(a.ndim()) + "-D");
  return std::vector<double>(a.data(), a.data() + a.size());
}

py::array_t<double> to_array(const std::vector<double>& v, py::ssize_t rows, py::ssize_t cols) {
  if (rows <= 0 || cols <= 0 || static_cast<std::size_t>(rows * cols) != v.size()) {
    py::array_t<double> flat(static_cast<py::ssize_t>(v.size()));
    std::copy(v.begin(), v.end(), flat.mutable_data());
    return flat;
  }
  py::array_t<double> a({rows, cols});
  std::copy(v.begin(), v.end(), a.mutable_data());
  return a;
}

/// {field name: value} of a described struct whose fields are all numbers
/// (SolveStatistics, OcpDimensions): its fields() list (types.hpp), so a new field
/// appears here without an edit.
template <class T>
py::dict fields_dict(const T& s) {
  py::dict d;
  liftmpc::visit_fields(s, [&](const char* name, const auto& member, auto) {
    static_assert(std::is_arithmetic_v<std::remove_cvref_t<decltype(member)>>, "numbers only");
    d[name] = member;
  });
  return d;
}

py::dict solution_dict(const liftmpc::RtiSolution& s) {
  py::dict d;
  d["ocp_id"] = s.ocp_id;
  d["sequence"] = s.sequence;
  d["stamp_ns"] = s.stamp_ns;
  d["status"] = std::string(liftmpc::to_string(s.status));
  d["message"] = s.message;
  const auto nu = static_cast<py::ssize_t>(s.u0.size());
  d["u0"] = to_array(s.u0, 1, nu).attr("reshape")(nu);
  const py::ssize_t N = nu > 0 ? static_cast<py::ssize_t>(s.U.size()) / nu : 0;
  d["U"] = to_array(s.U, N, nu);
  const py::ssize_t nx = N > 0 ? static_cast<py::ssize_t>(s.X.size()) / (N + 1) : 0;
  d["X"] = to_array(s.X, N + 1, nx);
  d["stats"] = fields_dict(s.stats);
  return d;
}

py::dict status_dict(const liftmpc::OcpStatus& s) {
  py::dict d;
  d["ocp_id"] = s.ocp_id;
  d["code"] = std::string(liftmpc::to_string(s.code));
  d["message"] = s.message;
  d["dims"] = fields_dict(s.dims);
  return d;
}

/// Holds the Python callable; drops it with the GIL held (the client may destroy
/// the callback on a Fast DDS thread).
struct PyCallable {
  py::object fn;
  explicit PyCallable(py::object f) : fn(std::move(f)) {}
  ~PyCallable() {
    if (!Py_IsInitialized()) {
      fn.release();  // the interpreter is gone: leak rather than touch it
      return;
    }
    py::gil_scoped_acquire gil;
    fn = py::object();
  }
};

class PySubscription {
 public:
  PySubscription(lc::Subscription s, py::object client) : sub_(std::move(s)), client_(std::move(client)) {}
  void cancel() {
    py::gil_scoped_release nogil;  // waits for a running callback, which needs the GIL
    sub_.cancel();
  }
  bool active() const { return sub_.active(); }
  ~PySubscription() {
    if (sub_.active()) {
      py::gil_scoped_release nogil;
      sub_.cancel();
    }
  }

 private:
  lc::Subscription sub_;
  py::object client_;  // keeps the Client alive while the subscription is
};

class PyClient {
 public:
  PyClient(int domain, const std::string& transport, const std::string& profile, const std::string& name,
           bool ros2_names) {
    lc::ClientOptions o;
    o.ros2_names = ros2_names;
    try {
      o.transport = lc::parse_transport(transport);
    } catch (const std::invalid_argument& e) {
      throw py::value_error(std::string("transport: ") + e.what());
    }
    o.profile_file = profile;
    if (!name.empty()) o.participant_name = name;
    py::gil_scoped_release nogil;
    client_ = std::make_unique<lc::Client>(domain, o);
  }
  ~PyClient() {
    py::gil_scoped_release nogil;
    client_.reset();
  }
  int domain() const { return client_->domain_id(); }

  bool wait_for_service(double timeout) {
    const auto t = to_ms(timeout);
    py::gil_scoped_release nogil;
    return client_->wait_for_service(t);
  }

  /// define from the JSON text of an OcpDefinition. A JSON error raises
  /// ValueError("path: reason"); the status (ACCEPTED / REJECTED / FAILED) is returned.
  py::dict define_json(const std::string& text, double timeout) {
    liftmpc::OcpDefinition def;
    std::string err;
    if (!liftmpc::from_json(text, def, &err)) throw py::value_error(err);
    const auto t = to_ms(timeout);
    liftmpc::OcpStatus st;
    {
      py::gil_scoped_release nogil;
      st = client_->define(def, t);
    }
    return status_dict(st);
  }

  py::dict remove(const std::string& id, double timeout) {
    const auto t = to_ms(timeout);
    liftmpc::OcpStatus st;
    {
      py::gil_scoped_release nogil;
      st = client_->remove(id, t);
    }
    return status_dict(st);
  }

  py::dict solve(const std::string& id, const py::object& x0, const py::object& yref, const py::object& yref_N,
                 const py::object& parameters, py::object sequence, double timeout) {
    liftmpc::StateEstimate est;
    est.ocp_id = id;
    est.x0 = to_vector(x0, "x0");
    if (!yref.is_none()) est.yref = to_vector(yref, "yref");
    if (!yref_N.is_none()) est.yref_N = to_vector(yref_N, "yref_N");
    if (!parameters.is_none()) est.parameters = to_vector(parameters, "parameters");
    est.sequence = sequence.is_none() ? client_->next_sequence(id) : sequence.cast<uint64_t>();
    est.stamp_ns = std::chrono::duration_cast<std::chrono::nanoseconds>(
                       std::chrono::system_clock::now().time_since_epoch()).count();
    const auto t = to_ms(timeout);
    liftmpc::RtiSolution sol;
    {
      py::gil_scoped_release nogil;
      sol = client_->solve(est, t);
    }
    return solution_dict(sol);
  }

  lc::Subscription subscribe(const std::string& id, py::object callback) {
    auto holder = std::make_shared<PyCallable>(std::move(callback));
    return client_->subscribe(id, [holder](const liftmpc::RtiSolution& s) {
      py::gil_scoped_acquire gil;
      try {
        holder->fn(solution_dict(s));
      } catch (py::error_already_set& e) {
        e.discard_as_unraisable("liftmpc subscription callback");
      }
    });
  }

 private:
  std::unique_ptr<lc::Client> client_;
};

}  // namespace

PYBIND11_MODULE(_core, m) {
  m.doc() = "liftmpc client bindings (low level; use the liftmpc package)";
  m.attr("__version__") = liftmpc::kVersion;
  static py::exception<lc::Error> error(m, "Error", PyExc_RuntimeError);
  static py::exception<lc::TimeoutError> timeout_error(m, "TimeoutError", error.ptr());
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const lc::TimeoutError& e) {
      timeout_error(e.what());
    } catch (const lc::Error& e) {
      error(e.what());
    }
  });
  py::class_<PySubscription>(m, "Subscription")
      .def("cancel", &PySubscription::cancel, "stop the callback (waits for a running one)")
      .def_property_readonly("active", &PySubscription::active);
  py::class_<PyClient>(m, "Client")
      .def(py::init<int, const std::string&, const std::string&, const std::string&, bool>(), py::arg("domain"),
           py::arg("transport") = "both", py::arg("profile") = "", py::arg("name") = "",
           py::arg("ros2_names") = false)
      .def_property_readonly("domain", &PyClient::domain)
      .def("wait_for_service", &PyClient::wait_for_service, py::arg("timeout"))
      .def("define_json", &PyClient::define_json, py::arg("text"), py::arg("timeout"))
      .def("remove", &PyClient::remove, py::arg("ocp_id"), py::arg("timeout"))
      .def("solve", &PyClient::solve, py::arg("ocp_id"), py::arg("x0"), py::arg("yref") = py::none(),
           py::arg("yref_N") = py::none(), py::arg("parameters") = py::none(), py::arg("sequence") = py::none(),
           py::arg("timeout") = 5.0)
      .def(
          "subscribe",
          [](py::object self, const std::string& id, py::object cb) {
            if (!PyCallable_Check(cb.ptr())) throw py::type_error("callback: expected a callable");
            auto sub = self.cast<PyClient&>().subscribe(id, std::move(cb));
            return std::make_unique<PySubscription>(std::move(sub), self);
          },
          py::arg("ocp_id"), py::arg("callback"));
}
