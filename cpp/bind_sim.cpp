// pybind11 binding of the simulator: input checks, no copies, GIL released.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <string>
#include <vector>

#include "snakebot_sim.hpp"

namespace py = pybind11;
using snakebot::SimParams;
using snakebot::TrialResult;

namespace {

// A float64 C-contiguous array of the expected shape, or ValueError.
const double* checked_table(const py::array& table, const char* name,
                            const std::vector<py::ssize_t>& shape) {
    std::string expected = "(";
    for (std::size_t i = 0; i < shape.size(); ++i) {
        expected += (i ? ", " : "") + std::to_string(shape[i]);
    }
    expected += ")";
    // Equivalence, not identity: an unpickled array carries its own dtype object.
    if (!py::isinstance<py::array_t<double>>(table)) {
        throw py::value_error(std::string(name) + ": expected a float64 array of shape " +
                              expected + ", got dtype " +
                              py::str(table.dtype()).cast<std::string>());
    }
    bool same = table.ndim() == static_cast<py::ssize_t>(shape.size());
    for (std::size_t i = 0; same && i < shape.size(); ++i) same = table.shape(i) == shape[i];
    if (!same) {
        std::string got = "(";
        for (py::ssize_t i = 0; i < table.ndim(); ++i) {
            got += (i ? ", " : "") + std::to_string(table.shape(i));
        }
        throw py::value_error(std::string(name) + ": expected shape " + expected + ", got " +
                              got + ")");
    }
    if (!(table.flags() & py::array::c_style)) {
        throw py::value_error(std::string(name) +
                              ": expected a C-contiguous array (use numpy.ascontiguousarray)");
    }
    return static_cast<const double*>(table.data());
}

TrialResult run_checked(const double* pitch, const double* yaw, const std::vector<int>& damaged,
                        const SimParams& params, bool record) {
    try {
        return snakebot::simulate_trial(pitch, yaw, damaged, params, record);
    } catch (const snakebot::InvalidArgument& error) {
        throw py::value_error(error.what());
    }
}

py::array_t<double> trajectory_array(const TrialResult& r, int segments) {
    if (r.trajectory.empty()) return py::array_t<double>(std::vector<py::ssize_t>{0, segments, 3});
    const auto samples = static_cast<py::ssize_t>(r.trajectory.size() / (3 * segments));
    py::array_t<double> out({samples, static_cast<py::ssize_t>(segments), py::ssize_t{3}});
    std::copy(r.trajectory.begin(), r.trajectory.end(), out.mutable_data());
    return out;
}

py::array_t<double> angles_array(const TrialResult& r, int segments) {
    const py::ssize_t joints = segments - 1;
    const auto samples = static_cast<py::ssize_t>(r.joint_angles.size() / (2 * joints));
    py::array_t<double> out({samples, joints, py::ssize_t{2}});
    std::copy(r.joint_angles.begin(), r.joint_angles.end(), out.mutable_data());
    return out;
}

py::array_t<bool> contacts_array(const TrialResult& r, int segments) {
    const auto samples = static_cast<py::ssize_t>(r.ground_contacts.size() / segments);
    py::array_t<bool> out({samples, static_cast<py::ssize_t>(segments)});
    std::copy(r.ground_contacts.begin(), r.ground_contacts.end(), out.mutable_data());
    return out;
}

}  // namespace

