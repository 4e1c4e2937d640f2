// Python bindings of the engine: spinodal._engine.
//
// Particle arrays are exposed as zero-copy numpy views into the engine's buffers, in the
// engine's internal (cell) order; `ids` maps each row to the particle's index in the
// initial conditions. Long advances release the GIL and return to Python every fraction
// of a second so that Ctrl-C stops a run cleanly between chunks of steps.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <cmath>
#include <limits>
#include <string>

#include "spinodal/errors.hpp"
#include "spinodal/simulation.hpp"

#ifdef _OPENMP
#include <omp.h>
#endif

namespace py = pybind11;
using spinodal::ConductionIntegrator;
using spinodal::MpiStats;
using spinodal::Params;
using spinodal::select_path_from_name;
using spinodal::select_path_name;
using spinodal::Simulation;
using spinodal::ThermostatKind;
using spinodal::ViscositySoundSpeed;

namespace {

constexpr double kChunkSeconds = 0.25;  // wall time between returns to Python

using CArray = py::array_t<double, py::array::c_style | py::array::forcecast>;

CArray require_shape(const py::handle& obj, std::size_t n, std::size_t cols, const char* name) {
  CArray a = CArray::ensure(obj);
  if (!a) throw py::type_error(std::string(name) + ": expected an array of numbers");
  const bool ok = (cols == 0) ? (a.ndim() == 1 && static_cast<std::size_t>(a.shape(0)) == n)
                              : (a.ndim() == 2 && static_cast<std::size_t>(a.shape(0)) == n &&
                                 static_cast<std::size_t>(a.shape(1)) == cols);
  if (!ok) {
    throw py::value_error(std::string(name) + ": expected shape (" + std::to_string(n) +
                          (cols ? ", " + std::to_string(cols) : std::string(",")) + ")");
  }
  return a;
}

// Zero-copy views of the engine's buffers that keep the Simulation alive.
py::array view(spinodal::Scalars& v, py::handle owner) {
  return py::array(py::dtype::of<double>(), {static_cast<py::ssize_t>(v.size())},
                   {static_cast<py::ssize_t>(sizeof(double))}, v.data(), owner);
}

py::array view(spinodal::Ids& v, py::handle owner) {
  return py::array(py::dtype::of<std::int64_t>(), {static_cast<py::ssize_t>(v.size())},
                   {static_cast<py::ssize_t>(sizeof(std::int64_t))}, v.data(), owner);
}

py::array view(spinodal::Vec3Array& a, py::handle owner) {
  const auto n = static_cast<py::ssize_t>(a.n);
  return py::array(
      py::dtype::of<double>(), {n, static_cast<py::ssize_t>(3)},
      {static_cast<py::ssize_t>(sizeof(double)), n * static_cast<py::ssize_t>(sizeof(double))},
      a.data.data(), owner);
}

// Components of a field of particle_fields.hpp (0: no such field).
int components(const std::string& field) {
  for (const spinodal::FieldInfo& f : spinodal::kParticleFields)
    if (field == f.name) return f.components;
  return 0;
}

const char* kind_name(spinodal::FieldKind kind) {
  switch (kind) {
    case spinodal::FieldKind::state:
      return "state";
    case spinodal::FieldKind::derived:
      return "derived";
    case spinodal::FieldKind::scratch:
      break;
  }
  return "scratch";
}

// Runs `body` in chunks with the GIL released, checking for signals between chunks.
template <typename Body>
long run_chunked(Body body) {
  long total = 0;
  for (;;) {
    bool done = false;
    {
      py::gil_scoped_release release;
      total += body(done);
    }
    if (PyErr_CheckSignals() != 0) throw py::error_already_set();
    if (done) return total;
  }
}

}  // namespace

// The engine's identity, generated at build time by cmake/engine_identity.cmake.
namespace spinodal_identity {
const char* source_hash();
const char* git_commit();
const char* source_dir();
}  // namespace spinodal_identity

