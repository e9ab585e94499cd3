// pybind11 module snowdem._core: System, Sample, Loader and the ice laws. Grain state is
// exposed as numpy views on the C++ arrays (no copies); bond arrays are returned as copies
// because the bond list grows when bonds form.
#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <chrono>
#include <limits>
#include <stdexcept>
#include <string>

#include "snowdem/bond.hpp"
#include "snowdem/contact.hpp"
#include "snowdem/ice.hpp"
#include "snowdem/loader.hpp"
#include "snowdem/parallel.hpp"
#include "snowdem/sample.hpp"
#include "snowdem/system.hpp"

namespace py = pybind11;
using namespace snowdem;

#ifndef SNOWDEM_VERSION
#define SNOWDEM_VERSION "0.0.0"
#endif
#ifndef SNOWDEM_BUILD_INFO
#define SNOWDEM_BUILD_INFO "unknown"
#endif
#ifndef SNOWDEM_COMPILER_FLAGS
#define SNOWDEM_COMPILER_FLAGS "unknown"
#endif
#ifndef SNOWDEM_GIT_REVISION
#define SNOWDEM_GIT_REVISION "unknown"
#endif

namespace {

py::array_t<double> vec3_view(std::vector<Vec3>& v, py::handle owner) {
  static double dummy[3] = {0, 0, 0};
  double* data = v.empty() ? dummy : v.front().data();
  return py::array_t<double>({static_cast<py::ssize_t>(v.size()), static_cast<py::ssize_t>(3)},
                             {static_cast<py::ssize_t>(sizeof(Vec3)), static_cast<py::ssize_t>(sizeof(double))},
                             data, owner);
}
py::array_t<double> scalar_view(std::vector<double>& v, py::handle owner) {
  return py::array_t<double>({static_cast<py::ssize_t>(v.size())}, {static_cast<py::ssize_t>(sizeof(double))},
                             v.data(), owner);
}

// Field setters with the field's name in the error: pybind's own conversion errors name only
// the C++ type ("incompatible function arguments ... arg0: float"), and accept any object with
// __bool__ (a float, a list) for a bool field.
std::string short_repr(py::handle v) {
  std::string r = py::repr(v).cast<std::string>();
  return r.size() > 80 ? r.substr(0, 77) + "..." : r;
}
std::string type_name(py::handle v) { return py::str(py::type::of(v).attr("__name__")).cast<std::string>(); }
bool is_bool(py::handle v) {
  return PyBool_Check(v.ptr()) || type_name(v) == "bool_" || type_name(v) == "bool";
}

template <class T> T field_value(py::handle v, const std::string& name);
template <> double field_value<double>(py::handle v, const std::string& name) {
  static py::object real = py::module_::import("numbers").attr("Real");
  if (is_bool(v) || !py::isinstance(v, real))
    throw py::type_error(name + " must be a number, got " + short_repr(v) + " (" + type_name(v) + ")");
  const double d = PyFloat_AsDouble(v.ptr());
  if (d == -1.0 && PyErr_Occurred()) {
    PyErr_Clear();
    throw py::value_error(name + " = " + short_repr(v) + " is not allowed: it is beyond the range of a float");
  }
  return d;
}
template <> long field_value<long>(py::handle v, const std::string& name) {
  static py::object integral = py::module_::import("numbers").attr("Integral");
  if (is_bool(v) || !py::isinstance(v, integral))
    throw py::type_error(name + " must be an integer, got " + short_repr(v) + " (" + type_name(v) + ")");
  py::object as_int = py::reinterpret_steal<py::object>(PyNumber_Index(v.ptr()));
  if (!as_int) throw py::error_already_set();
  int overflow = 0;
  const long x = PyLong_AsLongAndOverflow(as_int.ptr(), &overflow);
  if (overflow != 0)
    throw py::value_error(name + " = " + short_repr(v) + " is not allowed: it is beyond the range of a C long");
  return x;
}
template <> int field_value<int>(py::handle v, const std::string& name) {
  const long x = field_value<long>(v, name);
  if (x < std::numeric_limits<int>::min() || x > std::numeric_limits<int>::max())
    throw py::value_error(name + " = " + std::to_string(x) + " is not allowed: it is beyond the range of a C int");
  return static_cast<int>(x);
}
template <> bool field_value<bool>(py::handle v, const std::string& name) {
  if (!is_bool(v))
    throw py::type_error(name + " must be True or False, got " + short_repr(v) + " (" + type_name(v) + ")");
  return PyObject_IsTrue(v.ptr()) == 1;
}
template <> std::string field_value<std::string>(py::handle v, const std::string& name) {
  if (!PyUnicode_Check(v.ptr()))
    throw py::type_error(name + " must be a string, got " + short_repr(v) + " (" + type_name(v) + ")");
  return v.cast<std::string>();
}

// A read-write attribute whose setter checks the type and names the field in its errors
// (prefix: "IceParams." etc., empty for the System options).
template <class C, class T, class... Extra>
void field(py::class_<C, Extra...>& cls, const char* name, T C::*member, const std::string& prefix) {
  const std::string full = prefix + name;
  cls.def_property(
      name, [member](const C& c) { return c.*member; },
      [member, full](C& c, py::object v) { c.*member = field_value<T>(v, full); });
}

std::vector<Vec3> to_vec3(py::array_t<double, py::array::c_style | py::array::forcecast> a, const char* name) {
  if (a.ndim() != 2 || a.shape(1) != 3)
    throw std::invalid_argument(std::string(name) + " must be an (n, 3) array of coordinates (m), got shape with " +
                                std::to_string(a.ndim()) + " dimensions");
  std::vector<Vec3> out(static_cast<std::size_t>(a.shape(0)));
  auto r = a.unchecked<2>();
  for (py::ssize_t i = 0; i < a.shape(0); ++i) out[i] = Vec3(r(i, 0), r(i, 1), r(i, 2));
  return out;
}

Sample make_sample(py::array_t<double, py::array::c_style | py::array::forcecast> positions,
                   py::array_t<double, py::array::c_style | py::array::forcecast> radii, py::object bonds,
                   py::object bond_radii) {
  Sample s;
  s.positions = to_vec3(positions, "positions");
  if (radii.ndim() != 1) throw std::invalid_argument("radii must be a 1-d array of grain radii (m)");
  s.radii.assign(radii.data(), radii.data() + radii.size());
  if (!bonds.is_none()) {
    auto b = py::array_t<long long, py::array::c_style | py::array::forcecast>::ensure(bonds);
    if (!b || (b.size() > 0 && (b.ndim() != 2 || b.shape(1) != 2)))
      throw std::invalid_argument("bonds must be an (m, 2) integer array of grain index pairs");
    const py::ssize_t m = b.size() > 0 ? b.shape(0) : 0;
    auto r = b.unchecked();
    const long long n = static_cast<long long>(s.positions.size());
    for (py::ssize_t k = 0; k < m; ++k) {
      const long long i = b.data()[2 * k], j = b.data()[2 * k + 1];
      if (i < 0 || j < 0 || i >= n || j >= n)  // checked before the narrowing to 32 bits
        throw std::invalid_argument("bonds[" + std::to_string(k) + "] = (" + std::to_string(i) + ", " +
                                    std::to_string(j) + ") is not allowed: bonds join grains with indices in [0, " +
                                    std::to_string(n - 1) + "]");
      s.bonds.push_back({static_cast<std::uint32_t>(i), static_cast<std::uint32_t>(j)});
    }
    (void)r;
    if (bond_radii.is_none())
      throw std::invalid_argument("bond_radii is required when bonds are given (one neck radius per bond, m)");
    auto br = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(bond_radii);
    if (!br || br.ndim() != 1)
      throw std::invalid_argument("bond_radii must be a 1-d array of neck radii (m)");
    s.bond_radii.assign(br.data(), br.data() + br.size());
  } else if (!bond_radii.is_none()) {
    throw std::invalid_argument("bond_radii was given without bonds");
  }
  s.validate();
  return s;
}

// Run in chunks with the GIL released, checking for Ctrl-C between chunks.
void run_interruptible(System& sys, long steps) {
  if (steps < 0) throw std::invalid_argument("steps = " + std::to_string(steps) + " is not allowed: it must be >= 0");
  const long chunk = 200;
  long done = 0;
  while (done < steps) {
    const long k = std::min(chunk, steps - done);
    {
      py::gil_scoped_release release;
      sys.run(k);
    }
    done += k;
    if (PyErr_CheckSignals() != 0) throw py::error_already_set();
  }
}

void bind_loader(py::module_& m) {
  py::class_<Loader>(m, "Loader", "Plate-driven compression of a System (unconfined or confined)")
      .def(py::init<System&, const std::string&, double, const Vec3&, double, const WallMaterial&, const WallMaterial&,
                    double, double>(),
           py::arg("system"), py::arg("mode"), py::arg("strain_rate"), py::arg("centre"), py::arg("radius"),
           py::arg("plate"), py::arg("cylinder"), py::arg("z_bottom") = std::numeric_limits<double>::quiet_NaN(),
           py::arg("z_top") = std::numeric_limits<double>::quiet_NaN(), py::keep_alive<1, 2>())
      .def("advance_to_strain", [](Loader& l, double target) {
        // chunked with the GIL released, so that Ctrl-C is honoured between chunks
        bool done = false;
        while (!done) {
          {
            py::gil_scoped_release release;
            done = l.advance_towards(target, 200);
          }
          if (PyErr_CheckSignals() != 0) throw py::error_already_set();
        }
      }, py::arg("strain"), "Advance the system until the axial strain reaches the target")
      .def("advance_towards", [](Loader& l, double target, long max_steps) {
        py::gil_scoped_release release;
        return l.advance_towards(target, max_steps);
      }, py::arg("strain"), py::arg("max_steps"),
         "Advance at most max_steps steps towards the target strain; True once it is reached")
      .def("take_peak", [](Loader& l) {
        double e = 0.0;
        const double f = l.take_peak(e);
        return py::make_tuple(f, e);
      }, "Largest top-plate force (N) since the last call, and the strain where it occurred")
      .def("take_mean_forces", [](Loader& l) {
        double t = 0.0, b = 0.0;
        l.take_mean_forces(t, b);
        return py::make_tuple(t, b);
      }, "Time-averaged top and bottom plate forces (N) since the last call")
      .def_property_readonly("strain", &Loader::strain)
      .def_property("strain_rate", &Loader::strain_rate, &Loader::set_strain_rate)
      .def_property("ramp_strain", &Loader::ramp_strain, &Loader::set_ramp_strain)
      .def("save_state", &Loader::save_state)
      .def("load_state", &Loader::load_state, py::arg("state"))
      .def_property_readonly("initial_height", &Loader::initial_height)
      .def_property_readonly("initial_area", &Loader::initial_area)
      .def_property_readonly("initial_density", &Loader::initial_density)
      .def_property_readonly("sample_radius", &Loader::sample_radius)
      .def_property_readonly("mode", &Loader::mode)
      .def_property_readonly("top_plate", &Loader::top_plate)
      .def_property_readonly("bottom_plate", &Loader::bottom_plate)
      .def_property_readonly("cylinder", &Loader::cylinder)
      .def("state", [](const Loader& l) {
        LoaderState s = l.state();
        py::dict d;
        d["strain"] = s.strain; d["time"] = s.time; d["physical_time"] = s.physical_time;
        d["top_force"] = s.top_force; d["bottom_force"] = s.bottom_force;
        d["top_stress"] = s.top_stress; d["bottom_stress"] = s.bottom_stress;
        d["top_stress_current"] = s.top_stress_current; d["density"] = s.density;
        return d;
      });
}

}  // namespace