void bind_sim(py::module_& m) {
    py::enum_<snakebot::Solver>(m, "Solver", "ODE stepper: dWorldStep or dWorldQuickStep.")
        .value("STEP", snakebot::Solver::Step)
        .value("QUICKSTEP", snakebot::Solver::QuickStep);

    py::enum_<snakebot::RollingModel>(m, "RollingModel",
                                      "Rolling resistance: LCP rows, explicit torque, or none.")
        .value("ROWS", snakebot::RollingModel::Rows)
        .value("TORQUE", snakebot::RollingModel::Torque)
        .value("NONE", snakebot::RollingModel::None);

    py::enum_<snakebot::FrictionDirections>(
        m, "FrictionDirections",
        "First friction direction of a contact: fixed axes, or along the slip.")
        .value("AXES", snakebot::FrictionDirections::Axes)
        .value("SLIP", snakebot::FrictionDirections::Slip);

    py::enum_<snakebot::DamageMode>(m, "DamageMode",
                                    "What a damaged joint does: limp, held at 0 by its servo, "
                                    "or locked rigid at 0.")
        .value("LIMP", snakebot::DamageMode::Limp)
        .value("HELD", snakebot::DamageMode::Held)
        .value("LOCKED", snakebot::DamageMode::Locked);

    py::class_<SimParams>(m, "SimParams",
                          "Every physical and numerical setting of a trial (see docs/physics.md).")
        .def(py::init<>())
        .def_readwrite("segments", &SimParams::segments)
        .def_readwrite("radius", &SimParams::radius)
        .def_readwrite("mass", &SimParams::mass)
        .def_readwrite("angle_limit", &SimParams::angle_limit)
        .def_readwrite("servo_gain", &SimParams::servo_gain)
        .def_readwrite("max_torque", &SimParams::max_torque)
        .def_readwrite("friction_mu", &SimParams::friction_mu)
        .def_readwrite("rolling_friction", &SimParams::rolling_friction)
        .def_readwrite("rolling_model", &SimParams::rolling_model)
        .def_readwrite("friction_directions", &SimParams::friction_directions)
        .def_readwrite("contact_erp", &SimParams::contact_erp)
        .def_readwrite("contact_cfm", &SimParams::contact_cfm)
        .def_readwrite("self_collision", &SimParams::self_collision)
        .def_readwrite("damage_mode", &SimParams::damage_mode)
        .def_readwrite("gravity", &SimParams::gravity)
        .def_readwrite("erp", &SimParams::erp)
        .def_readwrite("cfm", &SimParams::cfm)
        .def_readwrite("solver", &SimParams::solver)
        .def_readwrite("substeps", &SimParams::substeps)
        .def_readwrite("iterations", &SimParams::iterations)
        .def_readwrite("seed", &SimParams::seed)
        .def_readwrite("step_memory_reserve", &SimParams::step_memory_reserve)
        .def_readwrite("initial_heading", &SimParams::initial_heading)
        .def_readwrite("control_steps", &SimParams::control_steps)
        .def_readwrite("control_dt", &SimParams::control_dt)
        .def_readwrite("max_speed", &SimParams::max_speed)
        .def_readwrite("max_joint_gap", &SimParams::max_joint_gap)
        .def("check", &snakebot::check_params,
             "Raise ValueError naming the first setting that makes no physical sense.");
    // check_params throws InvalidArgument (a std::invalid_argument): pybind11
    // already maps that to ValueError.

    py::class_<TrialResult>(m, "TrialResult", "Outcome of one simulated trial.")
        .def_readonly("fitness", &TrialResult::fitness,
                      "100 x horizontal displacement of the centre of mass / (2 x body length).")
        .def_readonly("displacement", &TrialResult::displacement, "Metres, horizontal.")
        .def_readonly("dx", &TrialResult::dx)
        .def_readonly("dy", &TrialResult::dy)
        .def_readonly("direction_deg", &TrialResult::direction_deg,
                      "Angle between the displacement and the mean body axis, 0..90 degrees.")
        .def_readonly("valid", &TrialResult::valid)
        .def_readonly("reason", &TrialResult::reason, "Why the trial is invalid; empty if valid.")
        .def_readonly("physics_steps", &TrialResult::physics_steps)
        .def_readonly("ode_messages", &TrialResult::ode_messages)
        .def_readonly("cpu_seconds", &TrialResult::cpu_seconds,
                      "CPU time the simulating thread spent in this trial.")
        .def_property_readonly("recorded",
                               [](const TrialResult& r) { return !r.trajectory.empty(); })
        .def("trajectory", &trajectory_array, py::arg("segments"),
             "Positions (control_steps + 1, segments, 3); empty unless recorded.")
        .def("ground_contacts", &contacts_array, py::arg("segments"),
             "Ground-contact flags (control_steps + 1, segments); empty unless recorded.")
        .def("joint_angles", &angles_array, py::arg("segments"),
             "Actual joint angles (control_steps + 1, segments - 1, 2) as (pitch, yaw);\n"
             "empty unless recorded.");

    m.def(
        "simulate",
        [](const py::array& pitch, const py::array& yaw, const SimParams& params,
           const std::vector<int>& damaged, bool record) {
            const std::vector<py::ssize_t> shape{params.control_steps, params.segments - 1};
            const double* p = checked_table(pitch, "pitch", shape);
            const double* y = checked_table(yaw, "yaw", shape);
            py::gil_scoped_release release;
            return run_checked(p, y, damaged, params, record);
        },
        py::arg("pitch"), py::arg("yaw"), py::arg("params"), py::arg("damaged") = std::vector<int>{},
        py::arg("record") = false,
        "Simulate one trial. pitch (horizontal actuators) and yaw (vertical actuators) are\n"
        "float64 C-contiguous arrays of shape (control_steps, segments - 1), read without\n"
        "copying; damaged lists the damaged joints (params.damage_mode says what they do).\n"
        "Releases the GIL while simulating.");

    m.def(
        "simulate_batch",
        [](const py::array& pitches, const py::array& yaws, const SimParams& params,
           const std::vector<int>& damaged) {
            if (pitches.ndim() != 3) {
                throw py::value_error("pitches: expected a 3-d array (trials, control_steps, "
                                      "joints)");
            }
            const py::ssize_t trials = pitches.shape(0);
            const py::ssize_t cells = static_cast<py::ssize_t>(params.control_steps) *
                                      (params.segments - 1);
            const std::vector<py::ssize_t> shape{trials, params.control_steps,
                                                 params.segments - 1};
            const double* p = checked_table(pitches, "pitches", shape);
            const double* y = checked_table(yaws, "yaws", shape);
            std::vector<TrialResult> results;
            results.reserve(static_cast<std::size_t>(trials));
            py::gil_scoped_release release;
            for (py::ssize_t i = 0; i < trials; ++i) {
                results.push_back(run_checked(p + i * cells, y + i * cells, damaged, params, false));
            }
            return results;
        },
        py::arg("pitches"), py::arg("yaws"), py::arg("params"),
        py::arg("damaged") = std::vector<int>{},
        "Simulate many trials in one call (the unit of work of a worker process): arrays of\n"
        "shape (trials, control_steps, segments - 1). Returns a list of TrialResult.");

    m.def("ode_version", &snakebot::ode_version, "Version of the linked ODE library.");
    m.def("ode_double_precision", &snakebot::ode_double_precision,
          "Whether the linked ODE was built with double precision.");
    m.def("ode_error_self_test", &snakebot::ode_error_self_test,
          "Raise an ODE internal error through dError and return the message our handler\n"
          "turned into an exception (proves that ODE errors cannot abort the process).");
}