namespace {

// NumericalFailure as spinodal._engine.NumericalError, with the particle, quantity, value
// and time as attributes.
void bind_errors(py::module_& m) {
  PYBIND11_CONSTINIT static py::gil_safe_call_once_and_store<py::object> error_type;
  error_type.call_once_and_store_result([&]() {
    return py::object(
        py::exception<spinodal::NumericalFailure>(m, "NumericalError", PyExc_RuntimeError));
  });
  py::register_exception_translator([](std::exception_ptr ptr) {
    try {
      if (ptr) std::rethrow_exception(ptr);
    } catch (const spinodal::NumericalFailure& e) {
      py::object type = error_type.get_stored();
      py::object inst = type(e.what());
      inst.attr("particle") = e.particle_id;
      inst.attr("quantity") = e.quantity;
      inst.attr("value") = e.value;
      inst.attr("time") = e.time;
      PyErr_SetObject(type.ptr(), inst.ptr());
    }
  });
}

void bind_params(py::module_& m) {
  py::enum_<ThermostatKind>(m, "ThermostatKind")
      .value("none", ThermostatKind::none)
      .value("scaling", ThermostatKind::scaling)
      .value("timescale", ThermostatKind::timescale);

  py::enum_<ViscositySoundSpeed>(m, "ViscositySoundSpeed")
      .value("repulsive", ViscositySoundSpeed::repulsive)
      .value("adiabatic", ViscositySoundSpeed::adiabatic)
      .value("gadget2", ViscositySoundSpeed::gadget2);

  py::enum_<ConductionIntegrator>(m, "ConductionIntegrator")
      .value("in_force_pass", ConductionIntegrator::in_force_pass)
      .value("rkl2", ConductionIntegrator::rkl2)
      .value("automatic", ConductionIntegrator::automatic);

  py::class_<Params>(m, "Params", "Physics and numerics parameters (defaults: the paper's)")
      .def(py::init<>())
      .def_property(
          "a", [](const Params& p) { return p.eos.a; }, [](Params& p, double v) { p.eos.a = v; })
      .def_property(
          "b", [](const Params& p) { return p.eos.b; }, [](Params& p, double v) { p.eos.b = v; })
      .def_property(
          "k_b", [](const Params& p) { return p.eos.k_b; },
          [](Params& p, double v) { p.eos.k_b = v; })
      .def_readwrite("n_ngb", &Params::n_ngb)
      .def_readwrite("alpha_visc", &Params::alpha_visc)
      .def_readwrite("viscosity_sound_speed", &Params::viscosity_sound_speed)
      .def_readwrite("gadget_gamma", &Params::gadget_gamma)
      .def_readwrite("balsara", &Params::balsara)
      .def_readwrite("kappa0", &Params::kappa0)
      .def_readwrite("thermostat", &Params::thermostat)
      .def_readwrite("T0", &Params::T0)
      .def_readwrite("tau", &Params::tau)
      .def_readwrite("dt_max", &Params::dt_max)
      .def_readwrite("courant", &Params::courant)
      .def_readwrite("conduction_factor", &Params::conduction_factor)
      .def_readwrite("conduction_integrator", &Params::conduction_integrator)
      .def_readwrite("conduction_max_stages", &Params::conduction_max_stages)
      .def_readwrite("conduction_rkl2_ratio", &Params::conduction_rkl2_ratio)
      .def_readwrite("acceleration_factor", &Params::acceleration_factor)
      .def_readwrite("temperature_factor", &Params::temperature_factor)
      .def_readwrite("h_tolerance", &Params::h_tolerance)
      .def_readwrite("cell_particles", &Params::cell_particles)
      .def_property(
          "select_path",
          [](const Params& p) { return std::string(select_path_name(p.select_path)); },
          [](Params& p, const std::string& name) { p.select_path = select_path_from_name(name); },
          "The form of the pair selection: auto (the fastest measured here), scalar, avx2, "
          "avx512-compress-store or avx512-register (speed only, the same bits)")
      .def_property(
          "momentum", [](const Params& p) { return p.physics.momentum; },
          [](Params& p, bool v) { p.physics.momentum = v; })
      .def_property(
          "viscosity", [](const Params& p) { return p.physics.viscosity; },
          [](Params& p, bool v) { p.physics.viscosity = v; })
      .def_property(
          "conduction", [](const Params& p) { return p.physics.conduction; },
          [](Params& p, bool v) { p.physics.conduction = v; })
      .def_readwrite("threads", &Params::threads)
      .def_readwrite("sum_slots", &Params::sum_slots);
}

// Construction and the advances in chunks (the GIL released).
void bind_advance(py::class_<Simulation>& sim) {
  sim.def(py::init([](const py::handle& pos, const py::handle& vel, const py::handle& mass,
                      const py::handle& u, const py::handle& box, const Params& params,
                      bool distributed) {
            const CArray p = CArray::ensure(pos);
            if (!p || p.ndim() != 2 || p.shape(1) != 3)
              throw py::value_error("pos: expected shape (N, 3)");
            const auto n = static_cast<std::size_t>(p.shape(0));
            const CArray v = require_shape(vel, n, 3, "vel");
            const CArray ms = require_shape(mass, n, 0, "mass");
            const CArray uu = require_shape(u, n, 0, "u");
            const CArray b = require_shape(box, 3, 0, "box");
            const std::array<double, 3> L = {b.at(0), b.at(1), b.at(2)};
            py::gil_scoped_release release;
            return new Simulation(n, p.data(), v.data(), ms.data(), uu.data(), L, params,
                                  distributed);
          }),
          py::arg("pos"), py::arg("vel"), py::arg("mass"), py::arg("u"), py::arg("box"),
          py::arg("params"), py::arg("distributed") = false,
          "distributed: one run across the ranks of MPI_COMM_WORLD (every rank passes all "
          "particles; docs/mpi.md).")
      .def(
          "advance",
          [](Simulation& s, long steps) {
            long done_steps = 0;
            run_chunked([&](bool& done) {
              const auto start = std::chrono::steady_clock::now();
              long k = 0;
              while (done_steps < steps) {
                s.step();
                ++done_steps;
                ++k;
                if (std::chrono::duration<double>(std::chrono::steady_clock::now() - start)
                        .count() > kChunkSeconds)
                  break;
              }
              done = done_steps >= steps;
              return k;
            });
            return done_steps;
          },
          py::arg("steps"), "Advance by a number of steps; returns the steps taken.")
      .def(
          "advance_to",
          [](Simulation& s, double t_end) {
            return run_chunked([&](bool& done) {
              const long k = s.advance_to(t_end, kChunkSeconds);
              done = s.time() >= t_end - 1e-12 * std::max(1.0, std::abs(t_end));
              return k;
            });
          },
          py::arg("t"), "Advance to time t exactly; returns the steps taken.")
      .def(
          "advance_wall",
          [](Simulation& s, double t_end, double max_wall_seconds) {
            py::gil_scoped_release release;
            return s.advance_to(t_end, max_wall_seconds);
          },
          py::arg("t"), py::arg("max_wall_seconds"),
          "Advance towards t for at most about max_wall_seconds (GIL released).");
}

// Setting the state: energies, temperatures, velocities, a saved state.
void bind_setters(py::class_<Simulation>& sim) {
  sim.def(
         "set_u",
         [](Simulation& s, const py::handle& u) {
           const CArray a = require_shape(u, s.particles().n, 0, "u");
           s.set_u_by_id(a.data());
         },
         "Set u of every particle (array in initial-condition order).")
      .def(
          "set_temperature",
          [](Simulation& s, const py::handle& T) {
            if (py::isinstance<py::float_>(T) || py::isinstance<py::int_>(T)) {
              s.set_temperature(T.cast<double>());
              return;
            }
            const CArray a = require_shape(T, s.particles().n, 0, "T");
            s.set_temperature_by_id(a.data());
          },
          "Set T of every particle (a number, or an array in initial-condition order).")
      .def(
          "set_velocity",
          [](Simulation& s, const py::handle& v) {
            const CArray a = require_shape(v, s.particles().n, 3, "vel");
            s.set_velocity_by_id(a.data());
          },
          "Set velocities (array (N, 3) in initial-condition order).")
      .def("restore", &Simulation::restore, py::arg("time"), py::arg("step"), py::arg("dt_next"),
           py::arg("bath_energy"), py::arg("dt_prev"),
           "After writing a saved state into the views, restore time, step, next dt and the "
           "last dt (the h prediction's history).");
}

// One run across MPI ranks: the ranks, the fields by id, the collectives and counters.
void bind_ranks(py::class_<Simulation>& sim) {
  sim.def_property_readonly("distributed", &Simulation::distributed)
      .def_property_readonly("ranks", [](const Simulation& s) { return s.comm().size(); })
      .def_property_readonly("rank", [](const Simulation& s) { return s.comm().rank(); })
      .def_property_readonly("n_global", &Simulation::n_global,
                             "Particles of all ranks (n: this rank's)")
      .def(
          "gather",
          [](const Simulation& s, const std::string& field) -> py::object {
            std::vector<double> all;
            {
              py::gil_scoped_release release;
              all = s.gather(field);
            }
            if (s.comm().rank() != 0) return py::none();
            const bool vec = components(field) == 3;
            const auto n = static_cast<py::ssize_t>(s.n_global());
            py::array_t<double> out =
                vec ? py::array_t<double>({n, py::ssize_t{3}}) : py::array_t<double>({n});
            std::copy(all.begin(), all.end(), out.mutable_data());
            return std::move(out);
          },
          py::arg("field"),
          "A field of every rank's particles in id order, on rank 0 (None elsewhere); "
          "collective.")
      .def(
          "set_by_id",
          [](Simulation& s, const std::string& field, const py::handle& values) {
            const bool vec = components(field) == 3;
            const CArray a = require_shape(values, s.n_global(), vec ? 3 : 0, field.c_str());
            s.set_field_by_id(field, a.data());
          },
          py::arg("field"), py::arg("values"),
          "Set a state array of this rank's particles from one of all particles in id order "
          "(resuming across ranks; then restore()).")
      .def(
          "allreduce",
          [](const Simulation& s, std::vector<double> values, const std::string& op) {
            const int n = static_cast<int>(values.size());
            if (op == "sum")
              s.comm().reduce(values.data(), n, spinodal::Reduction::sum);
            else if (op == "min")
              s.comm().reduce(values.data(), n, spinodal::Reduction::min);
            else if (op == "max")
              s.comm().reduce(values.data(), n, spinodal::Reduction::max);
            else
              throw py::value_error("allreduce: op must be sum, min or max");
            return values;
          },
          py::arg("values"), py::arg("op"),
          "Sum, min or max of a list of numbers over the ranks (collective).")
      .def(
          "any_rank", [](const Simulation& s, bool flag) { return s.comm().any(flag); },
          py::arg("flag"), "True when flag is true on any rank (collective).")
      .def_property_readonly("mpi_stats", [](const Simulation& s) {
        const MpiStats m = s.decomposition().stats();
        py::dict d;
        d["ranks"] = m.ranks;
        d["rank"] = m.rank;
        d["ghosts"] = m.ghosts;
        d["halo_doubles"] = m.halo_doubles;
        d["halo_particles"] = m.halo_particles;
        d["halo_neighbours"] = m.halo_neighbours;
        d["halo_graph_builds"] = m.halo_graph_builds;
        d["migrated"] = m.migrated;
        d["halo_redone"] = m.halo_redone;
        d["halo_selection_seconds"] = m.halo_selection_seconds;
        d["rebalances"] = m.rebalances;
        d["halo_margin"] = m.halo_margin;
        d["imbalance"] = m.imbalance;
        d["work_imbalance"] = m.work_imbalance;
        return d;
      });
}

// The clock, the limits of the step, the timers and the global sums.
void bind_diagnostics(py::class_<Simulation>& sim) {
  sim.def_property_readonly("n", [](const Simulation& s) { return s.particles().n; })
      .def_property_readonly(
          "select_path",
          [](const Simulation& s) { return std::string(select_path_name(s.params().select_path)); },
          "The form of the pair selection this run uses (auto resolved)")
      .def_property_readonly("time", &Simulation::time)
      .def_property_readonly("step", &Simulation::step_count)
      .def_property_readonly("dt", &Simulation::dt_next, "The next time step")
      .def_property_readonly("dt_prev", &Simulation::dt_prev,
                             "The last time step, for the h prediction (0: no history yet)")
      .def_property_readonly("bath_energy", &Simulation::bath_energy,
                             "Energy added by the heat bath since t = 0")
      .def_property_readonly("box", [](const Simulation& s) { return s.box(); })
      .def_property_readonly("params", &Simulation::params)
      .def_property_readonly("limits",
                             [](const Simulation& s) {
                               const auto& l = s.limits();
                               py::dict d;
                               d["dt"] = l.dt;
                               d["courant"] = l.courant;
                               d["acceleration"] = l.acceleration;
                               d["conduction"] = l.conduction;
                               d["conduction_explicit"] = l.conduction_explicit;
                               d["conduction_stages"] = s.conduction_stages();
                               d["conduction_rkl2"] = l.rkl2;
                               d["temperature"] = l.temperature;
                               return d;
                             })
      .def_property_readonly("timers",
                             [](const Simulation& s) {
                               const auto& t = s.timers();
                               py::dict d;
                               d["neighbour_search"] = t.neighbour_search;
                               d["density"] = t.density;
                               d["forces"] = t.forces;
                               d["conduction"] = t.conduction;
                               d["other"] = t.other;
                               d["communication"] = t.communication;
                               d["compute_cpu"] = t.compute_cpu;
                               return d;
                             })
      .def_property_readonly(
          "newton_iterations",
          [](const Simulation& s) { return s.density_stats().newton_iterations; })
      .def_property_readonly(
          "wide_searches", [](const Simulation& s) { return s.density_stats().wide_searches; },
          "particles whose h outgrew the first search radius of the Newton solve (summed)")
      .def("memory_bytes", &Simulation::memory_bytes,
           "Bytes held by particle arrays, cell grid and scratch buffers")
      .def("kinetic_energy", &Simulation::kinetic_energy)
      .def("internal_energy", &Simulation::internal_energy)
      .def("momentum", &Simulation::momentum)
      .def("mean_temperature", &Simulation::mean_temperature);
}

void bind_fields(py::module_& m, py::class_<Simulation>& sim_class) {
  // Every per-particle field of particle_fields.hpp but scratch, as a view of this rank's
  // particles in the engine's internal (cell) order.
#define SPINODAL_BIND_VIEW(type, member, kind, flags, initial, description)                      \
  if (spinodal::FieldKind::kind != spinodal::FieldKind::scratch)                                 \
    sim_class.def_property_readonly(                                                             \
        #member,                                                                                 \
        [](py::object self) { return view(self.cast<Simulation&>().particles().member, self); }, \
        description);
  SPINODAL_PARTICLE_FIELDS(SPINODAL_BIND_VIEW)
#undef SPINODAL_BIND_VIEW

  m.def(
      "particle_fields",
      []() {
        py::list out;
        for (const spinodal::FieldInfo& f : spinodal::kParticleFields) {
          py::dict d;
          d["name"] = f.name;
          d["kind"] = kind_name(f.kind);
          d["components"] = f.components;
          d["saved"] = f.has(spinodal::kSaved);
          d["fixed"] = f.has(spinodal::kFixed);
          d["sorted"] = f.has(spinodal::kSorted);
          d["migrates"] = f.has(spinodal::kMigrates);
          d["on_demand"] = f.has(spinodal::kOnDemand);
          d["description"] = f.description;
          out.append(d);
        }
        return out;
      },
      "The engine's per-particle fields, declared once in particle_fields.hpp: name, kind "
      "(state, derived, scratch), components, and whether each belongs to a saved state "
      "(saved), never changes (fixed), follows the cell sort (sorted), travels between "
      "ranks (migrates) or exists only while in use (on_demand).");
}

void bind_build(py::module_& m) {
  m.def("finalize_mpi", &spinodal::finalize_mpi,
        "Finalize MPI if a distributed Simulation started it (registered with atexit).");
  m.def("abort_mpi", &spinodal::abort_mpi, py::arg("code"),
        "Abort every rank of the job (after a failure on this one).");
  py::module_::import("atexit").attr("register")(m.attr("finalize_mpi"));
  m.def("build_info", []() {
    py::dict d;
    d["compiler"] = spinodal::build_compiler();
    d["flags"] = spinodal::build_flags();
    d["source_hash"] = spinodal_identity::source_hash();
    d["git_commit"] = spinodal_identity::git_commit();
    d["source_dir"] = spinodal_identity::source_dir();
#ifdef _OPENMP
    d["openmp"] = std::to_string(_OPENMP);
    d["max_threads"] = omp_get_max_threads();
#else
    d["openmp"] = "off";
    d["max_threads"] = 1;
#endif
#ifdef SPINODAL_MPI
    d["mpi"] = true;  // one run across MPI ranks (docs/mpi.md)
#else
    d["mpi"] = false;
#endif
    return d;
  });
  m.def(
      "select_calibration",
      []() {
        const spinodal::SelectCalibration& cal = spinodal::select_calibration();
        py::dict ns;
        for (int k = 0; k < spinodal::kSelectPaths; ++k) {
          const double t = cal.ns_per_candidate[static_cast<std::size_t>(k)];
          ns[select_path_name(static_cast<spinodal::SelectPath>(k))] =
              std::isnan(t) ? py::object(py::none()) : py::object(py::float_(t));
        }
        py::dict d;
        d["fastest"] = select_path_name(cal.fastest);
        d["ns_per_candidate"] = ns;
        return d;
      },
      "The pair selection's forms timed on this CPU (ns per candidate; None: does not run "
      "here) and the fastest, which select_path 'auto' takes.");
  m.def("set_threads", [](int n) {
#ifdef _OPENMP
    if (n > 0) omp_set_num_threads(n);
#endif
  });
}

}  // namespace

PYBIND11_MODULE(_engine, m) {
  m.doc() = "The Spinodal SPH engine (C++), see engine/include/spinodal/*.hpp";
  bind_errors(m);
  bind_params(m);
  py::class_<Simulation> sim(m, "Simulation");
  bind_advance(sim);
  bind_setters(sim);
  bind_ranks(sim);
  bind_diagnostics(sim);
  bind_fields(m, sim);
  bind_build(m);
}
