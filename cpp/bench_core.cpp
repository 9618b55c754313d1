// C++-only benchmark loop over the simulator core, so that the cost of the
// Python binding is visible next to `snakegp bench`. Prints one JSON object
// per gait. Usage: snakebot-core-bench [solver=quickstep|step] [substeps=N]
//                  [iterations=N] [trials=N] [rolling_friction=X]
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "snakebot_sim.hpp"

namespace {

struct Gait {
    const char* name;
    double yaw_amplitude, pitch_amplitude, omega, phase, offset;
};

// yaw = A sin(omega t + phase j), pitch = B sin(omega t + phase j + offset)
void fill(const Gait& g, const snakebot::SimParams& p, std::vector<double>& pitch,
          std::vector<double>& yaw) {
    const int joints = p.segments - 1;
    pitch.assign(static_cast<std::size_t>(p.control_steps * joints), 0.0);
    yaw.assign(pitch.size(), 0.0);
    for (int t = 0; t < p.control_steps; ++t) {
        for (int j = 0; j < joints; ++j) {
            const double arg = g.omega * t + g.phase * j;
            yaw[static_cast<std::size_t>(t * joints + j)] = g.yaw_amplitude * std::sin(arg);
            pitch[static_cast<std::size_t>(t * joints + j)] =
                g.pitch_amplitude * std::sin(arg + g.offset);
        }
    }
}

}  // namespace

int main(int argc, char** argv) {
    snakebot::SimParams params;
    int trials = 3;
    for (int i = 1; i < argc; ++i) {
        const char* eq = std::strchr(argv[i], '=');
        if (!eq) {
            std::fprintf(stderr, "expected key=value, got %s\n", argv[i]);
            return 2;
        }
        const std::string key(argv[i], static_cast<std::size_t>(eq - argv[i]));
        const char* value = eq + 1;
        if (key == "solver") {
            params.solver = std::strcmp(value, "step") == 0 ? snakebot::Solver::Step
                                                            : snakebot::Solver::QuickStep;
        } else if (key == "substeps") {
            params.substeps = std::atoi(value);
        } else if (key == "iterations") {
            params.iterations = std::atoi(value);
        } else if (key == "trials") {
            trials = std::atoi(value);
        } else if (key == "rolling_friction") {
            params.rolling_friction = std::atof(value);
        } else {
            std::fprintf(stderr, "unknown key %s\n", key.c_str());
            return 2;
        }
    }
    const Gait gaits[] = {
        {"reference_serpenoid", 0.5, 0.25, 0.31416, 0.7, 1.5707963267948966},
        {"flat_lateral_wave", 0.5, 0.0, 0.31416, 0.7, 0.0},
    };
    std::vector<double> pitch, yaw;
    for (const Gait& gait : gaits) {
        fill(gait, params, pitch, yaw);
        snakebot::TrialResult result;
        const auto start = std::chrono::steady_clock::now();
        long steps = 0;
        for (int k = 0; k < trials; ++k) {
            result = snakebot::simulate_trial(pitch.data(), yaw.data(), {}, params, false);
            steps += result.physics_steps;
        }
        const double seconds =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        std::printf(
            "{\"gait\": \"%s\", \"trials\": %d, \"trials_per_s\": %.3f, "
            "\"us_per_physics_step\": %.3f, \"fitness\": %.6f}\n",
            gait.name, trials, trials / seconds, 1e6 * seconds / static_cast<double>(steps),
            result.fitness);
    }
    return 0;
}
