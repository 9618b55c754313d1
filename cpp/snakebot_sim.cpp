// The Snakebot in ODE: see snakebot_sim.hpp and docs/physics.md.
#include "snakebot_sim.hpp"

#include <ode/ode.h>
#include <ode/version.h>

#include <algorithm>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <ctime>
#include <mutex>

namespace snakebot {
namespace {

// ODE reports internal errors through handlers that, by default, abort the
// process. Ours turn errors into a C++ exception that simulate_trial()
// catches, so a failure inside ODE becomes an invalid trial.
class OdeFailure : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

thread_local int tls_message_count = 0;

std::string format_message(const char* kind, int num, const char* msg, va_list ap) {
    char text[512];
    std::vsnprintf(text, sizeof text, msg, ap);
    return std::string(kind) + " " + std::to_string(num) + ": " + text;
}

void on_ode_error(int num, const char* msg, va_list ap) {
    throw OdeFailure(format_message("ODE error", num, msg, ap));
}

void on_ode_debug(int num, const char* msg, va_list ap) {
    throw OdeFailure(format_message("ODE internal assertion", num, msg, ap));
}

void on_ode_message(int, const char*, va_list) {
    // Warnings such as "LCP internal error": counted, not printed.
    ++tls_message_count;
}

// ODE keeps process-global state (its init count and the dRandInt seed that
// dWorldQuickStep uses to reorder constraints): one trial at a time per
// process makes every trial start from the same global state.
std::mutex& ode_lock() {
    static std::mutex lock;
    return lock;
}

void init_ode_once() {
    static std::once_flag once;
    std::call_once(once, [] {
        dInitODE2(0);
        dSetErrorHandler(on_ode_error);
        dSetDebugHandler(on_ode_debug);
        dSetMessageHandler(on_ode_message);
    });
}

double clamp(double value, double limit) { return std::max(-limit, std::min(limit, value)); }

bool finite3(const dReal* v) {
    return std::isfinite(v[0]) && std::isfinite(v[1]) && std::isfinite(v[2]);
}

double thread_cpu_seconds() {
    timespec ts{};
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

// Owns the ODE objects of one trial; a fresh world per trial shares nothing.
class SnakeWorld {
public:
    explicit SnakeWorld(const SimParams& p) : p_(p) {
        world_ = dWorldCreate();
        contacts_ = dJointGroupCreate(0);
        ground_ = dCreatePlane(nullptr, 0, 0, 1, 0);
        dWorldSetGravity(world_, 0, 0, -p.gravity);
        dWorldSetERP(world_, p.erp);
        dWorldSetCFM(world_, p.cfm);
        dWorldSetQuickStepNumIterations(world_, p.iterations);
        dWorldSetAutoDisableFlag(world_, 0);
        dWorldStepReserveInfo reserve{};
        reserve.struct_size = sizeof reserve;
        reserve.reserve_factor = dWORLDSTEP_RESERVEFACTOR_DEFAULT;
        reserve.reserve_minimum = static_cast<unsigned>(p.step_memory_reserve);
        dWorldSetStepMemoryReservationPolicy(world_, &reserve);

        const int n = p.segments;
        bodies_.resize(n);
        geoms_.resize(n);
        ground_normal_.assign(static_cast<std::size_t>(n), 0.0);
        ground_contact_.assign(static_cast<std::size_t>(n), 0);
        feedback_.resize(static_cast<std::size_t>(n));
        // Straight along the heading (+x at heading 0), resting on the ground,
        // neighbours touching.
        const double cx = std::cos(p.initial_heading), cy = std::sin(p.initial_heading);
        for (int i = 0; i < n; ++i) {
            dBodyID body = dBodyCreate(world_);
            dMass mass;
            dMassSetSphereTotal(&mass, p.mass, p.radius);
            dBodySetMass(body, &mass);
            dBodySetPosition(body, 2.0 * p.radius * i * cx, 2.0 * p.radius * i * cy, p.radius);
            dGeomID geom = dCreateSphere(nullptr, p.radius);
            dGeomSetBody(geom, body);
            bodies_[i] = body;
            geoms_[i] = geom;
        }
        // Joint j links segment j and j+1 at their contact point. Axis 1
        // (fixed to segment j) is vertical: the vertical actuator, yaw.
        // Axis 2 (fixed to segment j+1) is horizontal and perpendicular to
        // the body: the horizontal actuator, pitch. Set after the bodies are
        // placed, so the straight pose is the zero angle.
        joints_.resize(n - 1);
        for (int j = 0; j < n - 1; ++j) {
            dJointID joint = dJointCreateUniversal(world_, nullptr);
            dJointAttach(joint, bodies_[j], bodies_[j + 1]);
            const double along = 2.0 * p.radius * j + p.radius;
            dJointSetUniversalAnchor(joint, along * cx, along * cy, p.radius);
            dJointSetUniversalAxis1(joint, 0, 0, 1);
            dJointSetUniversalAxis2(joint, -cy, cx, 0);
            for (int param : {dParamLoStop, dParamLoStop2}) {
                dJointSetUniversalParam(joint, param, -p.angle_limit);
            }
            for (int param : {dParamHiStop, dParamHiStop2}) {
                dJointSetUniversalParam(joint, param, p.angle_limit);
            }
            dJointSetUniversalParam(joint, dParamFMax, p.max_torque);
            dJointSetUniversalParam(joint, dParamFMax2, p.max_torque);
            joints_[j] = joint;
        }

        surface_.mode = dContactApprox1 | dContactSoftERP | dContactSoftCFM;
        if (p.rolling_friction > 0 && p.rolling_model == RollingModel::Rows) {
            surface_.mode |= dContactRolling;
        }
        surface_.mu = p.friction_mu;
        surface_.rho = p.rolling_friction;
        surface_.rho2 = p.rolling_friction;
        surface_.rhoN = 0;
        surface_.soft_erp = p.contact_erp;
        surface_.soft_cfm = p.contact_cfm;
    }

    ~SnakeWorld() {
        for (dGeomID geom : geoms_) dGeomDestroy(geom);
        dGeomDestroy(ground_);
        dJointGroupDestroy(contacts_);
        dWorldDestroy(world_);
    }

    SnakeWorld(const SnakeWorld&) = delete;
    SnakeWorld& operator=(const SnakeWorld&) = delete;

    // A damaged joint (params.damage_mode): limp has no motor (FMax = 0) but keeps
    // its stops; held keeps its servo, driven to 0 (drive() sees to that); locked
    // has no motor and both stops of both axes at 0, which ODE enforces as a
    // two-sided constraint: the joint is rigid in the straight pose.
    void damage(int joint) {
        dJointID j = joints_[joint];
        if (p_.damage_mode == DamageMode::Held) return;
        dJointSetUniversalParam(j, dParamFMax, 0);
        dJointSetUniversalParam(j, dParamFMax2, 0);
        if (p_.damage_mode == DamageMode::Locked) {
            // LoStop first: ODE refuses a LoStop above the HiStop in force.
            for (int param : {dParamLoStop, dParamLoStop2, dParamHiStop, dParamHiStop2}) {
                dJointSetUniversalParam(j, param, 0);
            }
        }
    }

    // Position servos: motor velocity = gain * (desired - current). A damaged
    // joint is driven to 0 when held, and not at all otherwise.
    void drive(const double* desired_pitch, const double* desired_yaw,
               const std::vector<char>& damaged) {
        const bool held = p_.damage_mode == DamageMode::Held;
        for (std::size_t j = 0; j < joints_.size(); ++j) {
            if (damaged[j] && !held) continue;
            const double yaw = damaged[j] ? 0.0 : clamp(desired_yaw[j], p_.angle_limit);
            const double pitch = damaged[j] ? 0.0 : clamp(desired_pitch[j], p_.angle_limit);
            dJointID joint = joints_[j];
            dJointSetUniversalParam(
                joint, dParamVel, p_.servo_gain * (yaw - dJointGetUniversalAngle1(joint)));
            dJointSetUniversalParam(
                joint, dParamVel2, p_.servo_gain * (pitch - dJointGetUniversalAngle2(joint)));
        }
    }

    // Contacts with the ground and between non-adjacent segments; marks the
    // segments that touch the ground in touching[].
    void collide(std::vector<std::uint8_t>& touching) {
        dJointGroupEmpty(contacts_);
        const int n = p_.segments;
        for (int i = 0; i < n; ++i) {
            const auto k = static_cast<std::size_t>(i);
            dJointID contact = add_contact(geoms_[i], ground_, bodies_[i], nullptr);
            ground_contact_[k] = contact != nullptr;
            if (contact) {
                touching[k] = 1;
                if (explicit_rolling()) dJointSetFeedback(contact, &feedback_[k]);
            }
        }
        if (!p_.self_collision) return;
        for (int i = 0; i < n; ++i) {
            for (int k = i + 2; k < n; ++k) {
                add_contact(geoms_[i], geoms_[k], bodies_[i], bodies_[k]);
            }
        }
    }

    bool step(double dt) {
        if (explicit_rolling()) resist_rolling(dt);
        const bool ok = (p_.solver == Solver::Step ? dWorldStep(world_, dt)
                                                   : dWorldQuickStep(world_, dt)) != 0;
        if (explicit_rolling()) {
            // The normal force of this step's ground contact: the force on the
            // sphere along the plane's normal (friction lies in the plane).
            for (std::size_t i = 0; i < bodies_.size(); ++i) {
                ground_normal_[i] = ground_contact_[i] ? std::max(0.0, feedback_[i].f1[2]) : 0.0;
            }
        }
        return ok;
    }

    void centre_of_mass(double out[3]) const {
        out[0] = out[1] = out[2] = 0;
        for (dBodyID body : bodies_) {
            const dReal* pos = dBodyGetPosition(body);
            for (int a = 0; a < 3; ++a) out[a] += pos[a];
        }
        for (int a = 0; a < 3; ++a) out[a] /= static_cast<double>(bodies_.size());
    }

    // Head-minus-tail direction in the ground plane.
    void body_axis(double& ax, double& ay) const {
        const dReal* head = dBodyGetPosition(bodies_.front());
        const dReal* tail = dBodyGetPosition(bodies_.back());
        ax = head[0] - tail[0];
        ay = head[1] - tail[1];
    }

    void angles(double* out) const {
        for (std::size_t j = 0; j < joints_.size(); ++j) {
            out[2 * j] = dJointGetUniversalAngle2(joints_[j]);      // pitch
            out[2 * j + 1] = dJointGetUniversalAngle1(joints_[j]);  // yaw
        }
    }

    void positions(double* out) const {
        for (std::size_t i = 0; i < bodies_.size(); ++i) {
            const dReal* pos = dBodyGetPosition(bodies_[i]);
            for (int a = 0; a < 3; ++a) out[3 * i + a] = pos[a];
        }
    }

    // Empty when the state is sound, else why the trial is invalid.
    std::string check_sound() const {
        for (std::size_t i = 0; i < bodies_.size(); ++i) {
            const dReal* pos = dBodyGetPosition(bodies_[i]);
            const dReal* vel = dBodyGetLinearVel(bodies_[i]);
            if (!finite3(pos) || !finite3(vel) || !finite3(dBodyGetAngularVel(bodies_[i]))) {
                return "non-finite state of segment " + std::to_string(i);
            }
            const double speed = std::sqrt(vel[0] * vel[0] + vel[1] * vel[1] + vel[2] * vel[2]);
            if (speed > p_.max_speed) {
                return "segment " + std::to_string(i) + " exploded (speed " +
                       std::to_string(speed) + " m/s)";
            }
        }
        for (std::size_t j = 0; j < joints_.size(); ++j) {
            dVector3 a1, a2;
            dJointGetUniversalAnchor(joints_[j], a1);
            dJointGetUniversalAnchor2(joints_[j], a2);
            const double gap = std::sqrt((a1[0] - a2[0]) * (a1[0] - a2[0]) +
                                         (a1[1] - a2[1]) * (a1[1] - a2[1]) +
                                         (a1[2] - a2[2]) * (a1[2] - a2[2]));
            if (!(gap <= p_.max_joint_gap)) {
                return "joint " + std::to_string(j) + " pulled apart (gap " +
                       std::to_string(gap) + " m)";
            }
        }
        return {};
    }

private:
    bool explicit_rolling() const {
        return p_.rolling_model == RollingModel::Torque && p_.rolling_friction > 0;
    }

    // Rolling resistance as an explicit torque (RollingModel::Torque): each
    // sphere on the ground that was also on it in the previous step gets rho x N
    // against its horizontal spin, at most what stops a free sphere's spin
    // within this step (I |w_h| / dt), so the torque never reverses the spin.
    void resist_rolling(double dt) {
        const double inertia = 0.4 * p_.mass * p_.radius * p_.radius;
        for (std::size_t i = 0; i < bodies_.size(); ++i) {
            if (!ground_contact_[i] || ground_normal_[i] <= 0) continue;
            const dReal* w = dBodyGetAngularVel(bodies_[i]);
            const double spin = std::hypot(w[0], w[1]);
            if (!(spin > 0)) continue;
            const double torque =
                std::min(p_.rolling_friction * ground_normal_[i], inertia * spin / dt);
            dBodyAddTorque(bodies_[i], -torque * w[0] / spin, -torque * w[1] / spin, 0);
        }
    }

    // Points the first friction direction along the tangential slip of b1
    // against b2 (or the ground) at the contact point, from this step's velocities.
    static void align_friction(dContact& contact, dBodyID b1, dBodyID b2) {
        const dReal* pos = contact.geom.pos;
        const dReal* n = contact.geom.normal;
        dVector3 v1{0, 0, 0}, v2{0, 0, 0};
        if (b1) dBodyGetPointVel(b1, pos[0], pos[1], pos[2], v1);
        if (b2) dBodyGetPointVel(b2, pos[0], pos[1], pos[2], v2);
        double v[3] = {v1[0] - v2[0], v1[1] - v2[1], v1[2] - v2[2]};
        const double normal = v[0] * n[0] + v[1] * n[1] + v[2] * n[2];
        for (int i = 0; i < 3; ++i) v[i] -= normal * n[i];
        const double slip = std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
        if (!(slip > kMinSlip)) return;
        contact.surface.mode |= dContactFDir1;
        for (int i = 0; i < 3; ++i) contact.fdir1[i] = v[i] / slip;
    }
    static constexpr double kMinSlip = 1e-6;  // m/s: below it the direction is noise

    dJointID add_contact(dGeomID g1, dGeomID g2, dBodyID b1, dBodyID b2) {
        dContact contact{};
        if (dCollide(g1, g2, 1, &contact.geom, sizeof(dContact)) == 0) return nullptr;
        contact.surface = surface_;
        if (p_.friction_directions == FrictionDirections::Slip) align_friction(contact, b1, b2);
        dJointID joint = dJointCreateContact(world_, contacts_, &contact);
        dJointAttach(joint, b1, b2);
        return joint;
    }

    const SimParams& p_;
    dWorldID world_;
    dJointGroupID contacts_;
    dGeomID ground_;
    dSurfaceParameters surface_{};
    std::vector<dBodyID> bodies_;
    std::vector<dGeomID> geoms_;
    std::vector<dJointID> joints_;
    // Explicit rolling resistance: each sphere's ground contact of the
    // current step (its feedback) and the normal force of the previous step.
    std::vector<dJointFeedback> feedback_;
    std::vector<char> ground_contact_;
    std::vector<double> ground_normal_;
};

void require(bool ok, const std::string& what) {
    if (!ok) throw InvalidArgument(what);
}

}  // namespace

void check_params(const SimParams& p) {
    require(p.segments >= 2 && p.segments <= 200, "segments must be in 2..200");
    require(std::isfinite(p.radius) && p.radius > 0, "radius must be > 0");
    require(std::isfinite(p.mass) && p.mass > 0, "mass must be > 0");
    require(std::isfinite(p.angle_limit) && p.angle_limit > 0 && p.angle_limit < 1.5,
            "angle_limit must be in (0, 1.5) rad (a universal joint is singular at pi/2)");
    require(std::isfinite(p.servo_gain) && p.servo_gain >= 0, "servo_gain must be >= 0");
    require(std::isfinite(p.max_torque) && p.max_torque >= 0, "max_torque must be >= 0");
    require(std::isfinite(p.friction_mu) && p.friction_mu >= 0, "friction_mu must be >= 0");
    require(std::isfinite(p.rolling_friction) && p.rolling_friction >= 0,
            "rolling_friction must be >= 0");
    require(std::isfinite(p.contact_erp) && p.contact_erp >= 0 && p.contact_erp <= 1,
            "contact_erp must be in [0, 1]");
    require(std::isfinite(p.contact_cfm) && p.contact_cfm >= 0, "contact_cfm must be >= 0");
    require(std::isfinite(p.erp) && p.erp >= 0 && p.erp <= 1, "erp must be in [0, 1]");
    require(std::isfinite(p.cfm) && p.cfm >= 0, "cfm must be >= 0");
    require(std::isfinite(p.gravity), "gravity must be finite");
    require(p.rolling_model == RollingModel::Rows || p.rolling_model == RollingModel::Torque ||
                p.rolling_model == RollingModel::None,
            "rolling_model must be rows, torque or none");
    require(p.friction_directions == FrictionDirections::Axes ||
                p.friction_directions == FrictionDirections::Slip,
            "friction_directions must be axes or slip");
    require(p.damage_mode == DamageMode::Limp || p.damage_mode == DamageMode::Held ||
                p.damage_mode == DamageMode::Locked,
            "damage_mode must be limp, held or locked");
    require(std::isfinite(p.initial_heading) && std::fabs(p.initial_heading) <= 100.0,
            "initial_heading must be a finite angle in [-100, 100] rad");
    require(p.step_memory_reserve >= 0 && p.step_memory_reserve <= (1L << 30),
            "step_memory_reserve must be in 0..2^30 bytes");
    require(p.substeps >= 1 && p.substeps <= 1000, "substeps must be in 1..1000");
    require(p.iterations >= 1 && p.iterations <= 10000, "iterations must be in 1..10000");
    require(p.control_steps >= 1 && p.control_steps <= 100000,
            "control_steps must be in 1..100000");
    require(std::isfinite(p.control_dt) && p.control_dt > 0 && p.control_dt <= 10,
            "control_dt must be in (0, 10] s");
    require(std::isfinite(p.max_speed) && p.max_speed > 0, "max_speed must be > 0");
    require(std::isfinite(p.max_joint_gap) && p.max_joint_gap > 0, "max_joint_gap must be > 0");
}

TrialResult simulate_trial(const double* pitch, const double* yaw,
                           const std::vector<int>& damaged, const SimParams& p,
                           bool record) {
    check_params(p);
    const int joints = p.segments - 1;
    std::vector<char> damaged_joint(joints, 0);
    for (int j : damaged) {
        require(j >= 0 && j < joints, "damaged joint " + std::to_string(j) +
                                          " out of range 0.." + std::to_string(joints - 1));
        damaged_joint[j] = 1;
    }
    for (long i = 0; i < static_cast<long>(p.control_steps) * joints; ++i) {
        require(std::isfinite(pitch[i]) && std::isfinite(yaw[i]),
                "angle tables must be finite (NaN or inf at flat index " + std::to_string(i) +
                    ")");
    }

    std::lock_guard<std::mutex> guard(ode_lock());
    init_ode_once();
    dAllocateODEDataForThread(dAllocateMaskAll);
    dRandSetSeed(p.seed);
    tls_message_count = 0;
    const double cpu_start = thread_cpu_seconds();

    TrialResult result;
    const int n = p.segments;
    const long samples = static_cast<long>(p.control_steps) + 1;
    if (record) {
        result.trajectory.assign(static_cast<std::size_t>(samples * n * 3), 0.0);
        result.ground_contacts.assign(static_cast<std::size_t>(samples * n), 0);
        result.joint_angles.assign(static_cast<std::size_t>(samples * joints * 2), 0.0);
    }
    std::vector<std::uint8_t> touching(n, 0);
    double start[3], end[3];
    double axis_c = 0, axis_s = 0;  // doubled-angle sums: the axis has no sign
    auto accumulate_axis = [&](const SnakeWorld& w) {
        double ax, ay;
        w.body_axis(ax, ay);
        const double len2 = ax * ax + ay * ay;
        if (len2 > 0) {
            axis_c += (ax * ax - ay * ay) / std::sqrt(len2);
            axis_s += 2 * ax * ay / std::sqrt(len2);
        }
    };

    try {
        SnakeWorld world(p);
        for (int j = 0; j < joints; ++j) {
            if (damaged_joint[j]) world.damage(j);
        }
        world.centre_of_mass(start);
        accumulate_axis(world);
        if (record) {
            world.positions(result.trajectory.data());
            world.angles(result.joint_angles.data());
        }
        const double dt = p.control_dt / p.substeps;
        for (int t = 0; t < p.control_steps && result.valid; ++t) {
            std::fill(touching.begin(), touching.end(), 0);
            for (int s = 0; s < p.substeps; ++s) {
                world.drive(pitch + static_cast<long>(t) * joints,
                            yaw + static_cast<long>(t) * joints, damaged_joint);
                world.collide(touching);
                if (!world.step(dt)) {
                    result.valid = false;
                    result.reason = "ODE step failed (out of memory)";
                    break;
                }
                ++result.physics_steps;
            }
            if (!result.valid) break;
            result.reason = world.check_sound();
            if (!result.reason.empty()) {
                result.valid = false;
                break;
            }
            accumulate_axis(world);
            if (record) {
                world.positions(result.trajectory.data() + (t + 1) * n * 3);
                world.angles(result.joint_angles.data() + (t + 1) * joints * 2);
                std::copy(touching.begin(), touching.end(),
                          result.ground_contacts.begin() + (t + 1) * n);
            }
        }
        world.centre_of_mass(end);
    } catch (const OdeFailure& failure) {
        result.valid = false;
        result.reason = failure.what();
    }
    result.ode_messages = tls_message_count;
    result.cpu_seconds = thread_cpu_seconds() - cpu_start;

    if (!result.valid) {
        result.fitness = result.displacement = result.dx = result.dy = 0;
        result.direction_deg = 0;
        return result;
    }
    result.dx = end[0] - start[0];
    result.dy = end[1] - start[1];
    result.displacement = std::hypot(result.dx, result.dy);
    const double body_length = 2.0 * p.radius * n;
    result.fitness = 100.0 * result.displacement / (2.0 * body_length);
    if (result.displacement > 0) {
        const double axis = 0.5 * std::atan2(axis_s, axis_c);
        double delta = std::fabs(std::atan2(result.dy, result.dx) - axis);  // [0, 2 pi)
        delta = std::fmod(delta, M_PI);                                    // axis has no sign
        if (delta > M_PI / 2) delta = M_PI - delta;
        result.direction_deg = delta * 180.0 / M_PI;
    }
    return result;
}

std::string ode_error_self_test() {
    std::lock_guard<std::mutex> guard(ode_lock());
    init_ode_once();
    try {
        dError(7, "self-test of the error handler (%s)", "no crash");
    } catch (const OdeFailure& failure) {
        return failure.what();
    }
    return "handler returned without throwing";
}

std::string ode_version() { return dODE_VERSION; }

bool ode_double_precision() {
    std::lock_guard<std::mutex> guard(ode_lock());
    init_ode_once();
    return dCheckConfiguration("ODE_double_precision") == 1;
}

}  // namespace snakebot
