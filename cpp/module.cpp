// The compiled module snakebot._core: one bind_x() call per binding file.
#include <pybind11/pybind11.h>

namespace py = pybind11;

void bind_sim(py::module_& m);

PYBIND11_MODULE(_core, m) {
    m.doc() = "Snakebot simulator core (C++ on ODE). Use it through snakebot.physics.";
    bind_sim(m);
}