PYBIND11_MODULE(_core, m) {
  m.doc() = "snowdem C++ core: DEM engine, ice contact and bond laws";
  m.attr("__version__") = SNOWDEM_VERSION;
  m.attr("build_info") = SNOWDEM_BUILD_INFO;
  m.attr("compiler_flags") = SNOWDEM_COMPILER_FLAGS;
  m.attr("build_git_revision") = SNOWDEM_GIT_REVISION;
  m.attr("creep_split_limit") = kCreepSplitLimit;            // multi-rate creep's accuracy limit on (N - 1) x
  m.attr("auto_creep_split_target") = kAutoCreepSplitTarget;  // what creep_interval='auto' aims at
  m.def("max_threads", &max_threads, "OpenMP threads at most (OMP_NUM_THREADS, else the cores; 1 without OpenMP)");
  m.def("auto_threads", [](std::size_t n_grains) { return auto_threads(n_grains); }, py::arg("n_grains"),
        "OpenMP threads a System of n_grains grains built with threads=0 uses: one per kGrainsPerThread grains, "
        "at least 1, at most max_threads()");
  m.attr("grains_per_thread") = kGrainsPerThread;
#ifdef _OPENMP
  m.attr("openmp") = true;
#else
  m.attr("openmp") = false;
#endif
  static py::exception<NumericalInstability> exc(m, "NumericalInstabilityError", PyExc_RuntimeError);
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const NumericalInstability& e) {
      py::set_error(exc, e.what());
    }
  });

  // ---------------- ice laws ----------------
  py::class_<IceParams> ice_params(m, "IceParams", "Constants of the ice laws (SI units); see docs/physics.md for sources");
  ice_params.def(py::init<>())
      .def_property("creep_law",
                    [](const IceParams& p) { return p.creep_law == CreepLaw::Power ? "power" : "sinh"; },
                    [](IceParams& p, py::object v) {
                      const std::string s = field_value<std::string>(v, "IceParams.creep_law");
                      if (s == "power") p.creep_law = CreepLaw::Power;
                      else if (s == "sinh") p.creep_law = CreepLaw::Sinh;
                      else throw std::invalid_argument("creep_law = '" + s + "' is not known: choose 'power' (eq. 2) or 'sinh' (eq. 3)");
                    });
  field(ice_params, "youngs_modulus_ref", &IceParams::youngs_modulus_ref, "IceParams.");
  field(ice_params, "shear_modulus_ref", &IceParams::shear_modulus_ref, "IceParams.");
  field(ice_params, "reference_temperature", &IceParams::reference_temperature, "IceParams.");
  field(ice_params, "modulus_temperature_coefficient", &IceParams::modulus_temperature_coefficient, "IceParams.");
  field(ice_params, "creep_exponent", &IceParams::creep_exponent, "IceParams.");
  field(ice_params, "creep_prefactor_cold", &IceParams::creep_prefactor_cold, "IceParams.");
  field(ice_params, "creep_activation_cold", &IceParams::creep_activation_cold, "IceParams.");
  field(ice_params, "creep_prefactor_warm", &IceParams::creep_prefactor_warm, "IceParams.");
  field(ice_params, "creep_activation_warm", &IceParams::creep_activation_warm, "IceParams.");
  field(ice_params, "creep_switch_temperature", &IceParams::creep_switch_temperature, "IceParams.");
  field(ice_params, "sinh_alpha", &IceParams::sinh_alpha, "IceParams.");
  field(ice_params, "neck_creep_enhancement", &IceParams::neck_creep_enhancement, "IceParams.");
  field(ice_params, "hardness_m", &IceParams::hardness_m, "IceParams.");
  field(ice_params, "hardness_activation", &IceParams::hardness_activation, "IceParams.");
  field(ice_params, "hardness_reference", &IceParams::hardness_reference, "IceParams.");
  field(ice_params, "hardness_reference_time", &IceParams::hardness_reference_time, "IceParams.");
  field(ice_params, "hardness_reference_temperature", &IceParams::hardness_reference_temperature, "IceParams.");
  field(ice_params, "friction_C", &IceParams::friction_C, "IceParams.");
  field(ice_params, "friction_a", &IceParams::friction_a, "IceParams.");
  field(ice_params, "friction_b", &IceParams::friction_b, "IceParams.");
  field(ice_params, "friction_c", &IceParams::friction_c, "IceParams.");
  field(ice_params, "friction_d", &IceParams::friction_d, "IceParams.");
  field(ice_params, "friction_max", &IceParams::friction_max, "IceParams.");
  field(ice_params, "thermal_conductivity", &IceParams::thermal_conductivity, "IceParams.");
  field(ice_params, "heat_capacity", &IceParams::heat_capacity, "IceParams.");
  field(ice_params, "density", &IceParams::density, "IceParams.");
  field(ice_params, "restitution_critical_velocity", &IceParams::restitution_critical_velocity, "IceParams.");
  field(ice_params, "restitution_quasi_elastic", &IceParams::restitution_quasi_elastic, "IceParams.");
  field(ice_params, "sintering_exponent", &IceParams::sintering_exponent, "IceParams.");
  field(ice_params, "sintering_activation", &IceParams::sintering_activation, "IceParams.");
  field(ice_params, "sintering_reference_time", &IceParams::sintering_reference_time, "IceParams.");
  field(ice_params, "sintering_reference_temperature", &IceParams::sintering_reference_temperature, "IceParams.");
  field(ice_params, "melting_slope", &IceParams::melting_slope, "IceParams.");

  m.def("youngs_modulus", &youngs_modulus, py::arg("params"), py::arg("T"));
  m.def("shear_modulus", &shear_modulus, py::arg("params"), py::arg("T"));
  m.def("poisson_ratio", &poisson_ratio, py::arg("params"), py::arg("T"));
  m.def("glen_rate_factor", &glen_rate_factor, py::arg("params"), py::arg("T"));
  m.def("creep_rate", &creep_rate, py::arg("params"), py::arg("sigma"), py::arg("T"));
  m.def("shear_creep_rate", &shear_creep_rate, py::arg("params"), py::arg("tau"), py::arg("T"));
  m.def("hardness", &hardness, py::arg("params"), py::arg("t"), py::arg("T"));
  m.def("hardness_B", &hardness_B, py::arg("params"));
  m.def("friction_coefficient", &friction_coefficient, py::arg("params"), py::arg("v"), py::arg("T"),
        py::arg("pressure"), py::arg("hardness"), py::arg("length"));
  m.def("restitution", &restitution, py::arg("params"), py::arg("v"));
  m.def("melting_point", &melting_point, py::arg("params"), py::arg("pressure"));
  m.def("neck_ratio", &neck_ratio, py::arg("params"), py::arg("t"), py::arg("T"));
  m.def("sintering_age", &sintering_age, py::arg("params"), py::arg("ratio"), py::arg("T"));
  m.def("require_below_melting", &require_below_melting, py::arg("params"), py::arg("T"), py::arg("pressure"),
        py::arg("name"));
  m.def("hertz_beta_for_restitution", &hertz_beta_for_restitution, py::arg("e"));
  m.def("hertz_restitution_for_beta", &hertz_restitution_for_beta, py::arg("beta"));
  m.def("relax_stress",
        [](const IceParams& p, const std::string& integ, double M, double coef, double dt, double s_tr, double s_old) {
          CreepIntegrator ci = integ == "exact" ? CreepIntegrator::Exact
                             : integ == "implicit" ? CreepIntegrator::Implicit
                             : integ == "explicit" ? CreepIntegrator::Explicit
                                                   : throw std::invalid_argument("integrator = '" + integ + "' is not known");
          return relax_stress(p, ci, M, coef, dt, s_tr, s_old);
        },
        py::arg("params"), py::arg("integrator"), py::arg("modulus"), py::arg("coefficient"), py::arg("dt"),
        py::arg("stress_trial"), py::arg("stress_old"));

  m.def("relax_cubic",
        [](double k, double s2) {
          double q = 0.0, released = 0.0, x_max = 0.0;
          const double r = relax_cubic(k, s2, q, released, x_max);
          return py::make_tuple(r, q, released);
        },
        py::arg("coefficient"), py::arg("strain_squared"),
        "The kernels' exact cubic creep update of one strain component (bond.hpp): (ratio e / e_tr, "
        "crept fraction 1 - e / e_tr, released = e_tr^2 - e^2) for x = coefficient * strain_squared.");
  m.def("grown_neck_radius",
        [](double rb, double R, double rcap, double d) {
          double f = 0.0;
          const double r = grown_neck_radius(rb, R, rcap, d, f);
          return py::make_tuple(r, f);
        },
        py::arg("radius"), py::arg("cap_radius"), py::arg("max_radius"), py::arg("height_change"),
        "The kernels' neck growth of one creep update (eq. 16, bond.hpp): (new radius, new / old radius) "
        "for a cap height changed by height_change < 0.");

  // ---------------- configuration ----------------
  py::class_<Physics> physics_cls(m, "Physics", "Physics switches of a run (model no more than the scene needs)");
  physics_cls.def(py::init<>());
  field(physics_cls, "creep", &Physics::creep, "Physics.");
  field(physics_cls, "sintering_growth", &Physics::sintering_growth, "Physics.");
  field(physics_cls, "bond_formation", &Physics::bond_formation, "Physics.");
  field(physics_cls, "bond_aging", &Physics::bond_aging, "Physics.");
  field(physics_cls, "pressure_melting", &Physics::pressure_melting, "Physics.");
  field(physics_cls, "rotation", &Physics::rotation, "Physics.");
  field(physics_cls, "fracture", &Physics::fracture, "Physics.");

  py::class_<WallMaterial> wall_material(m, "WallMaterial");
  wall_material.def(py::init<>());
  field(wall_material, "youngs_modulus", &WallMaterial::youngs_modulus, "WallMaterial.");
  field(wall_material, "poisson_ratio", &WallMaterial::poisson_ratio, "WallMaterial.");
  field(wall_material, "friction", &WallMaterial::friction, "WallMaterial.");
  field(wall_material, "restitution", &WallMaterial::restitution, "WallMaterial.");

  py::class_<SystemConfig> system_config(m, "SystemConfig");
  system_config.def(py::init<>())
      .def_readwrite("gravity", &SystemConfig::gravity)
      .def_readwrite("ice", &SystemConfig::ice)
      .def_readwrite("physics", &SystemConfig::physics);
  field(system_config, "contact_law", &SystemConfig::contact_law, "");
  field(system_config, "temperature", &SystemConfig::temperature, "");
  field(system_config, "dt", &SystemConfig::dt, "");
  field(system_config, "timestep_fraction", &SystemConfig::timestep_fraction, "");
  field(system_config, "allow_unstable_timestep", &SystemConfig::allow_unstable_timestep, "");
  field(system_config, "skin", &SystemConfig::skin, "");
  field(system_config, "time_scale", &SystemConfig::time_scale, "");
  field(system_config, "local_damping", &SystemConfig::local_damping, "");
  field(system_config, "youngs_modulus", &SystemConfig::youngs_modulus, "");
  field(system_config, "poisson_ratio", &SystemConfig::poisson_ratio, "");
  field(system_config, "density", &SystemConfig::density, "");
  field(system_config, "friction", &SystemConfig::friction, "");
  field(system_config, "restitution", &SystemConfig::restitution, "");
  field(system_config, "indentation_time", &SystemConfig::indentation_time, "");
  field(system_config, "tangential_spring_ratio", &SystemConfig::tangential_spring_ratio, "");
  field(system_config, "tangential_damping_ratio", &SystemConfig::tangential_damping_ratio, "");
  field(system_config, "ice_friction_law", &SystemConfig::ice_friction_law, "");
  field(system_config, "restitution_reference_velocity", &SystemConfig::restitution_reference_velocity, "");
  field(system_config, "creep_integrator", &SystemConfig::creep_integrator, "");
  field(system_config, "creep_interval", &SystemConfig::creep_interval, "");
  field(system_config, "creep_interval_auto", &SystemConfig::creep_interval_auto, "");
  field(system_config, "tensile_strength", &SystemConfig::tensile_strength, "");
  field(system_config, "compressive_strength", &SystemConfig::compressive_strength, "");
  field(system_config, "max_bond_radius_ratio", &SystemConfig::max_bond_radius_ratio, "");
  field(system_config, "bond_damping_ratio", &SystemConfig::bond_damping_ratio, "");
  field(system_config, "fracture_criterion", &SystemConfig::fracture_criterion, "");
  field(system_config, "bond_formation_time", &SystemConfig::bond_formation_time, "");
  field(system_config, "bond_formation_radius_ratio", &SystemConfig::bond_formation_radius_ratio, "");
  field(system_config, "bond_formation_strength_factor", &SystemConfig::bond_formation_strength_factor, "");
  field(system_config, "sintering_growth_factor", &SystemConfig::sintering_growth_factor, "");
  field(system_config, "max_initial_overlap", &SystemConfig::max_initial_overlap, "");
  field(system_config, "initial_overlap_plastic", &SystemConfig::initial_overlap_plastic, "");
  field(system_config, "max_speed", &SystemConfig::max_speed, "");
  field(system_config, "track_orientations", &SystemConfig::track_orientations, "");
  field(system_config, "energy_check_interval", &SystemConfig::energy_check_interval, "");
  field(system_config, "threads", &SystemConfig::threads, "");

  // ---------------- Sample ----------------
  py::class_<Sample>(m, "Sample", py::dynamic_attr(),
                     "A packing of ice grains: positions (n, 3) m, radii (n,) m, optional bonds (m, 2) with neck radii (m,) m")
      .def(py::init(&make_sample), py::arg("positions"), py::arg("radii"), py::arg("bonds") = py::none(),
           py::arg("bond_radii") = py::none())
      .def_property_readonly("n_grains", [](const Sample& s) { return s.radii.size(); })
      .def_property_readonly("n_bonds", [](const Sample& s) { return s.bonds.size(); })
      .def_property_readonly("positions", [](const Sample& s) {
        py::array_t<double> a({static_cast<py::ssize_t>(s.positions.size()), static_cast<py::ssize_t>(3)});
        auto r = a.mutable_unchecked<2>();
        for (std::size_t i = 0; i < s.positions.size(); ++i)
          for (int c = 0; c < 3; ++c) r(i, c) = s.positions[i][c];
        return a;
      })
      .def_property_readonly("radii", [](const Sample& s) { return py::array_t<double>(s.radii.size(), s.radii.data()); })
      .def_property_readonly("bonds", [](const Sample& s) {
        py::array_t<long long> a({static_cast<py::ssize_t>(s.bonds.size()), static_cast<py::ssize_t>(2)});
        auto r = a.mutable_unchecked<2>();
        for (std::size_t k = 0; k < s.bonds.size(); ++k) { r(k, 0) = s.bonds[k][0]; r(k, 1) = s.bonds[k][1]; }
        return a;
      })
      .def_property_readonly("bond_radii", [](const Sample& s) {
        return py::array_t<double>(s.bond_radii.size(), s.bond_radii.data());
      });

  // ---------------- System ----------------
  py::class_<System>(m, "System", py::dynamic_attr())
      .def(py::init<const Sample&, const SystemConfig&>(), py::arg("sample"), py::arg("config"))
      .def("run", &run_interruptible, py::arg("steps"), "Advance the given number of time steps (Ctrl-C safe)")
      .def("critical_timestep", &System::critical_timestep,
           "Stability limit of the time step (s) from the stiffest contact or bond mode present")
      .def_property_readonly("critical_mode", &System::critical_mode)
      .def_property_readonly("dt", &System::dt)
      .def("set_dt", &System::set_user_dt, py::arg("dt"), py::arg("allow_unstable") = false,
           "Fix the time step (s); refused above critical_timestep() unless allow_unstable")
      .def_property_readonly("timestep_reductions", &System::timestep_reductions)
      .def_property_readonly("bond_kernel", &System::bond_kernel,
                             "Kernel of the intact bonds: avx512, avx2, sse2 (vectorised, bit-identical) or scalar")
      .def_property_readonly("bond_gather", &System::bond_gather,
                             "How each grain's bond forces are summed: slots (a fixed number per grain, where "
                             "there are at least 0.5 bonds per grain) or lists; bit-identical")
      .def_property_readonly("threads", &System::threads, "OpenMP threads this System runs on")
      .def_property_readonly("max_creep_step", &System::max_creep_step,
                             "Largest creep step x = 2 M C t s^2 of any intact bond component in any creep update "
                             "(t: the physical time the update spans, creep_interval steps) since construction or "
                             "reset_max_creep_step() (NaN unless the creep law is the exact n = 3 power law); "
                             "multi-rate creep is accurate while (creep_interval - 1) x / creep_interval stays below "
                             "1e-3 (docs/numerics.md)")
      .def_property_readonly("max_creep_split", &System::max_creep_split,
                             "Largest (n - 1) x / n of any creep update, n the steps it spanned, since construction or "
                             "reset_max_creep_step(): (N - 1) x per step, which multi-rate creep keeps below "
                             "creep_split_limit (stresses within 0.2 times it of the per-step update's; 0 with creep "
                             "every step; NaN unless the creep law is the exact n = 3 power law)")
      .def_property_readonly("creep_interval", &System::current_creep_interval,
                             "Steps the next creep update spans: the configured creep_interval, or the one the run "
                             "chose with creep_interval='auto'")
      .def("reset_max_creep_step", &System::reset_max_creep_step)
      .def("memory_bytes", &System::memory_bytes, "Bytes held by the state and interaction lists")
      .def_property_readonly("time", &System::time)
      .def_property_readonly("physical_time", &System::physical_time)
      .def_property_readonly("step_count", &System::step_count)
      .def_property("time_scale", &System::time_scale, &System::set_time_scale)
      .def_property("local_damping", &System::local_damping, &System::set_local_damping)
      .def_property("gravity", [](const System& s) { return Vec3(s.gravity()); }, &System::set_gravity)
      .def_property_readonly("n_grains", [](const System& s) { return s.state().n; })
      .def_property_readonly("positions", [](py::object self) { return vec3_view(self.cast<System&>().state().pos, self); })
      .def_property_readonly("velocities", [](py::object self) { return vec3_view(self.cast<System&>().state().vel, self); })
      .def_property_readonly("angular_velocities", [](py::object self) { return vec3_view(self.cast<System&>().state().angvel, self); })
      .def_property_readonly("forces", [](py::object self) { return vec3_view(self.cast<System&>().state().force, self); })
      .def_property_readonly("torques", [](py::object self) { return vec3_view(self.cast<System&>().state().torque, self); })
      .def_property_readonly("external_forces", [](py::object self) { return vec3_view(self.cast<System&>().state().ext_force, self); },
                             "Applied forces (N), added to every grain every step; editable in place")
      .def_property_readonly("external_torques", [](py::object self) { return vec3_view(self.cast<System&>().state().ext_torque, self); })
      .def("set_fixed", &System::set_fixed, py::arg("index"), py::arg("fixed") = true,
           "A fixed grain keeps its current (editable) velocities: a kinematic boundary grain")
      .def_property_readonly("fixed", [](const System& s) {
        const auto& f = s.state().fixed;
        py::array_t<bool> a(f.size());
        for (std::size_t i = 0; i < f.size(); ++i) a.mutable_data()[i] = f[i] != 0;
        return a;
      })
      .def_property_readonly("radii", [](py::object self) { return scalar_view(self.cast<System&>().state().radius, self); })
      .def_property_readonly("masses", [](py::object self) { return scalar_view(self.cast<System&>().state().mass, self); })
      .def_property_readonly("inertias", [](py::object self) { return scalar_view(self.cast<System&>().state().inertia, self); })
      .def_property_readonly("orientations", [](py::object self) {
        if (!self.cast<System&>().config().track_orientations)
          throw std::runtime_error("orientations are not tracked in this System (track_orientations=False): "
                                   "build it with track_orientations=True to read them");
        auto& q = self.cast<System&>().state().quat;
        return py::array_t<double>({static_cast<py::ssize_t>(q.size() / 4), static_cast<py::ssize_t>(4)},
                                   {static_cast<py::ssize_t>(4 * sizeof(double)), static_cast<py::ssize_t>(sizeof(double))},
                                   q.data(), self);
      })
      .def("invalidate_forces", &System::invalidate_forces,
           "Call after editing positions or velocities by hand: forces are recomputed before the next step")
      .def("rebuild_neighbors", &System::rebuild_neighbors)
      .def("save_state", [](const System& s) { return py::bytes(s.save_state()); },
           "The full dynamic state as bytes (for checkpoints)")
      .def("load_state", [](System& s, py::bytes b) { s.load_state(std::string(b)); }, py::arg("state"),
           "Restore a state saved by save_state into a System built the same way")
      .def_property_readonly("neighbor_builds", &System::neighbor_builds)
      .def_property_readonly("config", &System::config)
      .def_property("physics", &System::physics, &System::set_physics)
      // walls
      .def("add_plane", &System::add_plane, py::arg("point"), py::arg("normal"), py::arg("velocity"),
           py::arg("material"), py::arg("name") = "")
      .def("add_cylinder", &System::add_cylinder, py::arg("point"), py::arg("axis"), py::arg("radius"),
           py::arg("material"), py::arg("name") = "")
      .def_property_readonly("n_walls", &System::wall_count)
      .def("set_wall_velocity", &System::set_wall_velocity, py::arg("index"), py::arg("velocity"))
      .def("wall_force", [](const System& s, int k) { return Vec3(s.wall(k).force); }, py::arg("index"),
           "Force the grains exert on the wall in the last step (N)")
      .def("wall_point", [](const System& s, int k) { return Vec3(s.wall(k).point); }, py::arg("index"))
      .def("wall_velocity", [](const System& s, int k) { return Vec3(s.wall(k).velocity); }, py::arg("index"))
      .def("wall_work", [](const System& s, int k) { return s.wall(k).work; }, py::arg("index"))
      .def("wall_name", [](const System& s, int k) { return s.wall(k).name; }, py::arg("index"))
      .def("wall_contacts", [](const System& s, int k) {
        long c = 0;
        for (std::uint32_t i : s.wall(k).candidates)
          if (s.wall(k).hist[i].flags & ContactHistory::kTouching) ++c;
        return c;
      }, py::arg("index"))
      // contacts and bonds
      .def_property_readonly("n_contacts", &System::contact_count)
      .def_property_readonly("n_bonds", [](const System& s) { return s.bonds().size(); })
      .def_property_readonly("bond_compactions", &System::bond_compactions,
                             "How often the bonds were reordered, broken ones behind the intact ones (a diagnostic; "
                             "bond_arrays keeps the bonds' lasting order)")
      .def_property_readonly("broken_tail", [](const System& s) {
        return py::make_tuple(s.broken_tail_begin(), s.broken_tail_end());
      }, "Slots [begin, end) of the bonds the last compaction put last, which the vectorised kernel skips")
      .def("bond_counts", [](const System& s) {
        BondCounts c = s.bond_counts();
        py::dict d;
        d["intact"] = c.intact;
        d["broken"] = c.broken;
        d["formed"] = c.formed;
        d["healed"] = c.healed;
        return d;
      })
      .def("bond_arrays", [](const System& s) {
        const auto& B = s.bonds();
        const auto& H = s.bond_history();
        const py::ssize_t nb = static_cast<py::ssize_t>(B.size());
        py::array_t<long long> pairs({nb, static_cast<py::ssize_t>(2)});
        py::array_t<double> radius(nb), length(nb), sn(nb), ts(nb), tt(nb), sb(nb), age(nb), broken_at(nb);
        py::array_t<double> vpn(nb), en(nb), formed(nb);
        py::array_t<int> intact(nb), failure(nb);
        auto P = pairs.mutable_unchecked<2>();
        // in the order of the bonds' lasting indices (the sample's order, then formation order),
        // whatever order the System keeps them in (bond_order.cpp)
        for (py::ssize_t slot = 0; slot < nb; ++slot) {
          const Bond bk = B.get(static_cast<std::size_t>(slot));
          const py::ssize_t k = s.bond_id(static_cast<std::size_t>(slot));
          P(k, 0) = bk.i;
          P(k, 1) = bk.j;
          radius.mutable_data()[k] = bk.radius;
          length.mutable_data()[k] = bk.length;
          double a, b2, c, d;
          s.bond_stresses(static_cast<std::size_t>(slot), a, b2, c, d);
          sn.mutable_data()[k] = a;
          ts.mutable_data()[k] = b2;
          tt.mutable_data()[k] = c;
          sb.mutable_data()[k] = d;
          // time since formation, to the fracture once broken (the Bond keeps no running age)
          age.mutable_data()[k] = (bk.intact ? s.physical_time() : H[slot].broken_at) - H[slot].formed_at;
          broken_at.mutable_data()[k] = H[slot].broken_at;
          intact.mutable_data()[k] = bk.intact;
          failure.mutable_data()[k] = H[slot].failure;
          vpn.mutable_data()[k] = bk.vp_n;
          en.mutable_data()[k] = bk.eps_n;
          formed.mutable_data()[k] = H[slot].formed_at;
        }
        py::dict d;
        d["pairs"] = pairs; d["radius"] = radius; d["length"] = length;
        d["normal_stress"] = sn; d["shear_stress"] = ts; d["torsion_stress"] = tt; d["bending_stress"] = sb;
        d["age"] = age; d["broken_at"] = broken_at; d["intact"] = intact; d["failure"] = failure;
        d["viscoplastic_normal_strain"] = vpn; d["elastic_normal_strain"] = en; d["formed_at"] = formed;
        return d;
      }, "Copies of the bond arrays: pairs, radius, length, stresses (Pa), age, intact, failure mode")
      // energy
      .def("energy", [](const System& s) {
        py::dict d;
        const EnergyLedger& L = s.ledger();
        d["kinetic_translational"] = s.kinetic_translational();
        d["kinetic_rotational"] = s.kinetic_rotational();
        d["gravitational"] = s.gravitational();
        d["stored_contacts"] = s.stored_contacts();
        d["stored_bonds"] = s.stored_bonds();
        d["dissipated_friction"] = L.friction;
        d["dissipated_plastic"] = L.plastic;
        d["dissipated_contact_damping"] = L.contact_damping;
        d["dissipated_global_damping"] = L.global_damping;
        d["dissipated_creep"] = L.creep;
        d["dissipated_fracture"] = L.fracture;
        d["wall_work"] = L.wall_work;
        d["external_work"] = L.external_work;
        return d;
      }, "Energy terms (J): kinetic, potential, stored elastic, dissipated by mechanism, work of the walls")
      .def_property_readonly("contact_hardness", [](const System& s) { return s.contact_params().hardness; });

  // ---------------- Loader ----------------
  bind_loader(m);
}
