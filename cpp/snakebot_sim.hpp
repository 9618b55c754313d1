// The Snakebot simulator: a chain of spheres linked by universal joints in ODE.
//
// Plain C++ with no Python in it: the pybind11 binding (bind_sim.cpp) and the
// C++-only benchmark (bench_core.cpp) both call simulate_trial().
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

namespace snakebot {

enum class Solver { Step, QuickStep };

// How a sphere on the ground resists rolling (docs/physics.md):
// Rows: ODE's dContactRolling, two more bounded LCP rows per contact;
// Torque: an explicit torque rho x N against the sphere's horizontal spin,
//         N the normal force of its ground contact in the previous step,
//         capped so that it cannot reverse the spin within a step;
// None: free-rolling spheres.
enum class RollingModel { Rows, Torque, None };

// The first friction direction of a contact (docs/physics.md, "Chaos and heading"):
// Axes: ODE's default, fixed axes of the contact frame, so the friction pyramid
//       (dContactApprox1) is anisotropic about the vertical;
// Slip: along the contact's tangential slip velocity, so sliding friction opposes
//       the slip whatever its direction (the axes where the slip is below 1e-6 m/s).
enum class FrictionDirections { Axes, Slip };

// What a damaged joint does (docs/fidelity.md: "complete loss of functionality of
// both actuators" has several readings):
// Limp: no motor on either axis (FMax = 0); the stops still hold;
// Held: the full servo holds both axes at angle 0, whatever the program asks;
// Locked: rigid at angle 0 on both axes (both stops at 0: ODE's two-sided limit).
enum class DamageMode { Limp, Held, Locked };

// Every physical and numerical setting of a trial. The defaults match the
// Python layer's (snakebot.config.PhysicsConfig), which owns the documented
// defaults and always sets every field; tests/test_binding.py checks them, and
// the stub snakebot/_core.pyi, field by field.
struct SimParams {
    // body
    int segments = 15;
    double radius = 0.05;          // m
    double mass = 0.1;             // kg per sphere
    double angle_limit = 0.7853981633974483;  // rad, both axes of every joint
    double servo_gain = 10.0;      // 1/s: motor velocity = gain * (desired - current)
    double max_torque = 1.0;       // N m
    // contacts
    double friction_mu = 1.0;      // Coulomb, friction pyramid (dContactApprox1)
    double rolling_friction = 0.01;  // m (rho), 0 disables
    RollingModel rolling_model = RollingModel::Torque;
    FrictionDirections friction_directions = FrictionDirections::Slip;
    double contact_erp = 0.2;
    double contact_cfm = 1e-4;
    bool self_collision = true;    // between non-adjacent segments
    DamageMode damage_mode = DamageMode::Limp;  // what a damaged joint does
    // world
    double gravity = 9.81;
    double erp = 0.2;
    double cfm = 1e-5;
    Solver solver = Solver::QuickStep;
    int substeps = 40;             // physics steps per control step
    int iterations = 20;           // QuickStep only
    unsigned long seed = 0;        // dRandSetSeed before every trial
    long step_memory_reserve = 65536;  // bytes ODE reserves for a step's working memory
    // trial
    double initial_heading = 0.0;  // rad: the straight body is turned about the vertical
    int control_steps = 180;
    double control_dt = 0.05;      // s
    // invalid-trial detection
    double max_speed = 50.0;       // m/s, linear speed of any segment
    double max_joint_gap = 0.025;  // m, anchor separation of a joint
};

struct TrialResult {
    double fitness = 0.0;          // 100 * displacement / (2 * body length)
    double displacement = 0.0;     // m, horizontal, of the centre of mass
    double dx = 0.0;
    double dy = 0.0;
    double direction_deg = 0.0;    // angle between displacement and mean body axis, [0, 90]
    bool valid = true;
    std::string reason;            // why invalid; empty when valid
    long physics_steps = 0;
    int ode_messages = 0;          // ODE warnings (e.g. LCP messages) during the trial
    double cpu_seconds = 0.0;      // CPU time of this thread spent in the trial
    // Filled only when recording, one sample per control step plus the start:
    // (control_steps + 1) x segments x 3 positions, (control_steps + 1) x
    // segments ground-contact flags (any contact during that control step) and
    // (control_steps + 1) x joints x 2 actual angles (pitch, yaw).
    std::vector<double> trajectory;
    std::vector<std::uint8_t> ground_contacts;
    std::vector<double> joint_angles;
};

// Thrown for settings that make no physical sense; the binding maps it to ValueError.
class InvalidArgument : public std::invalid_argument {
public:
    using std::invalid_argument::invalid_argument;
};

// Validates params; throws InvalidArgument naming the field.
void check_params(const SimParams& params);

// Simulates one trial. pitch and yaw are row-major (control_steps x joints)
// tables of desired angles (joints = segments - 1); desired angles beyond the
// limit are clamped. damaged holds the indices of the damaged joints
// (params.damage_mode says what they do).
// Never throws for a physical failure: the result is marked invalid instead.
// Thread-safe: trials are serialised on a process-wide lock, because ODE's
// random seed is process-global.
TrialResult simulate_trial(const double* pitch, const double* yaw,
                           const std::vector<int>& damaged,
                           const SimParams& params, bool record);

// Runs the ODE error handler path once (dError), for tests: returns the
// message that the installed handler turned into an exception.
std::string ode_error_self_test();

// "0.16.2"-style version of the linked ODE, and whether it is double precision.
std::string ode_version();
bool ode_double_precision();

}  // namespace snakebot
